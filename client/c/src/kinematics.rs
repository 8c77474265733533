//! The kinematics calls: placements of links, frame Jacobians, the centre of mass.

use std::ffi::{c_char, CStr};

use ::torqued_client::{ClientError, KinematicsQuery, Reference};

use crate::dynamics::{null_argument, on_model, Input};
use crate::model::torqued_model;
use crate::status::torqued_status;

/// The frame a Jacobian's rows are expressed in (Pinocchio's `ReferenceFrame`).
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[allow(non_camel_case_types)]
pub enum torqued_reference {
    /// World axes, at the point of the link that coincides with the world origin.
    TORQUED_REFERENCE_WORLD = 0,
    /// The link's own axes, at its origin.
    TORQUED_REFERENCE_LOCAL = 1,
    /// World axes, at the link's origin (the usual end-effector Jacobian).
    TORQUED_REFERENCE_LOCAL_WORLD_ALIGNED = 2,
}

/// The link's index, or an error that lists the model's links.
fn link_index(model: &torqued_model, link: *const c_char) -> Result<usize, ClientError> {
    let unknown = |name: String| ClientError::UnknownLink {
        model: model.handle.name().to_string(),
        link: name,
        links: model.handle.info().links.join(", "),
    };
    if link.is_null() {
        return Err(unknown("(NULL)".to_string()));
    }
    // SAFETY: the caller passes a NUL-terminated string, readable for the call.
    let name = unsafe { CStr::from_ptr(link) }
        .to_str()
        .map_err(|_| unknown("(not UTF-8)".to_string()))?;
    model.handle.link_index(name)
}

/// A kinematics call's one input, q (n × nq), and the model's nv (0 and 0 for a NULL model,
/// which `on_model` then refuses).
unsafe fn q_input(m: *const torqued_model, q: *const f64) -> ([Input; 1], usize) {
    // SAFETY: NULL or an open model.
    let (nq, nv) = unsafe { m.as_ref() }.map_or((0, 0), |m| (m.handle.nq(), m.handle.dof()));
    let input = Input {
        name: "q",
        values: q,
        stride: nq,
    };
    ([input], nv)
}

/// `query` over `n` configurations of `q`; each configuration's answer (`stride` values) goes
/// to `scatter(k, answer)`.
fn run(
    model: &mut torqued_model,
    query_of: impl Fn(&torqued_model) -> &KinematicsQuery,
    q: &[f64],
    n: usize,
    mut scatter: impl FnMut(usize, &[f64]),
) -> Result<(), ClientError> {
    let nq = model.handle.nq();
    let stride = query_of(model).output_stride(model.handle.dof());
    if n == 1 {
        let mut scratch = std::mem::take(&mut model.scratch);
        let result = model
            .handle
            .kinematics(query_of(model), q, &mut scratch[..stride]);
        if result.is_ok() {
            scatter(0, &scratch[..stride]);
        }
        model.scratch = scratch;
        return result;
    }
    let mut request = model.handle.kinematics_batch(query_of(model), n)?;
    for k in 0..n {
        request.push(&q[k * nq..(k + 1) * nq])?;
    }
    let response = request.send()?;
    for k in 0..n {
        scatter(k, response.result(k));
    }
    Ok(())
}

/// world_from_link of `link` at `n` configurations: q n × nq; R n × 9 (each rotation
/// row-major), p n × 3 (m). The client's thread.
#[no_mangle]
pub unsafe extern "C" fn torqued_frame_placement(
    m: *mut torqued_model,
    n: usize,
    q: *const f64,
    link: *const c_char,
    rotation: *mut f64,
    translation: *mut f64,
) -> torqued_status {
    // SAFETY: NULL or an open model.
    let (q_input, _) = unsafe { q_input(m, q) };
    if translation.is_null() {
        // SAFETY: NULL or an open model.
        return unsafe { null_argument(m, "p") };
    }
    // SAFETY: the caller's pointers under the header's contract, checked by `on_model`.
    unsafe {
        on_model(
            m,
            n,
            &q_input,
            ("R", rotation, 9),
            |model, inputs, rotation| {
                // SAFETY: the caller's n × 3 output, writable for the call.
                let translation = std::slice::from_raw_parts_mut(translation, 3 * n);
                let index = link_index(model, link)?;
                if let KinematicsQuery::Frames(links) = &mut model.frame_query {
                    links.clear();
                    links.push(index);
                }
                run(
                    model,
                    |m| &m.frame_query,
                    inputs[0],
                    n,
                    |k, answer| {
                        rotation[9 * k..9 * k + 9].copy_from_slice(&answer[..9]);
                        translation[3 * k..3 * k + 3].copy_from_slice(&answer[9..12]);
                    },
                )
            },
        )
    }
}

