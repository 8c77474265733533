//! Gravity torques g(q) = τ(q, 0, 0), cheaper than a full RNEA: with no motion every body feels
//! the same uniform acceleration −g, so the wrench through joint i is (M_i a_i, h_i × a_i), where
//! M_i is the mass carried by the joint and h_i the first mass moment of everything it carries
//! about its origin. One outward pass for the rotations, one inward pass for h; one text,
//! `gravity_recursion`, for one configuration and for the lane blocks of a batch.

use super::data::Data;
use super::free_flyer::world_from_base;
use super::input::{check_call, InputError};
use super::joint::{add_in_parent_axes, lever, to_joint_axes, turn_from_joint, turn_to_joint};
use super::workspace::{CosSin, Workspace};
use crate::model::{Model, Motion};
use crate::real::Real;
use crate::vec3::V3;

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
    let (n, nq) = (model.dof(), model.nq());
    let work = &mut data.work;
    work.input[..nq].copy_from_slice(&q[..nq]);
    gravity_recursion(model, work);
    tau[..n].copy_from_slice(&work.tau[..n]);
}

/// g(q) for the configuration(s) in `data.input` (q), into `data.tau`; leaves cos q and sin q
/// in `data.cos_sin`. The first moment of each subtree travels in `bodies[..].moment`. A
/// free-flyer's base feels −Rᵀ g; its wrench (τ's first six entries) is (M a, h × a) for the
/// whole robot's mass M and first moment h about the base origin.
#[inline(always)]
pub(crate) fn gravity_recursion<T: Real>(model: &Model, data: &mut Workspace<T>) {
    let joints = model.constants();
    let base_dofs = model.base_dofs();
    let gravity = V3::splat(-model.gravity());
    let base = model.base();
    data.bodies[0].accel = match base {
        Some(_) => world_from_base(data).apply_transposed(gravity),
        None => gravity,
    };
    if let Some(base) = base {
        data.bodies[0].moment = V3::splat(base.mass_com);
    }
    for (i, joint) in joints.iter().enumerate() {
        let accel = to_joint_axes(joint, &data.bodies[joint.parent_slot].accel);
        let accel = match joint.motion {
            Motion::Revolute => {
                let (sin, cos) = data.q(i).sin_cos();
                data.cos_sin[i] = CosSin { cos, sin };
                turn_to_joint(cos, sin, accel)
            }
            Motion::Prismatic => accel,
        };
        let body = &mut data.bodies[i + 1];
        body.accel = accel;
        body.moment = V3::splat(joint.mass_com);
    }
    for (i, joint) in joints.iter().enumerate().rev() {
        let body = &data.bodies[i + 1];
        let (accel, first_moment) = (body.accel, body.moment);
        let subtree_mass = T::splat(joint.subtree_mass);
        let first_moment_zero = match joint.motion {
            Motion::Revolute => {
                data.tau[base_dofs + i] = first_moment.x.mul_sub(accel.y, first_moment.y * accel.x);
                let CosSin { cos, sin } = data.cos_sin[i];
                turn_from_joint(cos, sin, first_moment)
            }
            Motion::Prismatic => {
                data.tau[base_dofs + i] = accel.z * subtree_mass;
                first_moment
            }
        };
        if joint.parent_slot == 0 && base.is_none() {
            continue;
        }
        // First moment of the subtree about the parent's origin, in the joint's zero axes.
        let lever = lever(joint, data.q(i));
        let about_parent = V3 {
            x: lever.x.mul_add(subtree_mass, first_moment_zero.x),
            y: lever.y.mul_add(subtree_mass, first_moment_zero.y),
            z: lever.z.mul_add(subtree_mass, first_moment_zero.z),
        };
        add_in_parent_axes(
            joint,
            about_parent,
            &mut data.bodies[joint.parent_slot].moment,
        );
    }
    if let Some(base) = base {
        let root = &data.bodies[0];
        let (accel, first_moment) = (root.accel, root.moment);
        let force = accel.times(T::splat(base.subtree_mass));
        let moment = first_moment.cross(accel);
        data.tau[..6].copy_from_slice(&[force.x, force.y, force.z, moment.x, moment.y, moment.z]);
    }
}
