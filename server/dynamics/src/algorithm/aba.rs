//! Forward dynamics by the articulated-body algorithm (Featherstone, "Rigid Body Dynamics
//! Algorithms", ch. 7): O(n) on any tree, where the factorisation of M costs the sum over the
//! joints of their depth squared (a humanoid on a free-flyer: every joint six deeper). One
//! text, `articulated_body`, for one configuration and for the lane blocks of a batch.
//!
//! Spatial vectors in body axes at the body origin, motion [v; ω] and wrench [f; n]
//! ([`SpatialInertia`]); velocities and accelerations are spatial (the classical acceleration
//! of the origin is a + ω × v), so that they cross a joint as velocities do. Gravity is the
//! root's acceleration −g, as in Newton–Euler.
//!
//! Three passes: outward, each body's velocity, the velocity-product acceleration c = v × S q̇
//! and the bias wrench p = v ×* I v − f_ext; inward, the articulated inertia I^A and bias p^A,
//! with U = I^A S, D = Sᵀ U + armature and u = τ − friction − Sᵀ p^A per joint, each child's
//! I^A − U D⁻¹ Uᵀ and p^A + I^a c + U D⁻¹ u added to its parent; outward, q̈ = D⁻¹ (u − Uᵀ a')
//! with a' the parent's acceleration carried across the joint plus c.

use super::free_flyer::{input_triple, world_from_base};
use super::joint::{add_in_parent_axes, lever, to_joint_axes, turn_from_joint, turn_to_joint};
use super::spatial_inertia::{dot, SpatialInertia};
use super::workspace::{CosSin, Sym3, Workspace};
use crate::loads::Loads;
use crate::model::{JointConstants, Model, Motion};
use crate::real::Real;
use crate::vec3::V3;

/// One body's state in the articulated-body algorithm.
#[derive(Debug, Clone, Copy)]
pub(crate) struct ArticulatedBody<T> {
    /// Spatial velocity [v; ω].
    velocity: V3<T>,
    omega: V3<T>,
    /// Velocity-product acceleration c (linear, angular).
    bias_accel: V3<T>,
    bias_angular_accel: V3<T>,
    /// Articulated inertia I^A and bias wrench p^A.
    inertia: SpatialInertia<T>,
    bias_force: V3<T>,
    bias_moment: V3<T>,
    /// U = I^A S, 1 / D and u of the body's joint.
    u_force: V3<T>,
    u_moment: V3<T>,
    inverse_d: T,
    u: T,
    /// Spatial acceleration (gravity included as the root's −g).
    accel: V3<T>,
    angular_accel: V3<T>,
}

impl<T: Real> ArticulatedBody<T> {
    pub(crate) const ZERO: ArticulatedBody<T> = ArticulatedBody {
        velocity: V3::ZERO,
        omega: V3::ZERO,
        bias_accel: V3::ZERO,
        bias_angular_accel: V3::ZERO,
        inertia: SpatialInertia::ZERO,
        bias_force: V3::ZERO,
        bias_moment: V3::ZERO,
        u_force: V3::ZERO,
        u_moment: V3::ZERO,
        inverse_d: T::ZERO,
        u: T::ZERO,
        accel: V3::ZERO,
        angular_accel: V3::ZERO,
    };
}

