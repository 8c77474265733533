//! [`Data`]: the preallocated per-worker workspace of the scalar algorithms.

use glam::{DMat3, DVec3};
use nalgebra::DMatrix;

use crate::model::Model;

/// Preallocated workspace for one worker: the kernels write here and never allocate.
///
/// Every array has `dof + 1` slots: slot 0 is the fixed world (root) body, slot `i + 1` is
/// body `i`, so the recursions need no branch for bodies attached to the world.
#[derive(Debug, Clone)]
pub struct Data {
    /// The recursions' workspace (Newton–Euler, gravity), for one configuration.
    pub(crate) work: super::workspace::Workspace<f64>,
    /// Rotation `parent_from_joint` at the current q (mass matrix in body frames).
    pub(crate) rotation: Vec<DMat3>,
    /// Joint origin in the parent frame at the current q.
    pub(crate) translation: Vec<DVec3>,
    /// One configuration's result (τ or q̈: `dof` values; M: `dof²`), where a batch
    /// evaluation computes it before writing it to the batch's output.
    pub(crate) result: Vec<f64>,
    /// Composite rigid body algorithm: mass of each body and everything it carries (kg),
    pub(crate) composite_mass: Vec<f64>,
    /// its first mass moment about the body origin (kg·m), body frame,
    pub(crate) composite_first_moment: Vec<DVec3>,
    /// and its rotational inertia about the body origin (kg·m²), body frame.
    pub(crate) composite_inertia: Vec<DMat3>,
    /// M(q) for forward dynamics (n × n), factorised in place.
    pub(crate) mass: DMatrix<f64>,
    /// 1 / D of M's factor U D Uᵀ (n).
    pub(crate) inverse_pivots: Vec<f64>,
    /// Workspace of the factorisation (n).
    pub(crate) scaled_row: Vec<f64>,
    /// n zeros (q̈ = 0 for the nonlinear effects).
    pub(crate) zeros: Vec<f64>,
}

impl Data {
    /// A workspace sized for `model`.
    pub fn new(model: &Model) -> Data {
        let slots = model.dof() + 1;
        Data {
            work: super::workspace::Workspace::new(model),
            rotation: vec![DMat3::IDENTITY; slots],
            translation: vec![DVec3::ZERO; slots],
            result: Vec::with_capacity(model.dof() * model.dof()),
            composite_mass: vec![0.0; slots],
            composite_first_moment: vec![DVec3::ZERO; slots],
            composite_inertia: vec![DMat3::ZERO; slots],
            mass: DMatrix::zeros(model.dof(), model.dof()),
            inverse_pivots: vec![0.0; model.dof()],
            scaled_row: vec![0.0; model.dof()],
            zeros: vec![0.0; model.dof()],
        }
    }

    /// Whether this workspace was made for a model of this size.
    pub fn fits(&self, model: &Model) -> bool {
        self.rotation.len() == model.dof() + 1
    }
}
