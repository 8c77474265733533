//! The joint-space mass matrix M(q) by the composite rigid body algorithm (Featherstone,
//! "Rigid Body Dynamics Algorithms", ch. 6), in the same body frames as the Newton–Euler
//! recursion: one outward pass for the joint transforms, then an inward pass that accumulates
//! each body's composite inertia (mass, first mass moment and rotational inertia about the
//! body origin, everything the joint carries) and, from it, the wrench a unit acceleration of
//! the joint needs, carried down to the root to give column i of M.

use glam::{DMat3, DVec3};
use nalgebra::DMatrix;

use super::data::Data;
use super::input::{check_call, InputError};
use super::joint::joint_transform;
use crate::model::{Model, Motion};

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
/// AVX2 runs the kernel with one joint per lane (`simd::crba_chain`), anything else
/// [`mass_matrix_in_body_frames`].
pub fn mass_matrix_unchecked(model: &Model, data: &mut Data, q: &[f64], out: &mut [f64]) {
    if !mass_matrix_with_chain_kernel(model, crate::simd::detected_isa(), q, out) {
        mass_matrix_in_body_frames(model, data, q, out);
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
        return crate::simd::crba_chain::mass_matrix_chain_on(isa, chain, &q[..model.dof()], out);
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

/// [`mass_matrix_unchecked`] by the body-frame recursion of the module's description, one
/// body at a time (any tree, any instruction set).
pub fn mass_matrix_in_body_frames(model: &Model, data: &mut Data, q: &[f64], out: &mut [f64]) {
    let n = model.dof();
    let (q, out) = (&q[..n], &mut out[..n * n]);
    let joints = model.constants();
    // Pairs of joints on different branches of a tree stay zero; the recursion writes the
    // diagonal and every (joint, ancestor) pair.
    out.fill(0.0);
    for i in 0..n {
        let slot = i + 1;
        let joint = &joints[i];
        let (rotation, translation) = joint_transform(joint, q[i]);
        data.rotation[slot] = rotation;
        data.translation[slot] = translation;
        data.composite_mass[slot] = joint.mass;
        data.composite_first_moment[slot] = joint.mass_com;
        data.composite_inertia[slot] = joint.inertia_about_origin;
    }
    for i in (0..n).rev() {
        let slot = i + 1;
        let mass = data.composite_mass[slot];
        let first_moment = data.composite_first_moment[slot];
        let inertia = data.composite_inertia[slot];
        // The wrench (force, moment about the origin) that accelerates the composite body by
        // the joint's unit motion: rotation about z, or translation along z.
        let (mut force, mut moment) = match joints[i].motion {
            Motion::Revolute => (DVec3::Z.cross(first_moment), inertia.z_axis),
            Motion::Prismatic => (DVec3::new(0.0, 0.0, mass), first_moment.cross(DVec3::Z)),
        };
        out[i * n + i] = along_axis(joints[i].motion, force, moment) + joints[i].armature;
        // Down the chain: the same wrench at every ancestor's joint gives the column's entries.
        let mut j = i;
        loop {
            let slot_j = j + 1;
            let parent = joints[j].parent_slot;
            if parent == 0 {
                break;
            }
            let rotation = data.rotation[slot_j];
            force = rotation * force;
            moment = rotation * moment + data.translation[slot_j].cross(force);
            j = parent - 1;
            let value = along_axis(joints[j].motion, force, moment);
            out[i * n + j] = value;
            out[j * n + i] = value;
        }
        let parent = joints[i].parent_slot;
        if parent > 0 {
            add_to_parent(data, slot, parent, mass, first_moment, inertia);
        }
    }
}

/// The joint's share of a wrench: the moment about z (revolute) or the force along z.
#[inline(always)]
fn along_axis(motion: Motion, force: DVec3, moment: DVec3) -> f64 {
    match motion {
        Motion::Revolute => moment.z,
        Motion::Prismatic => force.z,
    }
}

/// Adds body `slot`'s composite inertia, moved into the parent's frame, to the parent's.
#[inline(always)]
fn add_to_parent(
    data: &mut Data,
    slot: usize,
    parent: usize,
    mass: f64,
    first_moment: DVec3,
    inertia: DMat3,
) {
    let rotation = data.rotation[slot];
    let p = data.translation[slot];
    let h = rotation * first_moment;
    let rotated = rotation * inertia * rotation.transpose();
    // About the parent's origin: I' + m(|p|² E − p pᵀ) + 2(p·h) E − p hᵀ − h pᵀ.
    let shift = DMat3::from_diagonal(DVec3::splat(mass * p.length_squared() + 2.0 * p.dot(h)))
        - outer(p, p * mass + h)
        - outer(h, p);
    data.composite_mass[parent] += mass;
    data.composite_first_moment[parent] += h + p * mass;
    data.composite_inertia[parent] += rotated + shift;
}

/// a bᵀ.
#[inline(always)]
fn outer(a: DVec3, b: DVec3) -> DMat3 {
    DMat3::from_cols(a * b.x, a * b.y, a * b.z)
}
