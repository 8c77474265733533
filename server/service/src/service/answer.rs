//! Answering one request: check it, loan a response of the size it implies, evaluate (or hand
//! a large batch over to [`super::batches`]) and send; every answer writes its whole payload.

use std::time::Instant;

use torqued_dynamics::output::write_values;
use torqued_shared::protocol::{ResponseHeader, Status, WRENCH_VALUES};
use tracing::{debug, warn};

use super::batches::InFlight;
use super::exchange::{Exchange, Reply};
use super::ports::ActiveRequest;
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
        served + self.serve_zenoh()
    }

    /// Answers the requests that came over Zenoh since the last turn, at most
    /// `ZENOH_PER_TURN` (so that a flood of them leaves room for the iceoryx2 clients and the
    /// batches in progress); returns how many.
    fn serve_zenoh(&mut self) -> usize {
        const ZENOH_PER_TURN: usize = 64;
        let mut served = 0;
        while served < ZENOH_PER_TURN {
            let Some(arrival) = self.zenoh.as_ref().and_then(|z| z.arrivals.try_recv().ok()) else {
                break;
            };
            served += 1;
            self.answer_exchange(
                Asker::Zenoh {
                    model: arrival.model,
                },
                Exchange::Zenoh(arrival.request),
            );
        }
        served
    }

    /// Answers one request of handle `k` (an index into `self.handles`), evaluated with the handle's
    /// version of its model: the served model with the handle's own payloads, if it set any.
    fn answer(&mut self, k: usize, active: ActiveRequest) {
        self.answer_exchange(Asker::Handle(k), Exchange::Ipc(active));
    }

    /// Answers one request, of a client handle or over Zenoh: the same checks, evaluation and
    /// statuses for both.
    pub(crate) fn answer_exchange(&mut self, asker: Asker, exchange: Exchange) {
        let header = *exchange.header();
        let (index, handle) = match asker {
            Asker::Handle(k) => (self.handles[k].model, Some(self.handles[k].id)),
            Asker::Zenoh { model } => (model, None),
        };
        let own_model = match asker {
            Asker::Handle(k) => self.handles[k].own_model.clone(),
            Asker::Zenoh { .. } => None,
        };
        let shape = super::catalog::shape(&self.pool.models()[index]);
        let dof = shape.nv;
        let served_version = self.catalog.models[index].version;
        let model_version = match asker {
            Asker::Handle(k) => self.handles[k].model_version(served_version),
            Asker::Zenoh { .. } => served_version,
        };
        // Every answer says which version of the model it comes from.
        let stamp = |header: ResponseHeader| ResponseHeader {
            model_version,
            ..header
        };
        let payload: &[f64] = exchange.payload();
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
            exchange.send_header_only(response_header);
            return;
        };
        if operation == torqued_shared::protocol::Operation::SetPayload {
            let answer = match asker {
                Asker::Handle(k) => self.set_payload(k, &header, payload),
                // A payload belongs to a client handle, which a Zenoh query does not have.
                Asker::Zenoh { .. } => stamp(request::rejection(&header, Status::Unsupported)),
            };
            exchange.send_header_only(answer);
            return;
        }
        let model = own_model.as_deref().unwrap_or(&self.pool.models()[index]);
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
            exchange.send_header_only(stamp(rejected));
            return;
        }
        let payload = &payload[..configs_len];
        if matches!(exchange, Exchange::Ipc(_)) {
            if let Err(available_mib) = self.memory.admit(len * std::mem::size_of::<f64>()) {
                debug!(len, available_mib, "response refused: shared memory limit");
                let mut rejection = stamp(request::rejection(&header, Status::OutOfMemory));
                rejection.detail_expected = available_mib;
                exchange.send_header_only(rejection);
                return;
            }
        }
        // Never an ok status over a payload that was not (or could not be) written.
        let mut response = match exchange.loan(len) {
            Ok(response) => response,
            Err(status) => {
                exchange.send_header_only(stamp(request::rejection(&header, status)));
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
                    own_model.as_deref(),
                    &self.query,
                    payload,
                    out,
                ) {
                    let stride = self.query.output_stride(dof);
                    // SAFETY: the evaluation has returned, having written every value.
                    unsafe {
                        reject_non_finite_kinematics(
                            &exchange,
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
                let version = own_model.clone();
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
                        request: exchange,
                    });
                    return;
                }
                // Writes every one of the `len` values (or reports a non-finite input).
                if !self.pool.evaluate_loaded_as(
                    index,
                    own_model.as_deref(),
                    op,
                    &self.loads,
                    payload,
                    out,
                ) {
                    // SAFETY: `Pool::evaluate` has returned, having written every value.
                    unsafe { reject_non_finite(&exchange, response, op, shape, model_version) };
                    return;
                }
            }
        }
        response_header.compute_ns = started.elapsed().as_nanos() as u64;
        // SAFETY: the payload holds `len` values (checked at the loan), and every one was just
        // written: by the echo's copy, or by `Pool::evaluate`, which writes all
        // `count · output_stride` = `len` of them when it returns (its kernels store every
        // configuration of every claimed range, and the claims cover the batch).
        unsafe { exchange.send_written(response, response_header) };
    }
}

/// Who asked: a client handle (an index into `Server::handles`), or a Zenoh query for a
/// served model (an index into the pool's models).
#[derive(Debug, Clone, Copy)]
pub(crate) enum Asker {
    Handle(usize),
    Zenoh { model: usize },
}

/// [`reject_non_finite`] for a kinematics request (q only; `out_stride` values per
/// configuration).
///
/// # Safety
/// Every value of `response`'s payload must have been written.
unsafe fn reject_non_finite_kinematics(
    exchange: &Exchange,
    response: Reply,
    shape: torqued_shared::Shape,
    out_stride: usize,
    model_version: u32,
) {
    // SAFETY: every value is initialised (the caller's promise).
    let output = unsafe { response.written() };
    let header = exchange.header();
    let configs = &exchange.payload()[..header.count as usize * shape.nq];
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
    exchange.send_header_only(rejection);
}

/// Answers a request whose evaluation met a non-finite input or result with where it was (the
/// loaned full-size response is dropped unsent).
///
/// # Safety
/// Every value of `response`'s payload must have been written (its evaluation has returned, or
/// its batch is complete): the results are read to locate a non-finite one.
pub(crate) unsafe fn reject_non_finite(
    exchange: &Exchange,
    response: Reply,
    op: Operation,
    shape: torqued_shared::Shape,
    model_version: u32,
) {
    // SAFETY: every value is initialised (the caller's promise).
    let output = unsafe { response.written() };
    let header = exchange.header();
    // The configurations only (the wrenches after them were checked when they were read).
    let configs =
        &exchange.payload()[..header.count as usize * op.input_stride(shape.nq, shape.nv)];
    let rejection = ResponseHeader {
        model_version,
        ..request::non_finite_rejection(header, configs, output, op, shape)
    };
    drop(response);
    exchange.send_header_only(rejection);
}
