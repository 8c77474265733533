use super::lanes::{Lanes, M3, V3};
use crate::model::Model;

/// Per-worker workspace of the lane kernels: one block of configurations, structure of arrays.
/// Slot 0 of the body arrays is the fixed world body, as in the scalar `Data`.
#[derive(Debug, Clone)]
pub struct SimdData {
    /// The block's inputs, one vector per wire field: q, then q̇, then q̈ (gravity: q only).
    pub(crate) input: Vec<Lanes>,
    pub(crate) tau: Vec<Lanes>,
    /// The first two columns of each joint's rotation (the third is the constant axis column).
    pub(crate) rotation: Vec<[V3; 2]>,
    /// Joint origins; written for prismatic joints only (revolute ones are constant).
    pub(crate) translation: Vec<V3>,
    pub(crate) omega: Vec<V3>,
    pub(crate) omega_dot: Vec<V3>,
    pub(crate) accel: Vec<V3>,
    pub(crate) force: Vec<V3>,
    pub(crate) moment: Vec<V3>,
}

impl SimdData {
    pub fn new(model: &Model) -> SimdData {
        let n = model.dof;
        let slots = n + 1;
        SimdData {
            input: vec![Lanes::ZERO; 3 * n],
            tau: vec![Lanes::ZERO; n],
            rotation: vec![[M3::IDENTITY.c0, M3::IDENTITY.c1]; slots],
            translation: vec![V3::ZERO; slots],
            omega: vec![V3::ZERO; slots],
            omega_dot: vec![V3::ZERO; slots],
            accel: vec![V3::ZERO; slots],
            force: vec![V3::ZERO; slots],
            moment: vec![V3::ZERO; slots],
        }
    }

    pub fn fits(&self, model: &Model) -> bool {
        self.tau.len() == model.dof
    }

    #[inline(always)]
    pub(crate) fn q(&self, i: usize) -> Lanes {
        self.input[i]
    }

    #[inline(always)]
    pub(crate) fn qd(&self, i: usize) -> Lanes {
        self.input[self.tau.len() + i]
    }

    #[inline(always)]
    pub(crate) fn qdd(&self, i: usize) -> Lanes {
        self.input[2 * self.tau.len() + i]
    }
}