/// The frame Jacobian of `link` (6 × nv: rows linear velocity, m/s, then angular, rad/s, per
/// unit of q̇) in `reference` at `n` configurations: q n × nq, J n × 6 × nv (each row-major).
/// The client's thread.
#[no_mangle]
pub unsafe extern "C" fn torqued_jacobian(
    m: *mut torqued_model,
    n: usize,
    q: *const f64,
    link: *const c_char,
    reference: torqued_reference,
    jacobian: *mut f64,
) -> torqued_status {
    // SAFETY: NULL or an open model.
    let (q_input, nv) = unsafe { q_input(m, q) };
    // SAFETY: the caller's pointers under the header's contract, checked by `on_model`.
    unsafe {
        on_model(
            m,
            n,
            &q_input,
            ("J", jacobian, 6 * nv),
            |model, inputs, jacobian| {
                let index = link_index(model, link)?;
                model.jacobian_query = KinematicsQuery::Jacobian {
                    link: index,
                    reference: match reference {
                        torqued_reference::TORQUED_REFERENCE_WORLD => Reference::World,
                        torqued_reference::TORQUED_REFERENCE_LOCAL => Reference::Local,
                        torqued_reference::TORQUED_REFERENCE_LOCAL_WORLD_ALIGNED => {
                            Reference::LocalWorldAligned
                        }
                    },
                };
                let stride = 6 * nv;
                run(
                    model,
                    |m| &m.jacobian_query,
                    inputs[0],
                    n,
                    |k, answer| {
                        jacobian[stride * k..stride * (k + 1)].copy_from_slice(answer);
                    },
                )
            },
        )
    }
}

/// The centre of mass (world, m) at `n` configurations into com (n × 3) and, unless `jacobian`
/// is NULL, its Jacobian into it (n × 3 × nv, each row-major). The client's thread.
#[no_mangle]
pub unsafe extern "C" fn torqued_com(
    m: *mut torqued_model,
    n: usize,
    q: *const f64,
    com: *mut f64,
    jacobian: *mut f64,
) -> torqued_status {
    // SAFETY: NULL or an open model.
    let (q_input, nv) = unsafe { q_input(m, q) };
    // SAFETY: the caller's pointers under the header's contract, checked by `on_model`.
    unsafe {
        on_model(m, n, &q_input, ("com", com, 3), |model, inputs, com| {
            let mut jacobian = if jacobian.is_null() {
                None
            } else {
                let len = (3 * nv).checked_mul(n).ok_or(ClientError::BatchSize {
                    got: n,
                    max: usize::MAX / (3 * nv).max(1),
                })?;
                // SAFETY: the caller's n × 3 × nv output (`len`, no overflow), writable for the
                // call and overlapping neither q nor com (the header's contract).
                Some(std::slice::from_raw_parts_mut(jacobian, len))
            };
            let stride = 3 * nv;
            run(
                model,
                |m| &m.com_query,
                inputs[0],
                n,
                |k, answer| {
                    com[3 * k..3 * k + 3].copy_from_slice(&answer[..3]);
                    if let Some(jacobian) = jacobian.as_deref_mut() {
                        jacobian[stride * k..stride * (k + 1)].copy_from_slice(&answer[3..]);
                    }
                },
            )
        })
    }
}
