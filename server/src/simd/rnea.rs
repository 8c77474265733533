//! The recursive Newton–Euler algorithm on a block of configurations, one per lane: the same
//! recursion as `dynamics::rnea`, every multiply a SIMD multiply.

use super::data::SimdData;
use super::lanes::{const_mat_mul, Lanes, M3, V3};
use super::sincos::sin_cos;
use crate::model::{Model, Motion};

/// parent_from_joint at the lanes' q (see `dynamics::joint::joint_transform`).
#[inline(always)]
pub(crate) fn joint_transform(model: &Model, i: usize, q: Lanes) -> (M3, V3) {
    let r0 = model.parent_from_joint_rotation[i];
    let t0 = model.parent_from_joint_translation[i];
    match model.motion[i] {
        Motion::Revolute => {
            let (s, c) = sin_cos(q);
            (
                M3 {
                    c0: rotated_column(c, s, r0.x_axis, r0.y_axis),
                    c1: rotated_column(c, s, r0.y_axis, -r0.x_axis),
                    c2: V3::splat(r0.z_axis),
                },
                V3::splat(t0),
            )
        }
        Motion::Prismatic => {
            let axis = r0.z_axis;
            (
                M3 {
                    c0: V3::splat(r0.x_axis),
                    c1: V3::splat(r0.y_axis),
                    c2: V3::splat(axis),
                },
                V3 {
                    x: q.mul_add(Lanes::splat(axis.x), Lanes::splat(t0.x)),
                    y: q.mul_add(Lanes::splat(axis.y), Lanes::splat(t0.y)),
                    z: q.mul_add(Lanes::splat(axis.z), Lanes::splat(t0.z)),
                },
            )
        }
    }
}

/// The rotation and origin of joint `i` as stored by the outward pass: only what varies with q
/// was kept, the rest comes from the model's constants.
#[inline(always)]
pub(crate) fn stored_transform(model: &Model, data: &SimdData, i: usize) -> (M3, V3) {
    let slot = i + 1;
    let [c0, c1] = data.rotation[slot];
    let rotation = M3 {
        c0,
        c1,
        c2: V3::splat(model.parent_from_joint_rotation[i].z_axis),
    };
    let translation = match model.motion[i] {
        Motion::Revolute => V3::splat(model.parent_from_joint_translation[i]),
        Motion::Prismatic => data.translation[slot],
    };
    (rotation, translation)
}

/// Keeps what the inward pass needs of the joint transform (see [`stored_transform`]).
#[inline(always)]
pub(crate) fn store_transform(
    model: &Model,
    data: &mut SimdData,
    i: usize,
    rotation: &M3,
    translation: V3,
) {
    let slot = i + 1;
    data.rotation[slot] = [rotation.c0, rotation.c1];
    if model.motion[i] == Motion::Prismatic {
        data.translation[slot] = translation;
    }
}

/// c·a + s·b for constant columns a, b. (A function, not a closure: closures are not inlined
/// into the target-specific clones reliably.)
#[inline(always)]
fn rotated_column(c: Lanes, s: Lanes, a: glam::DVec3, b: glam::DVec3) -> V3 {
    V3 {
        x: c.mul_add(Lanes::splat(a.x), s.scale(b.x)),
        y: c.mul_add(Lanes::splat(a.y), s.scale(b.y)),
        z: c.mul_add(Lanes::splat(a.z), s.scale(b.z)),
    }
}

/// τ for the block held in `data.input`, into `data.tau`.
///
/// The same recursion as the scalar kernel, with each body's Newton–Euler wrench taken about
/// the body-frame origin instead of the centre of mass (inertia moved there by the parallel-axis
/// theorem when the model is built): f = m a + ω̇ × h + ω × (ω × h), n = I_o ω̇ + ω × (I_o ω) +
/// h × a with h = m c. Equal to Craig's form, with fewer operations; every product is fused.
#[inline(always)]
pub(crate) fn rnea_block(model: &Model, data: &mut SimdData) {
    let n = model.dof;
    data.omega[0] = V3::ZERO;
    data.omega_dot[0] = V3::ZERO;
    data.accel[0] = V3::splat(-model.gravity);
    for i in 0..n {
        let slot = i + 1;
        let parent = model.parent_slot[i] as usize;
        let (rotation, translation) = joint_transform(model, i, data.q(i));
        let omega_parent = data.omega[parent];
        let omega_dot_parent = data.omega_dot[parent];
        // Acceleration of this joint's origin, still in the parent frame. A revolute joint at
        // its parent's origin has no lever arm; the compiler cannot drop the zero terms itself
        // (0 · x is not 0 for every x), so that common case is spelled out.
        let accel_parent = if model.motion[i] == Motion::Revolute
            && model.parent_from_joint_translation[i] == glam::DVec3::ZERO
        {
            data.accel[parent]
        } else {
            omega_parent.cross_add(
                omega_parent.cross(translation),
                omega_dot_parent.cross_add(translation, data.accel[parent]),
            )
        };
        let omega_in = rotation.tr_mul_vec(omega_parent);
        let omega_dot_in = rotation.tr_mul_vec(omega_dot_parent);
        let mut accel = rotation.tr_mul_vec(accel_parent);
        let (qd, qdd) = (data.qd(i), data.qdd(i));
        let (omega, omega_dot) = match model.motion[i] {
            Motion::Revolute => (
                V3 {
                    z: omega_in.z + qd,
                    ..omega_in
                },
                V3 {
                    x: omega_in.y.mul_add(qd, omega_dot_in.x),
                    y: omega_in.x.neg_mul_add(qd, omega_dot_in.y),
                    z: omega_dot_in.z + qdd,
                },
            ),
            Motion::Prismatic => {
                let twice_qd = qd + qd;
                accel = V3 {
                    x: omega_in.y.mul_add(twice_qd, accel.x),
                    y: omega_in.x.neg_mul_add(twice_qd, accel.y),
                    z: accel.z + qdd,
                };
                (omega_in, omega_dot_in)
            }
        };
        store_transform(model, data, i, &rotation, translation);
        data.omega[slot] = omega;
        data.omega_dot[slot] = omega_dot;
        data.accel[slot] = accel;

        let mass = Lanes::splat(model.mass[i]);
        let first_moment = V3::splat(model.mass_com[i]);
        let inertia = &model.inertia_about_origin[i];
        let linear = V3 {
            x: accel.x * mass,
            y: accel.y * mass,
            z: accel.z * mass,
        };
        data.force[slot] =
            omega.cross_add(omega.cross(first_moment), omega_dot.cross_add(first_moment, linear));
        data.moment[slot] = first_moment.cross_add(
            accel,
            omega.cross_add(
                const_mat_mul(inertia, omega),
                const_mat_mul(inertia, omega_dot),
            ),
        );
    }
    for i in (0..n).rev() {
        let slot = i + 1;
        let force = data.force[slot];
        let moment = data.moment[slot];
        data.tau[i] = match model.motion[i] {
            Motion::Revolute => moment.z,
            Motion::Prismatic => force.z,
        };
        let parent = model.parent_slot[i] as usize;
        if parent == 0 {
            continue; // the fixed base takes the wrench; nothing is computed for it
        }
        let (rotation, translation) = stored_transform(model, data, i);
        let force_in_parent = rotation.mul_vec(force);
        data.force[parent] += force_in_parent;
        data.moment[parent] = translation.cross_add(
            force_in_parent,
            rotation.mul_vec_add(moment, data.moment[parent]),
        );
    }
}
