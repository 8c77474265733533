//! [`SimdData`]: the preallocated per-worker workspace of the lane kernels.

use super::lanes::{Lanes, V3};
use crate::model::Model;

/// Motion and wrench of one body for a block of configurations.
#[derive(Debug, Clone, Copy)]
pub(crate) struct BodyLanes {
    pub(crate) omega: V3,
    pub(crate) omega_dot: V3,
    pub(crate) accel: V3,
    pub(crate) force: V3,
    pub(crate) moment: V3,
}

/// cos q and sin q of a revolute joint, kept by the outward pass for the inward one.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Turn {
    pub(crate) cos: Lanes,
    pub(crate) sin: Lanes,
}

/// Per-worker workspace of the lane kernels: one block of configurations, structure of arrays.
/// Slot 0 of `bodies` is the fixed world body, as in the scalar `Data`.
#[derive(Debug, Clone)]
pub struct SimdData {
    /// The block's inputs, one vector per wire field: q, then q̇, then q̈ (gravity: q only).
    pub(crate) input: Vec<Lanes>,
    pub(crate) tau: Vec<Lanes>,
    pub(crate) turns: Vec<Turn>,
    pub(crate) bodies: Vec<BodyLanes>,
}

impl SimdData {
    /// A workspace sized for `model`.
    pub fn new(model: &Model) -> SimdData {
        let n = model.dof();
        let still = BodyLanes {
            omega: V3::ZERO,
            omega_dot: V3::ZERO,
            accel: V3::ZERO,
            force: V3::ZERO,
            moment: V3::ZERO,
        };
        SimdData {
            input: vec![Lanes::ZERO; 3 * n],
            tau: vec![Lanes::ZERO; n],
            turns: vec![
                Turn {
                    cos: Lanes::splat(1.0),
                    sin: Lanes::ZERO,
                };
                n
            ],
            bodies: vec![still; n + 1],
        }
    }

    /// Whether this workspace was made for a model of this size.
    pub fn fits(&self, model: &Model) -> bool {
        self.tau.len() == model.dof()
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
