//! Answering one request: check it, loan a response of the size it implies, evaluate (or hand
//! a large batch over to [`super::batches`]) and send; every answer writes its whole payload.

use std::time::Instant;

use iceoryx2::port::LoanError;

use torqued_dynamics::output::write_values;
use torqued_shared::protocol::{ResponseHeader, Status, WRENCH_VALUES};
use tracing::{debug, warn};

use super::batches::InFlight;
use super::ports::{ActiveRequest, LoanedResponse};
use super::request::{self, check_request, read_loads, read_query, Accepted};
use super::Server;
use torqued_dynamics::operation::Operation;

impl Server {
    /// Answers every request waiting on any client's port; returns how many there were. Takes
    /// the handles the attacher made first, and lets the handles whose client is gone go after.
    pub(crate) fn serve_pending(&mut self) -> usize {
        self.take_arriving_handles();
        let mut served = 0;
        let mut departed = false;
        for k in 0..self.handles.len() {
            // A port whose client left is not asked again: iceoryx2 would tear the connection
            // down here, on the service thread.
            if !self.handles[k].has_client() {
                departed = true;
                continue;
            }
            loop {
                let active = match self.handles[k].port.receive() {
                    Ok(Some(active)) => active,
                    Ok(None) => break,
                    Err(e) => {
                        warn!(handle = self.handles[k].id, "receive failed: {e:?}");
                        break;
                    }
                };
                served += 1;
                self.answer(k, active);
            }
        }
        if departed {
            self.let_departed_handles_go();
        }
        served
    }

    /// Answers one request of handle `k` (an index into `self.handles`), evaluated with the handle's
    /// version of its model: the served model with the handle's own payloads, if it set any.
    fn answer(&mut self, k: usize, active: ActiveRequest) {
        let header = *active.user_header();
        let (index, handle) = (self.handles[k].model, self.handles[k].id);
        let shape = super::catalog::shape(&self.pool.models()[index]);
        let dof = shape.nv;
        let model_version = self.handles[k].model_version(self.catalog.models[index].version);
        // Every answer says which version of the model it comes from.
        let stamp = |header: ResponseHeader| ResponseHeader {
            model_version,
            ..header
        };
        let payload: &[f64] = active.payload();
        let (accepted, mut response_header) =
            match check_request(&header, payload, shape, self.max_batch) {
                Ok(accepted) => (
                    Some(accepted),
                    ResponseHeader {
                        request_id: header.request_id,
                        count: header.count,
                        dof: dof as u32,
                        ..ResponseHeader::default()
                    },
                ),
                Err(rejected) => (None, rejected),
            };
        response_header = stamp(response_header);
        let Some(Accepted {
            operation,
            op,
            count,
            configs_len,
            response_len: len,
        }) = accepted
        else {
            send_header_only(&active, response_header);
            return;
        };
        if operation == torqued_shared::protocol::Operation::SetPayload {
            let answer = self.set_payload(k, &header, payload);
            send_header_only(&active, answer);
            return;
        }
        let own_model = self.handles[k].own_model.as_deref();
        let model = own_model.unwrap_or(&self.pool.models()[index]);
        let wrenches = header.wrench_count as usize * WRENCH_VALUES;
        let loaded = read_loads(
            &header,
            &payload[configs_len..configs_len + wrenches],
            model,
            &mut self.loads,
        );
        let queried = if operation.is_kinematics() {
            read_query(
                &header,
                operation,
                &payload[configs_len + wrenches..],
                model,
                &mut self.query,
            )
        } else {
            Ok(())
        };
        if let Err(rejected) = loaded.and(queried) {
            send_header_only(&active, stamp(rejected));
            return;
        }
        let payload = &payload[..configs_len];
        if let Err(available_mib) = self.memory.admit(len * std::mem::size_of::<f64>()) {
            debug!(len, available_mib, "response refused: shared memory limit");
            let mut rejection = stamp(request::rejection(&header, Status::OutOfMemory));
            rejection.detail_expected = available_mib;
            send_header_only(&active, rejection);
            return;
        }
        let mut response = match active.loan_slice_uninit(len) {
            Ok(response) if response.payload().len() == len => response,
            loaned => {
                // Never an ok status over a payload that was not (or could not be) written.
                let status = match loaned {
                    Ok(response) => {
                        warn!(
                            len,
                            got = response.payload().len(),
                            "loaned response of the wrong size"
                        );
                        Status::Internal
                    }
                    // Every response slot in use (clients holding many answers), or no room
                    // for a segment of this size.
                    Err(e @ (LoanError::OutOfMemory | LoanError::ExceedsMaxLoans)) => {
                        debug!(len, "cannot loan a response: {e:?}");
                        Status::OutOfMemory
                    }
                    Err(e) => {
                        warn!(len, "cannot loan a response: {e:?}");
                        Status::Internal
                    }
                };
                send_header_only(&active, stamp(request::rejection(&header, status)));
                return;
            }
        };
        let out = response.payload_mut();
        let started = Instant::now();
        match op {
            None if operation.is_kinematics() => {
                // On this thread, in lane blocks (kinematics costs a fraction of dynamics).
                if !self.pool.evaluate_kinematics_here_as(
                    index,
                    self.handles[k].own_model.as_deref(),
                    &self.query,
                    payload,
                    out,
                ) {
                    let stride = self.query.output_stride(dof);
                    // SAFETY: the evaluation has returned, having written every value.
                    unsafe {
                        reject_non_finite_kinematics(
                            &active,
                            response,
                            shape,
                            stride,
                            model_version,
                        )
                    };
                    return;
                }
            }
            None => {
                // Echo: the request's first count · dof values back, no computation (its payload
                // holds at least that many: `check_request`).
                write_values(out, &payload[..out.len()]);
            }
            Some(op) => {
                // A reference count where the handle has a version of its own (none otherwise):
                // the batch finishes with it whatever the handle changes meanwhile.
                let version = self.handles[k].own_model.clone();
                if let Some((progress, loads)) =
                    self.start_batch(index, version.as_ref(), op, count, payload, out)
                {
                    self.in_flight.push(InFlight {
                        handle,
                        version,
                        progress,
                        header: response_header,
                        response,
                        started,
                        op,
                        shape,
                        loads,
                        request: active,
                    });
                    return;
                }
                // Writes every one of the `len` values (or reports a non-finite input).
                if !self.pool.evaluate_loaded_as(
                    index,
                    self.handles[k].own_model.as_deref(),
                    op,
                    &self.loads,
                    payload,
                    out,
                ) {
                    // SAFETY: `Pool::evaluate` has returned, having written every value.
                    unsafe { reject_non_finite(&active, response, op, shape, model_version) };
                    return;
                }
            }
        }
        response_header.compute_ns = started.elapsed().as_nanos() as u64;
        // SAFETY: the payload holds `len` values (checked at the loan), and every one was just
        // written: by the echo's copy, or by `Pool::evaluate`, which writes all
        // `count · output_stride` = `len` of them when it returns (its kernels store every
        // configuration of every claimed range, and the claims cover the batch).
        unsafe { send_written(response, response_header) };
    }
}

