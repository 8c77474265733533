//! The joint-space mass matrix M(q) by the composite rigid body algorithm (Featherstone,
//! "Rigid Body Dynamics Algorithms", ch. 6), in the same body frames as the Newton–Euler
//! recursion: an inward pass that accumulates each body's composite inertia (mass, first mass
//! moment and rotational inertia about the body origin, in body axes: everything the joint
//! carries) and, from it, the wrench a unit acceleration of the joint needs, carried down to
//! the root to give column i of M. Frames cross joints in the two steps of
//! `algorithm::joint`: the turn by q, then the constant rotation into the parent's axes. One
//! text, `composite_rigid_body`, for one configuration and for the lane blocks of a batch.

use nalgebra::DMatrix;

use super::data::Data;
use super::input::{check_call, InputError};
use super::joint::{in_parent_axes, lever, turn_from_joint};
use super::rnea::update_cos_sin;
use super::spatial_inertia::add_sym_in_parent_axes;
use super::workspace::{Composite, Sym3, Workspace};
use crate::model::{JointConstants, Model, Motion};
use crate::real::Real;
use crate::vec3::V3;

/// M(q), symmetric positive definite, n × n (kg·m² for revolute pairs, kg for prismatic ones).
/// Checks q; resizes nothing: `mass_matrix` must be n × n.
pub fn mass_matrix(
    model: &Model,
    data: &mut Data,
    q: &[f64],
    mass_matrix: &mut DMatrix<f64>,
) -> Result<(), InputError> {
    let n = model.dof();
    check_call(model, data, &[("q", q)], None)?;
    let (rows, cols) = mass_matrix.shape();
    if (rows, cols) != (n, n) {
        return Err(InputError::WrongShape {
            field: "M",
            rows,
            cols,
            dof: n,
        });
    }
    // nalgebra stores columns; M is symmetric, so its row-major layout is the same values.
    mass_matrix_unchecked(model, data, q, mass_matrix.as_mut_slice());
    super::input::check_result(mass_matrix.as_slice())
}

/// The kernel behind [`mass_matrix`]: writes M(q) row-major into `out` (n · n values; M is
/// symmetric, so column-major is the same). `q` must have `model.dof()` finite entries and
/// `data` must fit the model. A chain of at most eight joints on a processor with AVX-512 or
/// AVX2 runs the kernel with one joint per lane (`simd::chain_mass_matrix_joints_in_lanes`), anything else
/// [`mass_matrix_by_recursion`].
pub fn mass_matrix_unchecked(model: &Model, data: &mut Data, q: &[f64], out: &mut [f64]) {
    if !mass_matrix_with_chain_kernel(model, crate::simd::detected_isa(), q, out) {
        mass_matrix_by_recursion(model, data, q, out);
    }
}

/// M(q) as [`mass_matrix_unchecked`] writes it, by the chain kernel compiled for `isa`; false,
/// with nothing written, where the model is not a chain of at most eight joints, the processor
/// cannot run that variant, or `isa` is the portable one (which has no such kernel).
pub fn mass_matrix_with_chain_kernel(
    model: &Model,
    isa: crate::simd::Isa,
    q: &[f64],
    out: &mut [f64],
) -> bool {
    #[cfg(target_arch = "x86_64")]
    if let Some(chain) = model.chain_constants() {
        return crate::simd::chain_mass_matrix_joints_in_lanes::mass_matrix_chain_on(
            isa,
            chain,
            &q[..model.nq()],
            out,
        );
    }
    let _ = (model, isa, q, out);
    false
}

/// Whether [`mass_matrix_unchecked`] takes the chain kernel here: the model is a chain of at
/// most eight joints and the processor has AVX2 or AVX-512.
pub fn uses_chain_kernel(model: &Model) -> bool {
    #[cfg(target_arch = "x86_64")]
    return model.chain_constants().is_some() && crate::simd::Isa::Avx2.supported();
    #[cfg(not(target_arch = "x86_64"))]
    {
        let _ = model;
        false
    }
}

/// [`mass_matrix_unchecked`] by `composite_rigid_body` on one configuration (any tree, any
/// instruction set).
pub fn mass_matrix_by_recursion(model: &Model, data: &mut Data, q: &[f64], out: &mut [f64]) {
    let (n, nq) = (model.dof(), model.nq());
    let work = &mut data.work;
    work.input[..nq].copy_from_slice(&q[..nq]);
    update_cos_sin(model, work);
    composite_rigid_body(model, work, &mut out[..n * n]);
}

