//! Dynamics algorithms over an immutable [`Model`](crate::model::Model) and a per-worker
//! [`Data`] workspace. One file per algorithm.

pub mod batch;
pub mod data;
pub mod gravity;
pub mod input;
pub(crate) mod joint;
pub mod rnea;

pub use data::Data;
pub use gravity::gravity;
pub use input::InputError;
pub use rnea::rnea;
