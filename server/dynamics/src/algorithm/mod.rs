//! Dynamics algorithms over an immutable [`Model`](crate::model::Model) and a per-worker
//! [`Data`] workspace. One file per algorithm.

pub(crate) mod aba;
pub mod batch;
pub mod crba;
pub mod data;
pub mod forward;
pub(crate) mod free_flyer;
pub mod gravity;
pub mod input;
pub(crate) mod joint;
pub mod kinematics;
pub mod nle;
pub mod rnea;
pub(crate) mod spatial_inertia;
pub mod tree_ldl;
pub mod workspace;

pub use crba::mass_matrix;
pub use data::Data;
pub use forward::{forward_dynamics, solve_mass_matrix};
pub use gravity::gravity;
pub use input::InputError;
pub use nle::nonlinear_effects;
pub use rnea::rnea;
