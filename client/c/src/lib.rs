//! The C ABI of the torqued client: `libtorqued_client_c.so` and `libtorqued_client_c.a`, with
//! the header `include/torqued.h` (generated from this crate by cbindgen, committed; a test
//! fails when it differs from a fresh generation).
//!
//! Every pointer is the caller's: inputs are read during the call only, outputs written during
//! it only; batched calls take `n` configurations, arrays row-major `n × nq` (q) or `n × nv`
//! (q̇, q̈, τ), `n × nv × nv` for M. Once a model is open this layer allocates nothing per call (a
//! failing one allocates its message); the transport, iceoryx2 0.10, allocates one small block
//! per request it loans; no panic crosses the boundary (it becomes `TORQUED_CLIENT_BUG`).
//!
//! Threads: a client and the models opened from it share one connection and must be used
//! from the thread that opened the client (one thread at a time is not enough: the connection
//! is not thread-safe); open one client per thread for calls from several threads. The
//! functions that take no client or model (`torqued_status_name`, `torqued_options_default`)
//! and `torqued_last_error(NULL)` (the calling thread's own) may be called from any thread.

#![allow(clippy::missing_safety_doc)]

mod client;
mod dynamics;
mod kinematics;
mod last_error;
mod model;
mod status;

pub use client::{
    torqued_client, torqued_client_close, torqued_client_open, torqued_client_open_with,
    torqued_client_set_timeout_ms, torqued_options, torqued_options_default, torqued_polling,
};
pub use dynamics::{
    torqued_forward, torqued_gravity, torqued_mass_matrix, torqued_nle, torqued_rnea,
};
pub use kinematics::{torqued_com, torqued_frame_placement, torqued_jacobian, torqued_reference};
pub use last_error::{
    torqued_last_error, torqued_last_error_configuration, torqued_last_error_field,
};
pub use model::{
    torqued_model, torqued_model_close, torqued_model_dof, torqued_model_joint_name,
    torqued_model_link_count, torqued_model_link_name, torqued_model_name, torqued_model_nq,
    torqued_model_open, torqued_model_root_joint,
};
pub use status::{torqued_status, torqued_status_name};
