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

/// A symmetric 3 × 3 matrix per lane: xx, yy, zz, xy, xz, yz.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Sym3(pub(crate) [Lanes; 6]);

/// Where entry (a, b) of a [`Sym3`] is kept.
pub(crate) const SYM3_INDEX: [[usize; 3]; 3] = [[0, 3, 4], [3, 1, 5], [4, 5, 2]];

impl Sym3 {
    /// The same constant (symmetric) matrix in every lane.
    #[inline(always)]
    pub(crate) fn splat(m: &glam::DMat3) -> Sym3 {
        let e = |a: usize, b: usize| Lanes::splat(m.col(b)[a]);
        Sym3([e(0, 0), e(1, 1), e(2, 2), e(0, 1), e(0, 2), e(1, 2)])
    }

    #[inline(always)]
    pub(crate) fn get(&self, a: usize, b: usize) -> Lanes {
        self.0[SYM3_INDEX[a][b]]
    }

    #[inline(always)]
    pub(crate) fn get_mut(&mut self, a: usize, b: usize) -> &mut Lanes {
        &mut self.0[SYM3_INDEX[a][b]]
    }

    /// Rz(q) S Rz(q)ᵀ, from cos q and sin q (through the double angle: 2q).
    #[inline(always)]
    pub(crate) fn turned_about_z(self, cos: Lanes, sin: Lanes) -> Sym3 {
        let [xx, yy, zz, xy, xz, yz] = self.0;
        let cos2 = cos.mul_sub(cos, sin * sin);
        let sin2 = (cos + cos) * sin;
        let mean = (xx + yy).scale(0.5);
        let half_difference = (xx - yy).scale(0.5);
        // The xy block turns by 2q; the z column by q.
        let along = half_difference.mul_sub(cos2, xy * sin2);
        Sym3([
            mean + along,
            mean - along,
            zz,
            half_difference.mul_add(sin2, xy * cos2),
            xz.mul_sub(cos, yz * sin),
            xz.mul_add(sin, yz * cos),
        ])
    }
}

/// The composite rigid body of a joint (its body and everything it carries) for a block:
/// mass, first mass moment and rotational inertia about the body origin, in body axes.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Composite {
    pub(crate) mass: Lanes,
    pub(crate) first_moment: V3,
    pub(crate) inertia: Sym3,
}

/// Per-worker workspace of the lane kernels: one block of configurations, structure of arrays.
/// Slot 0 of `bodies` is the fixed world body, as in the scalar `Data`.
#[derive(Debug, Clone)]
pub struct SimdData {
    /// The block's inputs, one vector per wire field: q, then q̇, then q̈ (gravity: q only).
    pub(crate) input: Vec<Lanes>,
    pub(crate) tau: Vec<Lanes>,
    pub(crate) turns: Vec<Turn>,
    /// The turns of a chain's re-chosen frames (`crba_block_chain`): q plus a constant.
    pub(crate) chain_turns: Vec<Turn>,
    pub(crate) bodies: Vec<BodyLanes>,
    /// Composite bodies, by dof (mass matrix).
    pub(crate) composites: Vec<Composite>,
    /// M(q), row-major, n · n (mass matrix; its factor for forward dynamics).
    pub(crate) mass: Vec<Lanes>,
    /// τ read from the block (forward dynamics), then τ − nle.
    pub(crate) rhs: Vec<Lanes>,
    /// 1 / D of M's factor U D Uᵀ (forward dynamics), n.
    pub(crate) inverse_pivots: Vec<Lanes>,
    /// Workspace of the factorisation, n.
    pub(crate) scaled_row: Vec<Lanes>,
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
            chain_turns: vec![
                Turn {
                    cos: Lanes::splat(1.0),
                    sin: Lanes::ZERO,
                };
                n
            ],
            bodies: vec![still; n + 1],
            composites: vec![
                Composite {
                    mass: Lanes::ZERO,
                    first_moment: V3::ZERO,
                    inertia: Sym3([Lanes::ZERO; 6]),
                };
                n
            ],
            mass: vec![Lanes::ZERO; n * n],
            rhs: vec![Lanes::ZERO; n],
            inverse_pivots: vec![Lanes::ZERO; n],
            scaled_row: vec![Lanes::ZERO; n],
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
