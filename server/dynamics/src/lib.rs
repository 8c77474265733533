//! torqued-dynamics: robot models and their dynamics, in process — no IPC, no command line.
//!
//! - [`model`]: robot models from URDF (Pinocchio's dof order), DH tables (roboticstoolbox
//!   semantics) and built-ins, checked and built into the immutable [`Model`].
//! - [`algorithm`]: Craig's Newton–Euler recursion ([`rnea()`]), gravity ([`gravity()`]), the
//!   mass matrix ([`mass_matrix()`]), nonlinear effects and forward dynamics on one
//!   configuration, each writing into a per-worker [`Data`] workspace; batches in the wire
//!   layout ([`algorithm::batch`]).
//! - [`loads`]: what a request adds — external wrenches on links, the friction switch;
//!   payloads at run time are [`Model::with_payload`].
//! - [`simd`]: the same recursions on lanes of 8 configurations (AVX-512, AVX2+FMA, portable).
//! - [`pool`]: the persistent worker pool that shares large batches between cores, and
//!   [`BatchEngine`], its in-process façade.
//! - [`Operation`]: what a batch asks for, and its input layout.
//!
//! Units are SI: q in rad or m, q̇ in rad/s or m/s, q̈ in rad/s² or m/s², τ in N·m or N.

#![warn(missing_docs)]

pub mod algorithm;
pub mod batch_json;
pub mod engine;
pub mod inputs;
pub mod loads;
pub mod model;
pub mod operation;
pub mod output;
pub mod pool;
pub mod real;
pub mod report;
pub mod routing;
pub mod simd;
pub mod sincos;
pub mod vec3;

pub use algorithm::{
    forward_dynamics, gravity, mass_matrix, nonlinear_effects, rnea, solve_mass_matrix, Data,
    InputError,
};
pub use engine::BatchEngine;
pub use model::{Model, ModelError};
pub use operation::Operation;
pub use pool::{KernelChoice, Pool};
