//! torqued-client: ask a running torqued server for robot dynamics over iceoryx2 shared memory.
//!
//! ```no_run
//! use torqued_client::Client;
//! let client = Client::connect("torqued")?;
//! let panda = client.model("panda")?;
//! let (q, qd, qdd) = ([0.1; 7], [0.0; 7], [0.0; 7]);
//! let mut tau = [0.0; 7];
//! panda.inverse_dynamics(&q, &qd, &qdd, &mut tau)?;
//! # Ok::<(), torqued_client::ClientError>(())
//! ```
//!
//! Units are SI: q in rad (m for prismatic joints), q̇ in rad/s (m/s), q̈ in rad/s² (m/s²), τ in
//! N·m (N); every vector is in the model's dof order ([`ModelHandle::joint_names`]).
//!
//! Handles are single-threaded (iceoryx2 ports are not `Send`): open one [`Client`] per thread.

//! Modules: [`client`] (connect, open models), [`model`] (one model: single calls), [`batch`]
//! (zero-copy batches), [`options`], [`error`]; the connection, ports and the wait loop are
//! internal. With the `zenoh` feature, [`fleet`]: servers on other hosts over Zenoh, batches
//! split across them.

#![warn(missing_docs)]

pub mod batch;
pub mod client;
mod connection;
pub mod error;
#[cfg(feature = "zenoh")]
pub mod fleet;
pub mod kinematics;
pub mod loads;
pub mod model;
pub mod options;
mod ports;
mod shm_space;
mod wait;

pub use batch::{BatchRequest, BatchResponse, PendingBatch};
pub use client::Client;
pub use error::ClientError;
#[cfg(feature = "zenoh")]
pub use fleet::{ZenohClient, ZenohModel};
pub use kinematics::{KinematicsQuery, Placement, Reference};
pub use loads::{link_index, Friction, Loads, Payload, Wrench};
pub use model::ModelHandle;
pub use options::{ClientOptions, Polling};
pub use torqued_shared::protocol::{Operation, Status, FIELD_NAMES, PROTOCOL_VERSION};
pub use torqued_shared::{Catalog, CatalogModel};
