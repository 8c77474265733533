//! Opening a model of a connected server and what it says of itself.

use std::ffi::{c_char, CStr, CString};

use ::torqued_client::{KinematicsQuery, ModelHandle, Reference};

use crate::client::torqued_client;
use crate::last_error::{set_thread_error, set_thread_message, LastError};
use crate::status::torqued_status;

/// One model of a server. Opaque; from `torqued_model_open`, freed by `torqued_model_close`.
#[allow(non_camel_case_types)]
#[derive(Debug)]
pub struct torqued_model {
    pub(crate) handle: ModelHandle,
    pub(crate) error: LastError,
    name: CString,
    root_joint: CString,
    dof_names: Vec<CString>,
    link_names: Vec<CString>,
    /// Queries kept for the kinematics calls, their links rewritten per call (no allocation).
    pub(crate) frame_query: KinematicsQuery,
    pub(crate) jacobian_query: KinematicsQuery,
    pub(crate) com_query: KinematicsQuery,
    /// One configuration's kinematics answer (the largest: 3 + 3 nv, or 6 nv).
    pub(crate) scratch: Vec<f64>,
}

fn c_string(s: &str) -> CString {
    CString::new(s.replace('\0', "")).unwrap_or_default()
}

/// Opens the model `name` of `c`'s server; `*out` receives it. On failure `*out` is NULL and
/// `torqued_last_error(NULL)` says why (`TORQUED_MODEL_NOT_FOUND` lists the served models).
/// The client's thread.
#[no_mangle]
pub unsafe extern "C" fn torqued_model_open(
    c: *mut torqued_client,
    name: *const c_char,
    out: *mut *mut torqued_model,
) -> torqued_status {
    let result = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
        if out.is_null() {
            return set_thread_message(torqued_status::TORQUED_BAD_ARGUMENT, "out is NULL");
        }
        // SAFETY: `out` is not NULL and points at the caller's pointer.
        unsafe { *out = std::ptr::null_mut() };
        // SAFETY: NULL or a client from `torqued_client_open*` not yet closed.
        let Some(client) = (unsafe { c.as_ref() }) else {
            return set_thread_message(torqued_status::TORQUED_BAD_ARGUMENT, "client is NULL");
        };
        if name.is_null() {
            return set_thread_message(torqued_status::TORQUED_BAD_ARGUMENT, "name is NULL");
        }
        // SAFETY: the caller passes a NUL-terminated string.
        let Ok(name) = (unsafe { CStr::from_ptr(name) }).to_str() else {
            return set_thread_message(torqued_status::TORQUED_BAD_ARGUMENT, "name is not UTF-8");
        };
        match client.client.model(name) {
            Ok(handle) => {
                let n = handle.dof();
                let model = torqued_model {
                    name: c_string(handle.name()),
                    root_joint: c_string(handle.root_joint()),
                    dof_names: handle.dof_names().iter().map(|s| c_string(s)).collect(),
                    link_names: handle.info().links.iter().map(|s| c_string(s)).collect(),
                    frame_query: KinematicsQuery::Frames(Vec::with_capacity(1)),
                    jacobian_query: KinematicsQuery::Jacobian {
                        link: 0,
                        reference: Reference::World,
                    },
                    com_query: KinematicsQuery::CenterOfMass,
                    scratch: vec![0.0; (3 + 3 * n).max(6 * n).max(12)],
                    error: LastError::new(),
                    handle,
                };
                // SAFETY: checked not NULL above.
                unsafe { *out = Box::into_raw(Box::new(model)) };
                torqued_status::TORQUED_OK
            }
            Err(e) => set_thread_error(&e),
        }
    }));
    result.unwrap_or_else(|_| {
        set_thread_message(
            torqued_status::TORQUED_CLIENT_BUG,
            "torqued_model_open panicked",
        )
    })
}

/// Closes the model (NULL: nothing). The client's thread.
#[no_mangle]
pub unsafe extern "C" fn torqued_model_close(m: *mut torqued_model) {
    if !m.is_null() {
        // SAFETY: `m` came from `Box::into_raw` in `torqued_model_open` and is closed once.
        drop(unsafe { Box::from_raw(m) });
    }
}

/// The model's degrees of freedom nv: the length of q̇, q̈ and τ (and of q on a fixed base);
/// 0 for NULL. Any thread while `m` is open.
#[no_mangle]
pub unsafe extern "C" fn torqued_model_dof(m: *const torqued_model) -> usize {
    // SAFETY: NULL or an open model.
    unsafe { m.as_ref() }.map_or(0, |m| m.handle.dof())
}

/// The length of q: nv on a fixed base, nv + 1 on a free-flyer ([x, y, z, qx, qy, qz, qw] of
/// the base, then the joints); 0 for NULL. Any thread while `m` is open.
#[no_mangle]
pub unsafe extern "C" fn torqued_model_nq(m: *const torqued_model) -> usize {
    // SAFETY: NULL or an open model.
    unsafe { m.as_ref() }.map_or(0, |m| m.handle.nq())
}

/// The name of dof `i` in the order of every vector (a free-flyer's six base dofs first:
/// base_x … base_wz, then the joints), or NULL past the last; valid while `m` is open. Any
/// thread while `m` is open.
#[no_mangle]
pub unsafe extern "C" fn torqued_model_joint_name(
    m: *const torqued_model,
    i: usize,
) -> *const c_char {
    // SAFETY: NULL or an open model.
    unsafe { m.as_ref() }
        .and_then(|m| m.dof_names.get(i))
        .map_or(std::ptr::null(), |s| s.as_ptr())
}

/// The model's name on the server; valid while `m` is open ("" for NULL). Any thread.
#[no_mangle]
pub unsafe extern "C" fn torqued_model_name(m: *const torqued_model) -> *const c_char {
    // SAFETY: NULL or an open model.
    unsafe { m.as_ref() }.map_or(c"".as_ptr(), |m| m.name.as_ptr())
}

/// "fixed" or "free-flyer"; valid while `m` is open ("" for NULL). Any thread.
#[no_mangle]
pub unsafe extern "C" fn torqued_model_root_joint(m: *const torqued_model) -> *const c_char {
    // SAFETY: NULL or an open model.
    unsafe { m.as_ref() }.map_or(c"".as_ptr(), |m| m.root_joint.as_ptr())
}

/// How many links the model has (what the kinematics calls can name); 0 for NULL.
#[no_mangle]
pub unsafe extern "C" fn torqued_model_link_count(m: *const torqued_model) -> usize {
    // SAFETY: NULL or an open model.
    unsafe { m.as_ref() }.map_or(0, |m| m.link_names.len())
}

/// Link `i`'s name, or NULL past the last; valid while `m` is open.
#[no_mangle]
pub unsafe extern "C" fn torqued_model_link_name(
    m: *const torqued_model,
    i: usize,
) -> *const c_char {
    // SAFETY: NULL or an open model.
    unsafe { m.as_ref() }
        .and_then(|m| m.link_names.get(i))
        .map_or(std::ptr::null(), |s| s.as_ptr())
}
