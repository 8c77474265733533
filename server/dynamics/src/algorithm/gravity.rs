//! Gravity torques g(q) = τ(q, 0, 0), cheaper than a full RNEA: with no motion every body feels
//! the same uniform acceleration −g, so the wrench through joint i is (M_i a_i, h_i × a_i), where
//! M_i is the mass carried by the joint and h_i the first mass moment of everything it carries
//! about its origin. One outward pass for the rotations, one inward pass for h.

use glam::DVec3;

use super::data::Data;
use super::input::{check_call, InputError};
use super::joint::{joint_transform, to_child};
use crate::model::{Model, Motion};

/// τ = g(q), the torques that hold the robot still at q.
pub fn gravity(
    model: &Model,
    data: &mut Data,
    q: &[f64],
    tau: &mut [f64],
) -> Result<(), InputError> {
    check_call(model, data, &[("q", q)], Some(("tau", tau.len())))?;
    gravity_unchecked(model, data, q, tau);
    super::input::check_result(tau)
}

/// The kernel behind [`gravity`]; same contract as `rnea_unchecked`.
pub fn gravity_unchecked(model: &Model, data: &mut Data, q: &[f64], tau: &mut [f64]) {
    let n = model.dof();
    let (q, tau) = (&q[..n], &mut tau[..n]);
    data.accel[0] = -model.gravity();
    // data.moment holds h, the first mass moment, during the inward pass.
    for i in 0..n {
        let slot = i + 1;
        let joint = &model.constants()[i];
        let (rotation, translation) = joint_transform(joint, q[i]);
        data.rotation[slot] = rotation;
        data.translation[slot] = translation;
        data.accel[slot] = to_child(&rotation, data.accel[joint.parent_slot]);
        data.moment[slot] = joint.mass_com;
    }
    data.moment[0] = DVec3::ZERO;
    for i in (0..n).rev() {
        let slot = i + 1;
        let accel = data.accel[slot];
        let first_moment = data.moment[slot];
        let joint = &model.constants()[i];
        tau[i] = match joint.motion {
            // z · (h × a)
            Motion::Revolute => first_moment.x * accel.y - first_moment.y * accel.x,
            Motion::Prismatic => joint.subtree_mass * accel.z,
        };
        data.moment[joint.parent_slot] +=
            data.rotation[slot] * first_moment + data.translation[slot] * joint.subtree_mass;
    }
}
