//! Joint frames for the lane kernels. A revolute joint's parent_from_joint is a constant
//! rotation r (usually a signed axis permutation, see `model::axes`) followed by Rz(q); vectors
//! cross it in two steps: r (pick and negate components, or a matrix product) and the turn by q
//! (four fused operations). The inward pass only needs cos q and sin q kept from the outward one.

use super::data::{SimdData, Turn};
use super::lanes::{const_mat_mul, const_mat_mul_add, const_tr_mul, lanes_sin_cos, Lanes, V3};
use crate::model::{JointAxes, JointConstants, Model, Motion};

/// cos q and sin q of every revolute joint of the block, into `data.turns`. Independent of
/// the recursions, they fill the pipelines better in one run than interleaved with them.
#[inline(always)]
pub(crate) fn update_turns(model: &Model, data: &mut SimdData) {
    for (i, joint) in model.constants().iter().enumerate() {
        if joint.motion == Motion::Revolute {
            let (sin, cos) = lanes_sin_cos(data.q(i));
            data.turns[i] = Turn { cos, sin };
        }
    }
}

/// A parent-frame vector in the joint's axes at q = 0: rᵀ v.
#[inline(always)]
pub(crate) fn to_joint_axes(joint: &JointConstants, v: &V3) -> V3 {
    match joint.axes {
        JointAxes::SignedPermutation { source, sign } => V3 {
            x: v.component(source[0]).scale(sign[0]),
            y: v.component(source[1]).scale(sign[1]),
            z: v.component(source[2]).scale(sign[2]),
        },
        JointAxes::General => const_tr_mul(&joint.parent_from_joint_rotation, *v),
    }
}

/// parent += r v, for v in the joint's axes at q = 0.
#[inline(always)]
pub(crate) fn add_in_parent_axes(joint: &JointConstants, v: V3, parent: &mut V3) {
    match joint.axes {
        JointAxes::SignedPermutation { source, sign } => {
            for (k, (&j, &sign)) in source.iter().zip(&sign).enumerate() {
                let target = parent.component_mut(j);
                *target = v.component(k).mul_add(Lanes::splat(sign), *target);
            }
        }
        JointAxes::General => {
            *parent = const_mat_mul_add(&joint.parent_from_joint_rotation, v, *parent)
        }
    }
}

/// r v: a vector in the joint's zero-position axes in the parent's axes.
#[inline(always)]
pub(crate) fn in_parent_axes(joint: &JointConstants, v: V3) -> V3 {
    match joint.axes {
        JointAxes::SignedPermutation { source, sign } => {
            let mut parent = V3::ZERO;
            for (k, (&j, &sign)) in source.iter().zip(&sign).enumerate() {
                *parent.component_mut(j) = v.component(k).scale(sign);
            }
            parent
        }
        JointAxes::General => const_mat_mul(&joint.parent_from_joint_rotation, v),
    }
}

/// Rz(q)ᵀ u: from the joint's zero-position axes to the joint frame at q.
#[inline(always)]
pub(crate) fn turn_to_joint(cos: Lanes, sin: Lanes, u: V3) -> V3 {
    V3 {
        x: u.x.mul_add(cos, u.y * sin),
        y: u.y.mul_sub(cos, u.x * sin),
        z: u.z,
    }
}

/// Rz(q) v: back from the joint frame at q to the zero-position axes.
#[inline(always)]
pub(crate) fn turn_from_joint(cos: Lanes, sin: Lanes, v: V3) -> V3 {
    V3 {
        x: v.x.mul_sub(cos, v.y * sin),
        y: v.y.mul_add(cos, v.x * sin),
        z: v.z,
    }
}

/// The joint origin in its zero-position axes (a prismatic joint's moves by q along z).
#[inline(always)]
pub(crate) fn lever(joint: &JointConstants, q: Lanes) -> V3 {
    let lever = V3::splat(joint.lever_in_joint_axes);
    match joint.motion {
        Motion::Revolute => lever,
        Motion::Prismatic => V3 {
            z: lever.z + q,
            ..lever
        },
    }
}
