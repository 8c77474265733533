//! The composite rigid body algorithm on a block of configurations, one per lane: the same
//! recursion as `dynamics::algorithm::crba` (composite inertias about each body origin, in
//! body axes; for each joint the wrench a unit joint acceleration needs, carried to the root),
//! every multiply a SIMD multiply. Frames cross joints in the two steps of `joint`: the turn
//! by q, then the constant rotation into the parent's axes.

use super::data::{Composite, SimdData, Sym3};
use super::lanes::Lanes;
use crate::algorithm::joint::{in_parent_axes, lever, turn_from_joint};
use crate::model::{JointAxes, JointConstants, Model, Motion};
use crate::vec3::V3;

/// M(q) for the block held in `data.input` (q only is read), row-major into `data.mass`;
/// `data.turns` must already hold cos q and sin q (`joint::update_turns`).
#[inline(always)]
pub(crate) fn crba_block_with_turns(model: &Model, data: &mut SimdData) {
    let n = model.dof();
    let joints = &model.constants()[..n];
    for (composite, joint) in data.composites.iter_mut().zip(joints) {
        *composite = Composite {
            mass: Lanes::splat(joint.mass),
            first_moment: V3::splat(joint.mass_com),
            inertia: Sym3::splat(&joint.inertia_about_origin),
        };
    }
    // Entries of joints on different branches stay zero.
    data.mass[..n * n].fill(Lanes::ZERO);
    for (i, joint) in joints.iter().enumerate().rev() {
        let Composite {
            mass,
            first_moment,
            inertia,
        } = data.composites[i];
        // The wrench (force, moment about the origin) that moves the composite body by the
        // joint's unit motion: a turn about z, or a slide along z.
        let (mut force, mut moment) = match joint.motion {
            Motion::Revolute => (
                V3 {
                    x: -first_moment.y,
                    y: first_moment.x,
                    z: Lanes::ZERO,
                },
                V3 {
                    x: inertia.get(0, 2),
                    y: inertia.get(1, 2),
                    z: inertia.get(2, 2),
                },
            ),
            Motion::Prismatic => (
                V3 {
                    x: Lanes::ZERO,
                    y: Lanes::ZERO,
                    z: mass,
                },
                V3 {
                    x: first_moment.y,
                    y: -first_moment.x,
                    z: Lanes::ZERO,
                },
            ),
        };
        data.mass[i * n + i] =
            along_axis(joint.motion, &force, &moment) + Lanes::splat(joint.armature);
        // Down the chain: the same wrench at each ancestor's joint gives column i's entries.
        let mut j = i;
        while joints[j].parent_slot != 0 {
            (force, moment) = wrench_in_parent(&joints[j], data, j, force, moment);
            j = joints[j].parent_slot - 1;
            let value = along_axis(joints[j].motion, &force, &moment);
            data.mass[i * n + j] = value;
            data.mass[j * n + i] = value;
        }
        if joint.parent_slot != 0 {
            add_to_parent(joint, data, i);
        }
    }
}

/// The joint's share of a wrench: the moment about z (revolute) or the force along z.
#[inline(always)]
fn along_axis(motion: Motion, force: &V3, moment: &V3) -> Lanes {
    match motion {
        Motion::Revolute => moment.z,
        Motion::Prismatic => force.z,
    }
}

/// A wrench on body `i` (about its origin, in its axes) as the same wrench about the parent
/// body's origin, in the parent's axes.
#[inline(always)]
fn wrench_in_parent(
    joint: &JointConstants,
    data: &SimdData,
    i: usize,
    force: V3,
    moment: V3,
) -> (V3, V3) {
    let (force, moment) = match joint.motion {
        Motion::Revolute => {
            let turn = data.turns[i];
            (
                turn_from_joint(turn.cos, turn.sin, force),
                turn_from_joint(turn.cos, turn.sin, moment),
            )
        }
        Motion::Prismatic => (force, moment),
    };
    let moment = if joint.at_parent_origin {
        moment
    } else {
        lever(joint, data.q(i)).cross_add(force, moment)
    };
    (in_parent_axes(joint, force), in_parent_axes(joint, moment))
}