/// q̈ for the configuration(s) in `data.input` (`[q | q̇ | τ]`), into `data.tau`; `data.cos_sin`
/// must hold cos q and sin q. Where the articulated inertia of a joint (or of a free-flyer's
/// whole robot) is not positive definite, q̈ is NaN.
#[inline(always)]
pub(crate) fn articulated_body<T: Real>(model: &Model, loads: &Loads, data: &mut Workspace<T>) {
    let joints = model.constants();
    let floating = model.base_dofs() > 0;
    start_at_root(model, data);
    for (i, joint) in joints.iter().enumerate() {
        outward_velocity(joint, data, i);
    }
    for wrench in loads.wrenches() {
        let body = &mut data.articulated[wrench.body];
        body.bias_force = body.bias_force - V3::splat(wrench.force);
        body.bias_moment = body.bias_moment - V3::splat(wrench.moment);
    }
    let friction = loads.applies_friction(model);
    for (i, joint) in joints.iter().enumerate().rev() {
        let tau = data.qdd(i);
        let qd = data.qd(i);
        let body = &mut data.articulated[i + 1];
        let inertia = &body.inertia;
        let (u_force, u_moment, d, bias) = match joint.motion {
            Motion::Revolute => (
                inertia.b[2],
                column_2(&inertia.c),
                inertia.c.get(2, 2),
                body.bias_moment.z,
            ),
            Motion::Prismatic => (
                column_2(&inertia.a),
                V3 {
                    x: inertia.b[0].z,
                    y: inertia.b[1].z,
                    z: inertia.b[2].z,
                },
                inertia.a.get(2, 2),
                body.bias_force.z,
            ),
        };
        let mut u = tau - bias;
        if friction {
            u = u - qd.map(|qd| joint.friction.torque(qd));
        }
        let inverse_d = (d + T::splat(joint.armature)).positive_recip();
        body.u_force = u_force;
        body.u_moment = u_moment;
        body.inverse_d = inverse_d;
        body.u = u;
        if joint.parent_slot == 0 && !floating {
            continue; // the fixed world takes it
        }
        // The articulated body as its parent feels it through the joint.
        let inertia = body.inertia.minus_outer(u_force, u_moment, inverse_d);
        let (force, moment) = inertia.apply(body.bias_accel, body.bias_angular_accel);
        let u_over_d = u * inverse_d;
        let force = u_force.times_add(u_over_d, force + body.bias_force);
        let moment = u_moment.times_add(u_over_d, moment + body.bias_moment);
        add_to_parent(joint, data, i, &inertia, force, moment);
    }
    if floating {
        solve_base(model, data);
    }
    for (i, joint) in joints.iter().enumerate() {
        let parent = &data.articulated[joint.parent_slot];
        let (mut accel, mut angular_accel) =
            motion_across(joint, data, i, parent.accel, parent.angular_accel);
        let body = &data.articulated[i + 1];
        accel = accel + body.bias_accel;
        angular_accel = angular_accel + body.bias_angular_accel;
        let qdd = body.inverse_d
            * (body.u - dot(&body.u_force, &accel) - dot(&body.u_moment, &angular_accel));
        match joint.motion {
            Motion::Revolute => angular_accel.z = angular_accel.z + qdd,
            Motion::Prismatic => accel.z = accel.z + qdd,
        }
        let body = &mut data.articulated[i + 1];
        body.accel = accel;
        body.angular_accel = angular_accel;
        data.tau[model.base_dofs() + i] = qdd;
    }
}

/// Column 2 of a symmetric matrix.
#[inline(always)]
fn column_2<T: Real>(s: &Sym3<T>) -> V3<T> {
    V3 {
        x: s.get(0, 2),
        y: s.get(1, 2),
        z: s.get(2, 2),
    }
}

/// The root: the fixed world accelerates by −g; a free-flyer's base moves as q̇[0..6] says and
/// starts its articulated inertia and bias as a rigid body.
#[inline(always)]
fn start_at_root<T: Real>(model: &Model, data: &mut Workspace<T>) {
    let gravity = V3::splat(-model.gravity());
    let Some(base) = model.base() else {
        let root = &mut data.articulated[0];
        root.velocity = V3::ZERO;
        root.omega = V3::ZERO;
        root.accel = gravity;
        root.angular_accel = V3::ZERO;
        return;
    };
    let second = data.nq;
    let velocity = input_triple(data, second);
    let omega = input_triple(data, second + 3);
    let inertia = SpatialInertia::rigid(
        T::splat(base.mass),
        V3::splat(base.mass_com),
        Sym3::splat(&base.inertia_about_origin),
    );
    let (bias_force, bias_moment) = bias_wrench(&inertia, velocity, omega);
    let root = &mut data.articulated[0];
    root.velocity = velocity;
    root.omega = omega;
    root.inertia = inertia;
    root.bias_force = bias_force;
    root.bias_moment = bias_moment;
}

