//! Gravity torques on a block of configurations (see `dynamics::gravity` for the method).

use super::data::SimdData;
use super::lanes::V3;
use super::rnea::{joint_transform, store_transform, stored_transform};
use crate::model::{Model, Motion};

#[inline(always)]
pub(crate) fn gravity_block(model: &Model, data: &mut SimdData) {
    let n = model.dof;
    data.accel[0] = V3::splat(-model.gravity);
    for i in 0..n {
        let slot = i + 1;
        let parent = model.parent_slot[i] as usize;
        let (rotation, translation) = joint_transform(model, i, data.q(i));
        data.accel[slot] = rotation.tr_mul_vec(data.accel[parent]);
        store_transform(model, data, i, &rotation, translation);
        data.moment[slot] = V3::splat(model.mass_com[i]);
    }
    data.moment[0] = V3::ZERO;
    for i in (0..n).rev() {
        let slot = i + 1;
        let accel = data.accel[slot];
        let first_moment = data.moment[slot];
        data.tau[i] = match model.motion[i] {
            Motion::Revolute => first_moment.x * accel.y - first_moment.y * accel.x,
            Motion::Prismatic => accel.z.scale(model.subtree_mass[i]),
        };
        let parent = model.parent_slot[i] as usize;
        let (rotation, translation) = stored_transform(model, data, i);
        data.moment[parent] +=
            rotation.mul_vec(first_moment) + translation.scale(model.subtree_mass[i]);
    }
}
