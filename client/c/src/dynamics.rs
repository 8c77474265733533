//! The dynamics calls: one configuration (`n` = 1) as a single request, several as one batch
//! written straight into shared memory.

use ::torqued_client::{ClientError, ModelHandle, Operation};

use crate::model::torqued_model;
use crate::status::torqued_status;

/// An input array of the call: its name, pointer, values per configuration.
pub(crate) struct Input {
    pub(crate) name: &'static str,
    pub(crate) values: *const f64,
    pub(crate) stride: usize,
}

/// Runs `call` on the model with the inputs as slices of `n` configurations and the output as
/// one of `n · out_stride` values; every pointer is checked for NULL and every length for
/// overflow first, every panic caught, every error recorded in the model's last error.
pub(crate) unsafe fn on_model(
    m: *mut torqued_model,
    n: usize,
    inputs: &[Input],
    out: (&'static str, *mut f64, usize),
    call: impl FnOnce(&mut torqued_model, &[&[f64]], &mut [f64]) -> Result<(), ClientError>,
) -> torqued_status {
    // SAFETY: NULL or an open model, used on its client's thread only (the header's contract).
    let Some(model) = (unsafe { m.as_mut() }) else {
        return crate::last_error::set_thread_message(
            torqued_status::TORQUED_BAD_ARGUMENT,
            "model is NULL",
        );
    };
    if n == 0 {
        return model.error.set_message(
            torqued_status::TORQUED_EMPTY_BATCH,
            "n is 0: a call needs at least one configuration",
        );
    }
    let mut slices: [&[f64]; 3] = [&[]; 3];
    for (slot, input) in slices.iter_mut().zip(inputs) {
        let Some(len) = n.checked_mul(input.stride) else {
            return model
                .error
                .set_message(torqued_status::TORQUED_BAD_ARGUMENT, "n is too large");
        };
        if input.values.is_null() {
            return bad_pointer(model, input.name);
        }
        // SAFETY: the caller passes `n` configurations of `stride` values, readable for the
        // call (the header's contract); not NULL, checked above.
        *slot = unsafe { std::slice::from_raw_parts(input.values, len) };
    }
    let (out_name, out_values, out_stride) = out;
    let Some(out_len) = n.checked_mul(out_stride) else {
        return model
            .error
            .set_message(torqued_status::TORQUED_BAD_ARGUMENT, "n is too large");
    };
    if out_values.is_null() {
        return bad_pointer(model, out_name);
    }
    // SAFETY: the caller's output of `n · out_stride` values, writable for the call and not
    // overlapping the inputs (the header's contract).
    let output = unsafe { std::slice::from_raw_parts_mut(out_values, out_len) };
    let inputs = &slices[..inputs.len()];
    let result = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
        call(&mut *model, inputs, output)
    }));
    match result {
        Ok(Ok(())) => torqued_status::TORQUED_OK,
        Ok(Err(e)) => model.error.set(&e),
        Err(_) => model
            .error
            .set_message(torqued_status::TORQUED_CLIENT_BUG, "the call panicked"),
    }
}

/// `TORQUED_BAD_ARGUMENT` for an output the call checks itself, recorded in `m`'s last error
/// (the thread's for a NULL `m`).
pub(crate) unsafe fn null_argument(m: *mut torqued_model, name: &str) -> torqued_status {
    // SAFETY: NULL or an open model.
    match unsafe { m.as_mut() } {
        Some(model) => bad_pointer(model, name),
        None => crate::last_error::set_thread_message(
            torqued_status::TORQUED_BAD_ARGUMENT,
            "model is NULL",
        ),
    }
}

fn bad_pointer(model: &mut torqued_model, name: &str) -> torqued_status {
    let mut message = String::from(name);
    message.push_str(" is NULL");
    model
        .error
        .set_message(torqued_status::TORQUED_BAD_ARGUMENT, &message)
}

/// Configuration k's slice of each input.
fn config<'a>(inputs: &[&'a [f64]], strides: &[usize], k: usize) -> [&'a [f64]; 3] {
    let mut fields: [&[f64]; 3] = [&[]; 3];
    for (field, (input, &stride)) in fields.iter_mut().zip(inputs.iter().zip(strides)) {
        *field = &input[k * stride..(k + 1) * stride];
    }
    fields
}

/// `n` configurations as one batch request of `operation`; its answer into `out`.
fn batch(
    handle: &ModelHandle,
    operation: Operation,
    inputs: &[&[f64]],
    strides: &[usize],
    n: usize,
    out: &mut [f64],
) -> Result<(), ClientError> {
    let mut request = handle.batch(operation, n)?;
    for k in 0..n {
        let fields = config(inputs, strides, k);
        request.push_fields(&fields[..inputs.len()])?;
    }
    let response = request.send()?;
    let answer = response.as_slice();
    if answer.len() != out.len() {
        return Err(ClientError::Transport(format!(
            "an ok answer of {} values for {}",
            answer.len(),
            out.len()
        )));
    }
    out.copy_from_slice(answer);
    Ok(())
}