/// Adds body `i`'s composite inertia, moved to the parent's origin and axes, to the parent's.
#[inline(always)]
fn add_to_parent(joint: &JointConstants, data: &mut SimdData, i: usize) {
    let Composite {
        mass,
        mut first_moment,
        mut inertia,
    } = data.composites[i];
    // Into the joint's zero-position axes.
    if joint.motion == Motion::Revolute {
        let turn = data.turns[i];
        first_moment = turn_from_joint(turn.cos, turn.sin, first_moment);
        inertia = inertia.turned_about_z(turn.cos, turn.sin);
    }
    // About the parent's origin (p: the joint origin there): I + (m|p|² + 2 p·h) E − p (m p +
    // h)ᵀ − h pᵀ, and h + m p.
    if !joint.at_parent_origin {
        let p = lever(joint, data.q(i));
        let p_dot_h = p.x.mul_add(
            first_moment.x,
            p.y.mul_add(first_moment.y, p.z * first_moment.z),
        );
        let p_squared = p.x.mul_add(p.x, p.y.mul_add(p.y, p.z * p.z));
        let diagonal = mass.mul_add(p_squared, p_dot_h + p_dot_h);
        let mp = V3 {
            x: p.x * mass,
            y: p.y * mass,
            z: p.z * mass,
        };
        let mp_h = mp + first_moment;
        for a in 0..3 {
            for b in a..3 {
                let mut shift = p.component(a).neg_mul_add(
                    *mp_h.component(b),
                    -(*first_moment.component(a) * *p.component(b)),
                );
                if a == b {
                    shift = shift + diagonal;
                }
                *inertia.get_mut(a, b) = inertia.get(a, b) + shift;
            }
        }
        first_moment = first_moment + mp;
    }
    // Into the parent's axes, added to the parent's composite.
    let parent = joint.parent_slot - 1;
    let first_moment = in_parent_axes(joint, first_moment);
    let target = &mut data.composites[parent];
    target.mass = target.mass + mass;
    target.first_moment = target.first_moment + first_moment;
    match joint.axes {
        JointAxes::SignedPermutation { source, sign } => {
            // Axis k of the joint is the parent's axis source[k] times sign[k].
            for a in 0..3 {
                for b in a..3 {
                    let entry = target.inertia.get_mut(source[a], source[b]);
                    *entry = inertia
                        .get(a, b)
                        .mul_add(Lanes::splat(sign[a] * sign[b]), *entry);
                }
            }
        }
        JointAxes::General => {
            let r = &joint.parent_from_joint_rotation;
            // r I rᵀ: first r I (full 3 × 3), then its products with r's rows.
            let mut r_inertia = [[Lanes::ZERO; 3]; 3];
            for (a, row) in r_inertia.iter_mut().enumerate() {
                for (b, value) in row.iter_mut().enumerate() {
                    *value = inertia.get(2, b).mul_add(
                        Lanes::splat(r.col(2)[a]),
                        inertia.get(1, b).mul_add(
                            Lanes::splat(r.col(1)[a]),
                            inertia.get(0, b).scale(r.col(0)[a]),
                        ),
                    );
                }
            }
            for a in 0..3 {
                for b in a..3 {
                    let entry = target.inertia.get_mut(a, b);
                    *entry = r_inertia[a][2].mul_add(
                        Lanes::splat(r.col(2)[b]),
                        r_inertia[a][1].mul_add(
                            Lanes::splat(r.col(1)[b]),
                            r_inertia[a][0].mul_add(Lanes::splat(r.col(0)[b]), *entry),
                        ),
                    );
                }
            }
        }
    }
}
