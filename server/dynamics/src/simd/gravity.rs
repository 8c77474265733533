//! Gravity torques on a block of configurations (see `dynamics::gravity` for the method).

use super::data::{SimdData, Turn};
use super::joint::{add_in_parent_axes, lever, to_joint_axes, turn_from_joint, turn_to_joint};
use super::lanes::lanes_sin_cos;
use super::lanes::{Lanes, V3};
use crate::model::{Model, Motion};

/// The first moment of each subtree travels in `bodies[..].moment`.
#[inline(always)]
pub(crate) fn gravity_block(model: &Model, data: &mut SimdData) {
    let n = model.dof();
    let joints = &model.constants()[..n];
    data.bodies[0].accel = V3::splat(-model.gravity());
    for (i, joint) in joints.iter().enumerate() {
        let accel = to_joint_axes(joint, &data.bodies[joint.parent_slot].accel);
        let accel = match joint.motion {
            Motion::Revolute => {
                let (sin, cos) = lanes_sin_cos(data.q(i));
                data.turns[i] = Turn { cos, sin };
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
        let subtree_mass = Lanes::splat(joint.subtree_mass);
        let first_moment_zero = match joint.motion {
            Motion::Revolute => {
                data.tau[i] = first_moment.x.mul_sub(accel.y, first_moment.y * accel.x);
                let Turn { cos, sin } = data.turns[i];
                turn_from_joint(cos, sin, first_moment)
            }
            Motion::Prismatic => {
                data.tau[i] = accel.z * subtree_mass;
                first_moment
            }
        };
        if joint.parent_slot == 0 {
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
}