/// One operation over `n` configurations: the single-configuration call for one, a batch for
/// more.
unsafe fn dynamics(
    m: *mut torqued_model,
    operation: Operation,
    n: usize,
    inputs: [(&'static str, *const f64); 3],
    input_count: usize,
    out: (&'static str, *mut f64),
) -> torqued_status {
    // SAFETY: NULL or an open model (checked again by `on_model`).
    let Some((nq, nv)) = (unsafe { m.as_ref() }).map(|m| (m.handle.nq(), m.handle.dof())) else {
        return crate::last_error::set_thread_message(
            torqued_status::TORQUED_BAD_ARGUMENT,
            "model is NULL",
        );
    };
    let strides = [nq, nv, nv];
    let fields = [
        Input {
            name: inputs[0].0,
            values: inputs[0].1,
            stride: nq,
        },
        Input {
            name: inputs[1].0,
            values: inputs[1].1,
            stride: nv,
        },
        Input {
            name: inputs[2].0,
            values: inputs[2].1,
            stride: nv,
        },
    ];
    let out_stride = if operation == Operation::MassMatrix {
        nv * nv
    } else {
        nv
    };
    // SAFETY: the caller's pointers under the header's contract, checked by `on_model`.
    unsafe {
        on_model(
            m,
            n,
            &fields[..input_count],
            (out.0, out.1, out_stride),
            |model, inputs, output| {
                let handle = &model.handle;
                if n > 1 {
                    return batch(handle, operation, inputs, &strides, n, output);
                }
                match operation {
                    Operation::InverseDynamics => {
                        handle.inverse_dynamics(inputs[0], inputs[1], inputs[2], output)
                    }
                    Operation::Gravity => handle.gravity(inputs[0], output),
                    Operation::MassMatrix => handle.mass_matrix(inputs[0], output),
                    Operation::NonlinearEffects => {
                        handle.nonlinear_effects(inputs[0], inputs[1], output)
                    }
                    _ => handle.forward_dynamics(inputs[0], inputs[1], inputs[2], output),
                }
            },
        )
    }
}

/// Inverse dynamics τ = M(q) q̈ + C(q, q̇) q̇ + g(q) (N·m, N) of `n` configurations: q n × nq,
/// qd and qdd (rad/s, rad/s²; m/s, m/s²) and tau n × nv. The client's thread.
#[no_mangle]
pub unsafe extern "C" fn torqued_rnea(
    m: *mut torqued_model,
    n: usize,
    q: *const f64,
    qd: *const f64,
    qdd: *const f64,
    tau: *mut f64,
) -> torqued_status {
    // SAFETY: the caller's pointers under the header's contract.
    unsafe {
        dynamics(
            m,
            Operation::InverseDynamics,
            n,
            [("q", q), ("qd", qd), ("qdd", qdd)],
            3,
            ("tau", tau),
        )
    }
}

/// Gravity torques g(q) of `n` configurations: q n × nq, tau n × nv. The client's thread.
#[no_mangle]
pub unsafe extern "C" fn torqued_gravity(
    m: *mut torqued_model,
    n: usize,
    q: *const f64,
    tau: *mut f64,
) -> torqued_status {
    // SAFETY: the caller's pointers under the header's contract.
    unsafe {
        dynamics(
            m,
            Operation::Gravity,
            n,
            [("q", q), ("", std::ptr::null()), ("", std::ptr::null())],
            1,
            ("tau", tau),
        )
    }
}

/// The joint-space mass matrix M(q) (kg·m², kg) of `n` configurations: q n × nq, M n × nv × nv
/// (each row-major; M is symmetric). The client's thread.
#[no_mangle]
pub unsafe extern "C" fn torqued_mass_matrix(
    m: *mut torqued_model,
    n: usize,
    q: *const f64,
    mass: *mut f64,
) -> torqued_status {
    // SAFETY: the caller's pointers under the header's contract.
    unsafe {
        dynamics(
            m,
            Operation::MassMatrix,
            n,
            [("q", q), ("", std::ptr::null()), ("", std::ptr::null())],
            1,
            ("M", mass),
        )
    }
}

/// The nonlinear effects C(q, q̇) q̇ + g(q) of `n` configurations: q n × nq, qd and tau n × nv.
/// The client's thread.
#[no_mangle]
pub unsafe extern "C" fn torqued_nle(
    m: *mut torqued_model,
    n: usize,
    q: *const f64,
    qd: *const f64,
    tau: *mut f64,
) -> torqued_status {
    // SAFETY: the caller's pointers under the header's contract.
    unsafe {
        dynamics(
            m,
            Operation::NonlinearEffects,
            n,
            [("q", q), ("qd", qd), ("", std::ptr::null())],
            2,
            ("tau", tau),
        )
    }
}

/// Forward dynamics q̈ = M(q)⁻¹ (τ − C(q, q̇) q̇ − g(q)) of `n` configurations: q n × nq, qd,
/// tau and qdd n × nv. The client's thread.
#[no_mangle]
pub unsafe extern "C" fn torqued_forward(
    m: *mut torqued_model,
    n: usize,
    q: *const f64,
    qd: *const f64,
    tau: *const f64,
    qdd: *mut f64,
) -> torqued_status {
    // SAFETY: the caller's pointers under the header's contract.
    unsafe {
        dynamics(
            m,
            Operation::ForwardDynamics,
            n,
            [("q", q), ("qd", qd), ("tau", tau)],
            3,
            ("qdd", qdd),
        )
    }
}
