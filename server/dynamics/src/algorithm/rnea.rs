//! Inverse dynamics by the recursive Newton–Euler algorithm (Craig, ch. 6):
//! outward iteration of body velocities and accelerations, Newton and Euler equations at each
//! body's centre of mass, inward iteration of forces and moments, projection on the joint axis.
//! Gravity enters as an acceleration −g of the fixed base.

use glam::DVec3;

use super::data::Data;
use super::input::{check_call, InputError};
use super::joint::{joint_transform, to_child};
use crate::loads::Loads;
use crate::model::{Model, Motion};

/// τ = M(q) q̈ + C(q, q̇) q̇ + g(q). Checks every input; writes `tau`.
pub fn rnea(
    model: &Model,
    data: &mut Data,
    q: &[f64],
    qd: &[f64],
    qdd: &[f64],
    tau: &mut [f64],
) -> Result<(), InputError> {
    rnea_with_loads(model, data, q, qd, qdd, &Loads::NONE, tau)
}

/// [`rnea`] with external wrenches and the friction switch of `loads`: the torques that give
/// q̈ while the wrenches act.
pub fn rnea_with_loads(
    model: &Model,
    data: &mut Data,
    q: &[f64],
    qd: &[f64],
    qdd: &[f64],
    loads: &Loads,
    tau: &mut [f64],
) -> Result<(), InputError> {
    check_call(
        model,
        data,
        &[("q", q), ("qd", qd), ("qdd", qdd)],
        Some(("tau", tau.len())),
    )?;
    rnea_loaded_unchecked(model, data, q, qd, qdd, loads, tau);
    super::input::check_result(tau)
}

/// The kernel behind [`rnea`]; inputs must have `model.dof()` finite entries and `data` must
/// fit the model (slices are still bounds-checked, so a violation panics rather than misreads).
pub fn rnea_unchecked(
    model: &Model,
    data: &mut Data,
    q: &[f64],
    qd: &[f64],
    qdd: &[f64],
    tau: &mut [f64],
) {
    rnea_loaded_unchecked(model, data, q, qd, qdd, &Loads::NONE, tau)
}

/// The kernel behind [`rnea_with_loads`]; same contract as [`rnea_unchecked`].
pub fn rnea_loaded_unchecked(
    model: &Model,
    data: &mut Data,
    q: &[f64],
    qd: &[f64],
    qdd: &[f64],
    loads: &Loads,
    tau: &mut [f64],
) {
    let n = model.dof();
    let friction = loads.applies_friction(model);
    let (q, qd, qdd, tau) = (&q[..n], &qd[..n], &qdd[..n], &mut tau[..n]);
    data.omega[0] = DVec3::ZERO;
    data.omega_dot[0] = DVec3::ZERO;
    data.accel[0] = -model.gravity();
    data.force[0] = DVec3::ZERO;
    data.moment[0] = DVec3::ZERO;

    // Outward: velocities and accelerations, then the body's own Newton–Euler wrench.
    for i in 0..n {
        let slot = i + 1;
        let joint = &model.constants()[i];
        let parent = joint.parent_slot;
        let (rotation, translation) = joint_transform(joint, q[i]);
        let omega_parent = data.omega[parent];
        let omega_dot_parent = data.omega_dot[parent];
        // Acceleration of this joint's origin, still in the parent frame.
        let accel_parent = data.accel[parent]
            + omega_dot_parent.cross(translation)
            + omega_parent.cross(omega_parent.cross(translation));

        let omega_in = to_child(&rotation, omega_parent);
        let omega_dot_in = to_child(&rotation, omega_dot_parent);
        let mut accel = to_child(&rotation, accel_parent);
        let (omega, omega_dot) = match joint.motion {
            Motion::Revolute => (
                DVec3::new(omega_in.x, omega_in.y, omega_in.z + qd[i]),
                // ω_in × (q̇ z) + q̈ z
                DVec3::new(
                    omega_dot_in.x + omega_in.y * qd[i],
                    omega_dot_in.y - omega_in.x * qd[i],
                    omega_dot_in.z + qdd[i],
                ),
            ),
            Motion::Prismatic => {
                // 2 ω × (ḋ z) + d̈ z
                accel += DVec3::new(2.0 * omega_in.y * qd[i], -2.0 * omega_in.x * qd[i], qdd[i]);
                (omega_in, omega_dot_in)
            }
        };
        data.rotation[slot] = rotation;
        data.translation[slot] = translation;
        data.omega[slot] = omega;
        data.omega_dot[slot] = omega_dot;
        data.accel[slot] = accel;

        let com = joint.com;
        let accel_com = accel + omega_dot.cross(com) + omega.cross(omega.cross(com));
        let force = accel_com * joint.mass;
        let inertia = joint.inertia_about_com;
        let moment_com = inertia * omega_dot + omega.cross(inertia * omega);
        data.force[slot] = force;
        data.moment[slot] = moment_com + com.cross(force);
    }

    // What the environment applies to a body, it need not get from its joint.
    for wrench in loads.wrenches() {
        data.force[wrench.body + 1] -= wrench.force;
        data.moment[wrench.body + 1] -= wrench.moment;
    }

    // Inward: joint torque, then hand the joint wrench to the parent.
    for i in (0..n).rev() {
        let slot = i + 1;
        let force = data.force[slot];
        let moment = data.moment[slot];
        let joint = &model.constants()[i];
        // The rotor's reflected inertia (0 unless the model has it) and the joint's friction.
        tau[i] = match joint.motion {
            Motion::Revolute => moment.z,
            Motion::Prismatic => force.z,
        } + joint.armature * qdd[i];
        if friction {
            tau[i] += joint.friction.torque(qd[i]);
        }
        let parent = joint.parent_slot;
        let rotation = data.rotation[slot];
        let force_in_parent = rotation * force;
        data.force[parent] += force_in_parent;
        data.moment[parent] += rotation * moment + data.translation[slot].cross(force_in_parent);
    }
}
