//! torqued: a robot-dynamics server.
//!
//! - [`model`]: robot models (URDF, DH tables, built-ins) and the immutable [`Model`].
//! - [`dynamics`]: the algorithms, each writing into a per-worker [`Data`] workspace.

pub mod dynamics;
pub mod model;

pub use dynamics::{gravity, rnea, Data, InputError};
pub use model::{Model, ModelError};
pub mod batch_json;
pub mod cli;
pub mod config;
pub mod engine;
pub mod inputs;
pub mod service;
pub mod simd;
