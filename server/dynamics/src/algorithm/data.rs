//! [`Data`]: the preallocated per-worker workspace of the one-configuration algorithms.

use super::workspace::Workspace;
use crate::model::Model;

/// Preallocated workspace for one worker: the kernels write here and never allocate.
#[derive(Debug, Clone)]
pub struct Data {
    /// The recursions' workspace (Newton–Euler, gravity, the mass matrix and its
    /// factorisation for forward dynamics), for one configuration.
    pub(crate) work: Workspace<f64>,
    /// One configuration's result (τ or q̈: `dof` values; M: `dof²`), where a batch
    /// evaluation computes it before writing it to the batch's output.
    pub(crate) result: Vec<f64>,
    /// n zeros (q̈ = 0 for the nonlinear effects).
    pub(crate) zeros: Vec<f64>,
}

impl Data {
    /// A workspace sized for `model`.
    pub fn new(model: &Model) -> Data {
        let n = model.dof();
        Data {
            work: Workspace::new(model),
            result: Vec::with_capacity(n * n),
            zeros: vec![0.0; n],
        }
    }

    /// Whether this workspace was made for a model of this size.
    pub fn fits(&self, model: &Model) -> bool {
        self.work.fits(model)
    }
}