/// M(q) for the configuration(s) in `data.input` (q only is read), row-major into `mass`
/// (nv · nv); `data.cos_sin` must already hold cos q and sin q. A free-flyer's base is the
/// root composite: its column of a joint is that joint's wrench carried to the base (force,
/// moment, base frame), its 6 × 6 block the whole robot's spatial inertia at the base origin.
#[inline(always)]
pub(crate) fn composite_rigid_body<T: Real>(
    model: &Model,
    data: &mut Workspace<T>,
    mass: &mut [T],
) {
    let n = model.dof();
    let base_dofs = model.base_dofs();
    let floating = base_dofs > 0;
    let joints = model.constants();
    for (composite, joint) in data.composites[1..].iter_mut().zip(joints) {
        *composite = Composite {
            mass: T::splat(joint.mass),
            first_moment: V3::splat(joint.mass_com),
            inertia: Sym3::splat(&joint.inertia_about_origin),
        };
    }
    if let Some(base) = model.base() {
        data.composites[0] = Composite {
            mass: T::splat(base.mass),
            first_moment: V3::splat(base.mass_com),
            inertia: Sym3::splat(&base.inertia_about_origin),
        };
    }
    // Entries of joints on different branches stay zero.
    mass[..n * n].fill(T::ZERO);
    for (i, joint) in joints.iter().enumerate().rev() {
        let Composite {
            mass: composite_mass,
            first_moment,
            inertia,
        } = data.composites[i + 1];
        // The wrench (force, moment about the origin) that moves the composite body by the
        // joint's unit motion: a turn about z, or a slide along z.
        let (mut force, mut moment) = match joint.motion {
            Motion::Revolute => (
                V3 {
                    x: -first_moment.y,
                    y: first_moment.x,
                    z: T::ZERO,
                },
                V3 {
                    x: inertia.get(0, 2),
                    y: inertia.get(1, 2),
                    z: inertia.get(2, 2),
                },
            ),
            Motion::Prismatic => (
                V3 {
                    x: T::ZERO,
                    y: T::ZERO,
                    z: composite_mass,
                },
                V3 {
                    x: first_moment.y,
                    y: -first_moment.x,
                    z: T::ZERO,
                },
            ),
        };
        let column = base_dofs + i;
        mass[column * n + column] =
            along_axis(joint.motion, &force, &moment) + T::splat(joint.armature);
        // Down the chain: the same wrench at each ancestor's joint gives column i's entries.
        let mut j = i;
        while joints[j].parent_slot != 0 {
            (force, moment) = wrench_in_parent(&joints[j], data, j, force, moment);
            j = joints[j].parent_slot - 1;
            let value = along_axis(joints[j].motion, &force, &moment);
            mass[column * n + base_dofs + j] = value;
            mass[(base_dofs + j) * n + column] = value;
        }
        if floating {
            (force, moment) = wrench_in_parent(&joints[j], data, j, force, moment);
            let wrench = [force.x, force.y, force.z, moment.x, moment.y, moment.z];
            for (k, value) in wrench.into_iter().enumerate() {
                mass[column * n + k] = value;
                mass[k * n + column] = value;
            }
        }
        if joint.parent_slot != 0 || floating {
            add_to_parent(joint, data, i);
        }
    }
    if floating {
        base_block(&data.composites[0], n, mass);
    }
}

/// The 6 × 6 spatial inertia [[m E, −[h]×], [[h]×, I]] of the whole robot at the base origin
/// (force = m a + ω̇ × h, moment = I ω̇ + h × a), into M's first rows and columns.
#[inline(always)]
fn base_block<T: Real>(composite: &Composite<T>, n: usize, mass: &mut [T]) {
    let m = composite.mass;
    let h = composite.first_moment;
    let zero = T::ZERO;
    let block = [
        [m, zero, zero, zero, h.z, -h.y],
        [zero, m, zero, -h.z, zero, h.x],
        [zero, zero, m, h.y, -h.x, zero],
        [
            zero,
            -h.z,
            h.y,
            composite.inertia.get(0, 0),
            composite.inertia.get(0, 1),
            composite.inertia.get(0, 2),
        ],
        [
            h.z,
            zero,
            -h.x,
            composite.inertia.get(1, 0),
            composite.inertia.get(1, 1),
            composite.inertia.get(1, 2),
        ],
        [
            -h.y,
            h.x,
            zero,
            composite.inertia.get(2, 0),
            composite.inertia.get(2, 1),
            composite.inertia.get(2, 2),
        ],
    ];
    for (r, row) in block.iter().enumerate() {
        mass[r * n..r * n + 6].copy_from_slice(row);
    }
}

/// The joint's share of a wrench: the moment about z (revolute) or the force along z.
#[inline(always)]
fn along_axis<T: Real>(motion: Motion, force: &V3<T>, moment: &V3<T>) -> T {
    match motion {
        Motion::Revolute => moment.z,
        Motion::Prismatic => force.z,
    }
}

/// A wrench on body `i` (about its origin, in its axes) as the same wrench about the parent
/// body's origin, in the parent's axes.
#[inline(always)]
fn wrench_in_parent<T: Real>(
    joint: &JointConstants,
    data: &Workspace<T>,
    i: usize,
    force: V3<T>,
    moment: V3<T>,
) -> (V3<T>, V3<T>) {
    let (force, moment) = match joint.motion {
        Motion::Revolute => {
            let turn = data.cos_sin[i];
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

/// Adds joint `i`'s composite inertia, moved to the parent's origin and axes, to the parent's
/// (the root's: a free-flyer's base).
#[inline(always)]
fn add_to_parent<T: Real>(joint: &JointConstants, data: &mut Workspace<T>, i: usize) {
    let Composite {
        mass,
        mut first_moment,
        mut inertia,
    } = data.composites[i + 1];
    // Into the joint's zero-position axes.
    if joint.motion == Motion::Revolute {
        let turn = data.cos_sin[i];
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
        let mp = p.times(mass);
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
    let first_moment = in_parent_axes(joint, first_moment);
    let target = &mut data.composites[joint.parent_slot];
    target.mass = target.mass + mass;
    target.first_moment = target.first_moment + first_moment;
    add_sym_in_parent_axes(joint, &inertia, &mut target.inertia);
}
