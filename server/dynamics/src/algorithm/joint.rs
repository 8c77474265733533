//! The joint transform at q, shared by the scalar algorithms. Every joint moves along or about
//! its local z axis (the model aligns joint frames at build time).

use glam::{DMat3, DVec3};

use crate::model::{JointConstants, Motion};
use crate::sincos::sin_cos_one;

/// `parent_from_joint` of a dof at position `q`: for a revolute joint the constant rotation
/// times Rz(q) (only the first two columns change), for a prismatic one the constant rotation
/// and the origin moved by q along the joint axis.
#[inline(always)]
pub(crate) fn joint_transform(joint: &JointConstants, q: f64) -> (DMat3, DVec3) {
    let rotation0 = joint.parent_from_joint_rotation;
    let translation0 = joint.parent_from_joint_translation;
    match joint.motion {
        Motion::Revolute => {
            let (s, c) = sin_cos_one(q);
            (
                DMat3::from_cols(
                    rotation0.x_axis * c + rotation0.y_axis * s,
                    rotation0.y_axis * c - rotation0.x_axis * s,
                    rotation0.z_axis,
                ),
                translation0,
            )
        }
        Motion::Prismatic => (rotation0, translation0 + rotation0.z_axis * q),
    }
}

/// Rᵀ v: a parent-frame vector expressed in the child frame.
#[inline(always)]
pub(crate) fn to_child(rotation: &DMat3, v: DVec3) -> DVec3 {
    DVec3::new(
        rotation.x_axis.dot(v),
        rotation.y_axis.dot(v),
        rotation.z_axis.dot(v),
    )
}
