//! How a joint moves its body, for every recursion and every number type. Every joint moves
//! along or about its local z axis (the model aligns joint frames at build time), and its
//! parent_from_joint is a constant rotation r (usually a signed axis permutation, see
//! `model::axes`) followed, for a revolute joint, by Rz(q). Vectors cross a joint in two steps:
//! r (pick and negate components, or a matrix product) and the turn by q (four fused
//! operations); the inward pass only needs cos q and sin q kept from the outward one.

use crate::model::{JointAxes, JointConstants, Motion};
use crate::real::Real;
use crate::vec3::{const_mat_mul, const_mat_mul_add, const_tr_mul, V3};

/// Runs `$f::<A, B, C>($args)` with the permutation `$source` as constants, or `$general`
/// for anything else: one predictable branch per call instead of run-time component indices,
/// which go through memory (a store and a dependent load per component).
macro_rules! by_permutation {
    ($source:expr, $f:ident($($args:expr),*), $general:expr) => {
        match $source {
            [0, 1, 2] => $f::<_, 0, 1, 2>($($args),*),
            [0, 2, 1] => $f::<_, 0, 2, 1>($($args),*),
            [1, 0, 2] => $f::<_, 1, 0, 2>($($args),*),
            [1, 2, 0] => $f::<_, 1, 2, 0>($($args),*),
            [2, 0, 1] => $f::<_, 2, 0, 1>($($args),*),
            [2, 1, 0] => $f::<_, 2, 1, 0>($($args),*),
            _ => $general,
        }
    };
}

/// Joint component k = sign[k] · parent component (A, B, C)[k].
#[inline(always)]
fn gather<T: Real, const A: usize, const B: usize, const C: usize>(
    v: &V3<T>,
    sign: &[f64; 3],
) -> V3<T> {
    V3 {
        x: v.component(A).scale(sign[0]),
        y: v.component(B).scale(sign[1]),
        z: v.component(C).scale(sign[2]),
    }
}

/// acc + the joint-axes vector v in parent axes: parent component (A, B, C)[k] gets
/// sign[k] · v_k.
#[inline(always)]
fn scatter_add<T: Real, const A: usize, const B: usize, const C: usize>(
    v: &V3<T>,
    sign: &[f64; 3],
    acc: &V3<T>,
) -> V3<T> {
    let mut out = [acc.x, acc.y, acc.z];
    out[A] = v.x.mul_add(T::splat(sign[0]), out[A]);
    out[B] = v.y.mul_add(T::splat(sign[1]), out[B]);
    out[C] = v.z.mul_add(T::splat(sign[2]), out[C]);
    V3 {
        x: out[0],
        y: out[1],
        z: out[2],
    }
}

/// A parent-frame vector in the joint's axes at q = 0: rᵀ v.
#[inline(always)]
pub(crate) fn to_joint_axes<T: Real>(joint: &JointConstants, v: &V3<T>) -> V3<T> {
    match joint.axes {
        JointAxes::SignedPermutation { source, sign } => by_permutation!(
            source,
            gather(v, &sign),
            const_tr_mul(&joint.parent_from_joint_rotation, *v)
        ),
        JointAxes::General => const_tr_mul(&joint.parent_from_joint_rotation, *v),
    }
}

/// parent += r v, for v in the joint's axes at q = 0.
#[inline(always)]
pub(crate) fn add_in_parent_axes<T: Real>(joint: &JointConstants, v: V3<T>, parent: &mut V3<T>) {
    *parent = match joint.axes {
        JointAxes::SignedPermutation { source, sign } => by_permutation!(
            source,
            scatter_add(&v, &sign, parent),
            const_mat_mul_add(&joint.parent_from_joint_rotation, v, *parent)
        ),
        JointAxes::General => const_mat_mul_add(&joint.parent_from_joint_rotation, v, *parent),
    }
}

/// r v: a vector in the joint's zero-position axes in the parent's axes.
#[inline(always)]
pub(crate) fn in_parent_axes<T: Real>(joint: &JointConstants, v: V3<T>) -> V3<T> {
    match joint.axes {
        JointAxes::SignedPermutation { source, sign } => by_permutation!(
            source,
            scatter_add(&v, &sign, &V3::<T>::ZERO),
            const_mat_mul(&joint.parent_from_joint_rotation, v)
        ),
        JointAxes::General => const_mat_mul(&joint.parent_from_joint_rotation, v),
    }
}

/// Rz(q)ᵀ u: from the joint's zero-position axes to the joint frame at q.
#[inline(always)]
pub(crate) fn turn_to_joint<T: Real>(cos: T, sin: T, u: V3<T>) -> V3<T> {
    V3 {
        x: u.x.mul_add(cos, u.y * sin),
        y: u.y.mul_sub(cos, u.x * sin),
        z: u.z,
    }
}

/// Rz(q) v: back from the joint frame at q to the zero-position axes.
#[inline(always)]
pub(crate) fn turn_from_joint<T: Real>(cos: T, sin: T, v: V3<T>) -> V3<T> {
    V3 {
        x: v.x.mul_sub(cos, v.y * sin),
        y: v.y.mul_add(cos, v.x * sin),
        z: v.z,
    }
}

/// The joint origin in its zero-position axes (a prismatic joint's moves by q along z).
#[inline(always)]
pub(crate) fn lever<T: Real>(joint: &JointConstants, q: T) -> V3<T> {
    let lever = V3::splat(joint.lever_in_joint_axes);
    match joint.motion {
        Motion::Revolute => lever,
        Motion::Prismatic => V3 {
            z: lever.z + q,
            ..lever
        },
    }
}
