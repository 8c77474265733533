//! The joint-side terms added to the rigid-body τ of a block: the rotors' reflected inertia
//! (armature · q̈) where the model was built with it, and joint friction where the request's
//! loads apply it.

use super::data::SimdData;
use super::lanes::{Lanes, W};
use crate::loads::Loads;
use crate::model::Model;

/// τ += armature · q̈ (q̈ from the block's third field), and friction(q̇) where `loads` apply it.
#[inline(always)]
pub(crate) fn add_joint_terms(model: &Model, loads: &Loads, data: &mut SimdData) {
    if model.has_armature() {
        for (j, joint) in model.constants().iter().enumerate() {
            data.tau[j] = data
                .qdd(j)
                .mul_add(Lanes::splat(joint.armature), data.tau[j]);
        }
    }
    if loads.applies_friction(model) {
        // Its Coulomb part has a sign: lane by lane.
        for (j, joint) in model.constants().iter().enumerate() {
            let qd = data.qd(j);
            for l in 0..W {
                data.tau[j].0[l] += joint.friction.torque(qd.0[l]);
            }
        }
    }
}