/// v ×* (I v) for v = [velocity; ω]: the wrench that keeps the body's momentum as it moves.
#[inline(always)]
fn bias_wrench<T: Real>(
    inertia: &SpatialInertia<T>,
    velocity: V3<T>,
    omega: V3<T>,
) -> (V3<T>, V3<T>) {
    let (force, moment) = inertia.apply(velocity, omega);
    (
        omega.cross(force),
        omega.cross_add(moment, velocity.cross(force)),
    )
}

/// A parent's spatial motion vector [linear; angular] in joint `i`'s body frame at q (before
/// the joint's own motion is added).
#[inline(always)]
fn motion_across<T: Real>(
    joint: &JointConstants,
    data: &Workspace<T>,
    i: usize,
    linear: V3<T>,
    angular: V3<T>,
) -> (V3<T>, V3<T>) {
    let angular_zero = to_joint_axes(joint, &angular);
    let linear_zero = to_joint_axes(joint, &linear);
    let linear_zero = if joint.at_parent_origin {
        linear_zero
    } else {
        angular_zero.cross_add(lever(joint, data.q(i)), linear_zero)
    };
    match joint.motion {
        Motion::Revolute => {
            let CosSin { cos, sin } = data.cos_sin[i];
            (
                turn_to_joint(cos, sin, linear_zero),
                turn_to_joint(cos, sin, angular_zero),
            )
        }
        Motion::Prismatic => (linear_zero, angular_zero),
    }
}

/// Joint `i`'s body: its velocity, c, rigid inertia and bias wrench.
#[inline(always)]
fn outward_velocity<T: Real>(joint: &JointConstants, data: &mut Workspace<T>, i: usize) {
    let parent = &data.articulated[joint.parent_slot];
    let (mut velocity, mut omega) = motion_across(joint, data, i, parent.velocity, parent.omega);
    let qd = data.qd(i);
    let zero = T::ZERO;
    // c = v × S q̇.
    let (bias_accel, bias_angular_accel) = match joint.motion {
        Motion::Revolute => {
            omega.z = omega.z + qd;
            (
                V3 {
                    x: velocity.y * qd,
                    y: -(velocity.x * qd),
                    z: zero,
                },
                V3 {
                    x: omega.y * qd,
                    y: -(omega.x * qd),
                    z: zero,
                },
            )
        }
        Motion::Prismatic => {
            velocity.z = velocity.z + qd;
            (
                V3 {
                    x: omega.y * qd,
                    y: -(omega.x * qd),
                    z: zero,
                },
                V3::ZERO,
            )
        }
    };
    let inertia = SpatialInertia::rigid(
        T::splat(joint.mass),
        V3::splat(joint.mass_com),
        Sym3::splat(&joint.inertia_about_origin),
    );
    let (bias_force, bias_moment) = bias_wrench(&inertia, velocity, omega);
    let body = &mut data.articulated[i + 1];
    body.velocity = velocity;
    body.omega = omega;
    body.bias_accel = bias_accel;
    body.bias_angular_accel = bias_angular_accel;
    body.inertia = inertia;
    body.bias_force = bias_force;
    body.bias_moment = bias_moment;
}

