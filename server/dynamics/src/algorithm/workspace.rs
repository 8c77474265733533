//! [`Workspace`]: the preallocated per-worker workspace of the recursions, for one
//! configuration (`Workspace<f64>`) or a block of them, one per lane (`Workspace<Lanes>`, the
//! lane kernels' [`SimdData`](crate::simd::SimdData)).

use super::aba::ArticulatedBody;
use super::kinematics::Placement;
use crate::model::Model;
use crate::real::Real;
use crate::simd::Lanes;
use crate::vec3::V3;

/// Motion and wrench of one body, in its own frame.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Body<T = Lanes> {
    pub(crate) omega: V3<T>,
    pub(crate) omega_dot: V3<T>,
    /// Acceleration of the frame origin (gravity included as a base acceleration).
    pub(crate) accel: V3<T>,
    /// Force and moment about the origin transmitted through the joint onto the body.
    pub(crate) force: V3<T>,
    pub(crate) moment: V3<T>,
}

/// cos q and sin q of a revolute joint, kept by the outward pass for the inward one.
#[derive(Debug, Clone, Copy)]
pub(crate) struct CosSin<T = Lanes> {
    pub(crate) cos: T,
    pub(crate) sin: T,
}

/// A symmetric 3 × 3 matrix: xx, yy, zz, xy, xz, yz.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Sym3<T = Lanes>(pub(crate) [T; 6]);

/// Where entry (a, b) of a [`Sym3`] is kept.
pub(crate) const SYM3_INDEX: [[usize; 3]; 3] = [[0, 3, 4], [3, 1, 5], [4, 5, 2]];

impl<T: Real> Sym3<T> {
    /// The same constant (symmetric) matrix in every lane.
    #[inline(always)]
    pub(crate) fn splat(m: &glam::DMat3) -> Sym3<T> {
        let e = |a: usize, b: usize| T::splat(m.col(b)[a]);
        Sym3([e(0, 0), e(1, 1), e(2, 2), e(0, 1), e(0, 2), e(1, 2)])
    }

    #[inline(always)]
    pub(crate) fn get(&self, a: usize, b: usize) -> T {
        self.0[SYM3_INDEX[a][b]]
    }

    #[inline(always)]
    pub(crate) fn get_mut(&mut self, a: usize, b: usize) -> &mut T {
        &mut self.0[SYM3_INDEX[a][b]]
    }

    /// Rz(q) S Rz(q)ᵀ, from cos q and sin q (through the double angle: 2q).
    #[inline(always)]
    pub(crate) fn turned_about_z(self, cos: T, sin: T) -> Sym3<T> {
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
pub(crate) struct Composite<T = Lanes> {
    pub(crate) mass: T,
    pub(crate) first_moment: V3<T>,
    pub(crate) inertia: Sym3<T>,
}

/// Per-worker workspace of the recursions: one configuration, or one block of configurations
/// as structure of arrays. Slot 0 of `bodies` is the root body (the fixed world, or a
/// free-flyer's base), slot `i + 1` the body of joint `i`, so the recursions need no branch
/// for bodies attached to the root.
///
/// Vectors of the dofs (τ, M's rows and columns) hold the base's six entries first where it
/// floats: joint `i`'s entry is at `base_dofs + i`.
#[derive(Debug, Clone)]
pub struct Workspace<T = Lanes> {
    /// The block's inputs as the wire lays them out: q (nq), then q̇ (nv), then q̈ or τ (nv);
    /// gravity and the mass matrix read q only.
    pub(crate) input: Vec<T>,
    /// Entries of q (nq) and of the base in q (0 or 7) and in q̇ (0 or 6).
    pub(crate) nq: usize,
    pub(crate) base_q: usize,
    pub(crate) base_dofs: usize,
    pub(crate) tau: Vec<T>,
    pub(crate) cos_sin: Vec<CosSin<T>>,
    /// The turns of a chain's re-chosen frames (`chain_mass_matrix_avx2_blocks`): q plus a constant.
    pub(crate) chain_cos_sin: Vec<CosSin<T>>,
    pub(crate) bodies: Vec<Body<T>>,
    /// Composite bodies, by dof (mass matrix).
    pub(crate) composites: Vec<Composite<T>>,
    /// M(q), row-major, n · n (mass matrix; its factor for forward dynamics).
    pub(crate) mass: Vec<T>,
    /// τ read from the block (forward dynamics), then τ − nle.
    pub(crate) rhs: Vec<T>,
    /// 1 / D of M's factor U D Uᵀ (forward dynamics), n.
    pub(crate) inverse_pivots: Vec<T>,
    /// Workspace of the factorisation, n.
    pub(crate) scaled_row: Vec<T>,
    /// world_from_body of the root (slot 0) and of every joint's body (kinematics).
    pub(crate) placements: Vec<Placement<T>>,
    /// The articulated-body algorithm's bodies, by slot (forward dynamics).
    pub(crate) articulated: Vec<ArticulatedBody<T>>,
    /// A kinematics query's results (grown to the largest query asked, then reused).
    pub(crate) results: Vec<T>,
}

impl<T: Real> Workspace<T> {
    /// A workspace sized for `model`.
    pub fn new(model: &Model) -> Workspace<T> {
        let n = model.dof();
        let joints = model.joint_count();
        let nq = model.nq();
        let still = Body {
            omega: V3::ZERO,
            omega_dot: V3::ZERO,
            accel: V3::ZERO,
            force: V3::ZERO,
            moment: V3::ZERO,
        };
        Workspace {
            input: vec![T::ZERO; nq + 2 * n],
            nq,
            base_q: model.root_joint().configuration_len(),
            base_dofs: model.base_dofs(),
            tau: vec![T::ZERO; n],
            cos_sin: vec![
                CosSin {
                    cos: T::splat(1.0),
                    sin: T::ZERO,
                };
                joints
            ],
            chain_cos_sin: vec![
                CosSin {
                    cos: T::splat(1.0),
                    sin: T::ZERO,
                };
                n
            ],
            bodies: vec![still; joints + 1],
            composites: vec![
                Composite {
                    mass: T::ZERO,
                    first_moment: V3::ZERO,
                    inertia: Sym3([T::ZERO; 6]),
                };
                joints + 1
            ],
            mass: vec![T::ZERO; n * n],
            rhs: vec![T::ZERO; n],
            inverse_pivots: vec![T::ZERO; n],
            scaled_row: vec![T::ZERO; n],
            placements: vec![Placement::IDENTITY; joints + 1],
            articulated: vec![ArticulatedBody::ZERO; joints + 1],
            results: vec![T::ZERO; 3 + 3 * n],
        }
    }

    /// Whether this workspace was made for a model of this size.
    pub fn fits(&self, model: &Model) -> bool {
        self.tau.len() == model.dof()
            && self.nq == model.nq()
            && self.bodies.len() == model.joint_count() + 1
    }

    /// Joint `i`'s q.
    #[inline(always)]
    pub(crate) fn q(&self, i: usize) -> T {
        self.input[self.base_q + i]
    }

    /// Joint `i`'s q̇.
    #[inline(always)]
    pub(crate) fn qd(&self, i: usize) -> T {
        self.input[self.nq + self.base_dofs + i]
    }

    /// Joint `i`'s q̈ (τ for forward dynamics).
    #[inline(always)]
    pub(crate) fn qdd(&self, i: usize) -> T {
        self.input[self.nq + self.tau.len() + self.base_dofs + i]
    }
}
