//! The recursive Newton–Euler algorithm on a block of configurations, one per lane: the same
//! recursion as `dynamics::rnea`, every multiply a SIMD multiply.

use super::data::{SimdData, Turn};
use super::joint::{
    add_in_parent_axes, lever, to_joint_axes, turn_from_joint, turn_to_joint, update_turns,
};
use super::lanes::{const_mat_mul, Lanes, V3};
use crate::loads::Loads;
use crate::model::{Model, Motion};

/// τ for the block held in `data.input`, into `data.tau`.
///
/// The same recursion as the scalar kernel, with each body's Newton–Euler wrench taken about
/// the body-frame origin instead of the centre of mass (inertia moved there by the parallel-axis
/// theorem when the model is built): f = m a + ω̇ × h + ω × (ω × h), n = I_o ω̇ + ω × (I_o ω) +
/// h × a with h = m c. Equal to Craig's form, with fewer operations; every product is fused.
/// The parent's motion is first read in the joint's zero-position axes (see `joint`), where
/// the joint origin's acceleration is formed, then turned by q. `AVX2`: as in `update_turns`.
#[inline(always)]
pub(crate) fn rnea_block<const AVX2: bool>(model: &Model, loads: &Loads, data: &mut SimdData) {
    let n = model.dof();
    let joints = &model.constants()[..n];
    data.bodies[0].omega = V3::ZERO;
    data.bodies[0].omega_dot = V3::ZERO;
    data.bodies[0].accel = V3::splat(-model.gravity());
    update_turns::<AVX2>(model, data);
    for (i, joint) in joints.iter().enumerate() {
        let q = data.q(i);
        let (qd, qdd) = (data.qd(i), data.qdd(i));
        let parent = &data.bodies[joint.parent_slot];
        let w = to_joint_axes(joint, &parent.omega);
        let w_dot = to_joint_axes(joint, &parent.omega_dot);
        let accel_parent = to_joint_axes(joint, &parent.accel);
        // Acceleration of the joint origin. Constant zeros cannot be folded away by the
        // compiler (0 · x is not 0 for every x), so a joint at its parent's origin is spelled out.
        let accel_origin = if joint.at_parent_origin {
            accel_parent
        } else {
            let lever = lever(joint, q);
            w.cross_add(w.cross(lever), w_dot.cross_add(lever, accel_parent))
        };
        let (omega, omega_dot, accel) = match joint.motion {
            Motion::Revolute => {
                let Turn { cos, sin } = data.turns[i];
                let omega_in = turn_to_joint(cos, sin, w);
                let omega_dot_in = turn_to_joint(cos, sin, w_dot);
                (
                    V3 {
                        z: omega_in.z + qd,
                        ..omega_in
                    },
                    // ω_in × (q̇ z) + q̈ z
                    V3 {
                        x: omega_in.y.mul_add(qd, omega_dot_in.x),
                        y: omega_in.x.neg_mul_add(qd, omega_dot_in.y),
                        z: omega_dot_in.z + qdd,
                    },
                    turn_to_joint(cos, sin, accel_origin),
                )
            }
            Motion::Prismatic => {
                // 2 ω × (ḋ z) + d̈ z
                let twice_qd = qd + qd;
                let accel = V3 {
                    x: w.y.mul_add(twice_qd, accel_origin.x),
                    y: w.x.neg_mul_add(twice_qd, accel_origin.y),
                    z: accel_origin.z + qdd,
                };
                (w, w_dot, accel)
            }
        };

        let mass = Lanes::splat(joint.mass);
        let first_moment = V3::splat(joint.mass_com);
        let inertia = &joint.inertia_about_origin;
        let linear = V3 {
            x: accel.x * mass,
            y: accel.y * mass,
            z: accel.z * mass,
        };
        let body = &mut data.bodies[i + 1];
        body.omega = omega;
        body.omega_dot = omega_dot;
        body.accel = accel;
        body.force = omega.cross_add(
            omega.cross(first_moment),
            omega_dot.cross_add(first_moment, linear),
        );
        body.moment = first_moment.cross_add(
            accel,
            omega.cross_add(
                const_mat_mul(inertia, omega),
                const_mat_mul(inertia, omega_dot),
            ),
        );
    }
    // What the environment applies to a body, it need not get from its joint.
    for wrench in loads.wrenches() {
        let body = &mut data.bodies[wrench.body + 1];
        body.force = V3::splat(-wrench.force) + body.force;
        body.moment = V3::splat(-wrench.moment) + body.moment;
    }
    for (i, joint) in joints.iter().enumerate().rev() {
        let body = &data.bodies[i + 1];
        let (force, moment) = (body.force, body.moment);
        let (force_zero, moment_zero) = match joint.motion {
            Motion::Revolute => {
                data.tau[i] = moment.z;
                let Turn { cos, sin } = data.turns[i];
                (
                    turn_from_joint(cos, sin, force),
                    turn_from_joint(cos, sin, moment),
                )
            }
            Motion::Prismatic => {
                data.tau[i] = force.z;
                (force, moment)
            }
        };
        if joint.parent_slot == 0 {
            continue; // the fixed base takes the wrench; nothing is computed for it
        }
        // The wrench about the parent's origin, still in the joint's zero-position axes.
        let moment_zero = if joint.at_parent_origin {
            moment_zero
        } else {
            lever(joint, data.q(i)).cross_add(force_zero, moment_zero)
        };
        let parent = &mut data.bodies[joint.parent_slot];
        add_in_parent_axes(joint, force_zero, &mut parent.force);
        add_in_parent_axes(joint, moment_zero, &mut parent.moment);
    }
}