/// [`reject_non_finite`] for a kinematics request (q only; `out_stride` values per
/// configuration).
///
/// # Safety
/// Every value of `response`'s payload must have been written.
unsafe fn reject_non_finite_kinematics(
    active: &ActiveRequest,
    response: LoanedResponse,
    shape: torqued_shared::Shape,
    out_stride: usize,
    model_version: u32,
) {
    let written = response.payload();
    // SAFETY: every value is initialised (the caller's promise), and `MaybeUninit<f64>` has the
    // layout of `f64`, so the slice may be read as `[f64]`.
    let output =
        unsafe { std::slice::from_raw_parts(written.as_ptr().cast::<f64>(), written.len()) };
    let header = active.user_header();
    let configs = &active.payload()[..header.count as usize * shape.nq];
    let rejection = ResponseHeader {
        model_version,
        ..request::non_finite_rejection_of(
            header,
            configs,
            output,
            Operation::Gravity,
            shape,
            out_stride,
        )
    };
    drop(response);
    send_header_only(active, rejection);
}

/// Answers a request whose evaluation met a non-finite input or result with where it was (the
/// loaned full-size response is dropped unsent).
///
/// # Safety
/// Every value of `response`'s payload must have been written (its evaluation has returned, or
/// its batch is complete): the results are read to locate a non-finite one.
pub(crate) unsafe fn reject_non_finite(
    active: &ActiveRequest,
    response: LoanedResponse,
    op: Operation,
    shape: torqued_shared::Shape,
    model_version: u32,
) {
    let written = response.payload();
    // SAFETY: every value is initialised (the caller's promise), and `MaybeUninit<f64>` has the
    // layout of `f64`, so the slice may be read as `[f64]`.
    let output =
        unsafe { std::slice::from_raw_parts(written.as_ptr().cast::<f64>(), written.len()) };
    let header = active.user_header();
    // The configurations only (the wrenches after them were checked when they were read).
    let configs = &active.payload()[..header.count as usize * op.input_stride(shape.nq, shape.nv)];
    let rejection = ResponseHeader {
        model_version,
        ..request::non_finite_rejection(header, configs, output, op, shape)
    };
    drop(response);
    send_header_only(active, rejection);
}

/// Answers with a header and an empty payload (a rejection, an internal error, a payload
/// change).
pub(crate) fn send_header_only(active: &ActiveRequest, header: ResponseHeader) {
    match active.loan_slice_uninit(0) {
        Ok(response) if response.payload().is_empty() => {
            // SAFETY: an empty payload has no value to initialise.
            unsafe { send_written(response, header) }
        }
        Ok(_) => warn!("loaned a non-empty response for a header-only answer"),
        Err(e) => warn!("cannot loan a response: {e:?}"),
    }
}

/// Sends a response under `header`.
///
/// # Safety
/// Every value of the response's payload must have been written.
pub(crate) unsafe fn send_written(mut response: LoanedResponse, header: ResponseHeader) {
    *response.user_header_mut() = header;
    // SAFETY: the caller guarantees that the whole payload is initialised.
    let response = unsafe { response.assume_init() };
    if let Err(e) = response.send() {
        debug!("response not delivered (client gone?): {e:?}");
    }
}
