//! Joint frames for the lane kernels. A revolute joint's parent_from_joint is a constant
//! rotation r (usually a signed axis permutation, see `model::axes`) followed by Rz(q); vectors
//! cross it in two steps: r (pick and negate components, or a matrix product) and the turn by q
//! (four fused operations). The inward pass only needs cos q and sin q kept from the outward one.

use super::data::{SimdData, Turn};
use super::lanes::{const_mat_mul, const_mat_mul_add, const_tr_mul, lanes_sin_cos, Lanes, V3};
use crate::model::{JointAxes, JointConstants, Model, Motion};

/// cos q and sin q of every revolute joint of the block, into `data.turns`. Independent of
/// the recursions, they fill the pipelines better in one run than interleaved with them.
/// `AVX2`: by the AVX2 form of the same method (see `sincos::avx2`), same results to the bit.
#[inline(always)]
pub(crate) fn update_turns<const AVX2: bool>(model: &Model, data: &mut SimdData) {
    for (i, joint) in model.constants().iter().enumerate() {
        if joint.motion == Motion::Revolute {
            if AVX2 {
                #[cfg(target_arch = "x86_64")]
                {
                    let Turn { cos, sin } = &mut data.turns[i];
                    // SAFETY: `AVX2` is true only in the block loop of the AVX2 variant, which
                    // runs only after the processor reported AVX2 and FMA (`super::dispatch`).
                    unsafe {
                        crate::sincos::avx2::sin_cos8(&data.input[i].0, &mut sin.0, &mut cos.0)
                    };
                    continue;
                }
            }
            let (sin, cos) = lanes_sin_cos(data.q(i));
            data.turns[i] = Turn { cos, sin };
        }
    }
}

/// Runs `$f::<A, B, C>($args)` with the permutation `$source` as constants, or `$general`
/// for anything else: one predictable branch per call instead of run-time component indices,
/// which go through memory (a store and a dependent load per component).
macro_rules! by_permutation {
    ($source:expr, $f:ident($($args:expr),*), $general:expr) => {
        match $source {
            [0, 1, 2] => $f::<0, 1, 2>($($args),*),
            [0, 2, 1] => $f::<0, 2, 1>($($args),*),
            [1, 0, 2] => $f::<1, 0, 2>($($args),*),
            [1, 2, 0] => $f::<1, 2, 0>($($args),*),
            [2, 0, 1] => $f::<2, 0, 1>($($args),*),
            [2, 1, 0] => $f::<2, 1, 0>($($args),*),
            _ => $general,
        }
    };
}

/// Joint component k = sign[k] · parent component (A, B, C)[k].
#[inline(always)]
fn gather<const A: usize, const B: usize, const C: usize>(v: &V3, sign: &[f64; 3]) -> V3 {
    V3 {
        x: v.component(A).scale(sign[0]),
        y: v.component(B).scale(sign[1]),
        z: v.component(C).scale(sign[2]),
    }
}

/// acc + the joint-axes vector v in parent axes: parent component (A, B, C)[k] gets
/// sign[k] · v_k.
#[inline(always)]
fn scatter_add<const A: usize, const B: usize, const C: usize>(
    v: &V3,
    sign: &[f64; 3],
    acc: &V3,
) -> V3 {
    let mut out = [acc.x, acc.y, acc.z];
    out[A] = v.x.mul_add(Lanes::splat(sign[0]), out[A]);
    out[B] = v.y.mul_add(Lanes::splat(sign[1]), out[B]);
    out[C] = v.z.mul_add(Lanes::splat(sign[2]), out[C]);
    V3 {
        x: out[0],
        y: out[1],
        z: out[2],
    }
}

/// A parent-frame vector in the joint's axes at q = 0: rᵀ v.
#[inline(always)]
pub(crate) fn to_joint_axes(joint: &JointConstants, v: &V3) -> V3 {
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
pub(crate) fn add_in_parent_axes(joint: &JointConstants, v: V3, parent: &mut V3) {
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
pub(crate) fn in_parent_axes(joint: &JointConstants, v: V3) -> V3 {
    match joint.axes {
        JointAxes::SignedPermutation { source, sign } => by_permutation!(
            source,
            scatter_add(&v, &sign, &V3::ZERO),
            const_mat_mul(&joint.parent_from_joint_rotation, v)
        ),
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