/// Adds joint `i`'s articulated inertia and bias wrench (as its parent feels them, still in
/// the body frame at q) to the parent's, across the joint.
#[inline(always)]
fn add_to_parent<T: Real>(
    joint: &JointConstants,
    data: &mut Workspace<T>,
    i: usize,
    inertia: &SpatialInertia<T>,
    force: V3<T>,
    moment: V3<T>,
) {
    let (mut inertia, mut force, mut moment) = (*inertia, force, moment);
    if joint.motion == Motion::Revolute {
        let CosSin { cos, sin } = data.cos_sin[i];
        inertia = inertia.turned_about_z(cos, sin);
        force = turn_from_joint(cos, sin, force);
        moment = turn_from_joint(cos, sin, moment);
    }
    if !joint.at_parent_origin {
        let lever = lever(joint, data.q(i));
        inertia = inertia.shifted(lever);
        moment = lever.cross_add(force, moment);
    }
    let parent = &mut data.articulated[joint.parent_slot];
    inertia.add_in_parent_axes(joint, &mut parent.inertia);
    add_in_parent_axes(joint, force, &mut parent.bias_force);
    add_in_parent_axes(joint, moment, &mut parent.bias_moment);
}

/// A free-flyer's base: its spatial acceleration (gravity as −g included) from
/// I^A a = τ_base − p^A, by a 6 × 6 LDLᵀ; q̈'s first six entries are that acceleration
/// without the −Rᵀ g.
#[inline(always)]
fn solve_base<T: Real>(model: &Model, data: &mut Workspace<T>) {
    let third = data.nq + data.tau.len();
    let root = &data.articulated[0];
    let f = input_triple(data, third) - root.bias_force;
    let n = input_triple(data, third + 3) - root.bias_moment;
    let mut rhs = [f.x, f.y, f.z, n.x, n.y, n.z];
    let inertia = &root.inertia;
    let mut m = [[T::ZERO; 6]; 6];
    for r in 0..3 {
        for c in 0..3 {
            m[r][c] = inertia.a.get(r, c);
            m[r][c + 3] = *inertia.b[c].component(r);
            m[c + 3][r] = *inertia.b[c].component(r);
            m[r + 3][c + 3] = inertia.c.get(r, c);
        }
    }
    solve_6(&mut m, &mut rhs);
    let accel = V3 {
        x: rhs[0],
        y: rhs[1],
        z: rhs[2],
    };
    let angular_accel = V3 {
        x: rhs[3],
        y: rhs[4],
        z: rhs[5],
    };
    // The base's own acceleration: take away the −g that stands for gravity.
    let gravity_in_base = world_from_base(data).apply_transposed(V3::splat(-model.gravity()));
    let base_accel = accel - gravity_in_base;
    data.tau[..6].copy_from_slice(&[
        base_accel.x,
        base_accel.y,
        base_accel.z,
        angular_accel.x,
        angular_accel.y,
        angular_accel.z,
    ]);
    let root = &mut data.articulated[0];
    root.accel = accel;
    root.angular_accel = angular_accel;
}

/// Solves m x = b in place (m symmetric positive definite 6 × 6, lower triangle read) by
/// LDLᵀ; NaN where a pivot is not positive.
#[inline(always)]
fn solve_6<T: Real>(m: &mut [[T; 6]; 6], b: &mut [T; 6]) {
    let mut inverse_pivots = [T::ZERO; 6];
    for j in 0..6 {
        for k in 0..j {
            // L[j][k] · D[k] is kept in m[j][k] until row j is done.
            let mut value = m[j][k];
            for l in 0..k {
                value = m[j][l].neg_mul_add(m[k][l], value);
            }
            m[j][k] = value;
        }
        let mut pivot = m[j][j];
        for k in 0..j {
            let l_jk = m[j][k] * inverse_pivots[k];
            pivot = l_jk.neg_mul_add(m[j][k], pivot);
            m[j][k] = l_jk;
        }
        m[j][j] = pivot;
        inverse_pivots[j] = pivot.positive_recip();
    }
    // Now m holds L (unit, strictly lower) and D (diagonal).
    for j in 0..6 {
        for k in 0..j {
            b[j] = m[j][k].neg_mul_add(b[k], b[j]);
        }
    }
    for j in 0..6 {
        b[j] = b[j] * inverse_pivots[j];
    }
    for j in (0..6).rev() {
        for k in j + 1..6 {
            b[j] = m[k][j].neg_mul_add(b[k], b[j]);
        }
    }
}
