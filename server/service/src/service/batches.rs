//! Large batches in progress: evaluated on the pool or by the service thread in bites, while
//! the service thread keeps answering other requests; sent once complete.

use std::time::Instant;

use torqued_dynamics::loads::{Loads, NO_LOADS};
use torqued_dynamics::operation::Operation;
use torqued_dynamics::pool::{Pool, Ticket, MAX_RUNNING};
use torqued_dynamics::routing::{service_bite, service_shares_from, SERVICE_BITE};
use torqued_shared::protocol::ResponseHeader;

use super::answer::{reject_non_finite, send_written};
use super::ports::{ActiveRequest, LoanedResponse};
use super::Server;

/// How a large batch is being evaluated.
pub(crate) enum Progress {
    /// Published to the pool; its workers and the service thread claim parts of it.
    Shared(Ticket),
    /// Evaluated by the service thread alone, one bite per turn of the loop.
    Here {
        model: usize,
        count: usize,
        next: usize,
        finite: bool,
    },
}

/// A large batch in progress while the service thread keeps answering.
pub(crate) struct InFlight {
    /// The client line it came on (which stays until the batch is answered).
    pub(crate) line: u64,
    pub(crate) progress: Progress,
    pub(crate) header: ResponseHeader,
    pub(crate) response: LoanedResponse,
    pub(crate) started: Instant,
    pub(crate) op: Operation,
    pub(crate) dof: usize,
    /// The request's wrenches and friction switch, if any (the workers read them: boxed, so
    /// that they stay where they are while this record moves).
    pub(crate) loads: Option<Box<Loads>>,
    /// Owns the request's shared memory, which the workers are reading.
    pub(crate) request: ActiveRequest,
}

impl InFlight {
    /// Evaluates the next bite of a batch the service thread runs alone; false if this batch
    /// is not one, or has nothing left.
    pub(crate) fn bite(&mut self, pool: &mut Pool) -> bool {
        let Progress::Here {
            model,
            count,
            next,
            finite,
        } = &mut self.progress
        else {
            return false;
        };
        if *next >= *count {
            return false;
        }
        let (op, dof) = (self.op, self.dof);
        let len = service_bite(op).min(*count - *next);
        let stride = op.input_stride(dof);
        let input = &self.request.payload()[*next * stride..(*next + len) * stride];
        let out_stride = op.output_stride(dof);
        let out = &mut self.response.payload_mut()[*next * out_stride..(*next + len) * out_stride];
        let loads = self.loads.as_deref().unwrap_or(&NO_LOADS);
        *finite &= pool.evaluate_here_loaded(*model, op, loads, input, out);
        *next += len;
        true
    }
}

impl Server {
    /// Starts a batch that is not to be evaluated at once: from `service_shares_from(op)`
    /// configurations on on the pool (where it has workers), from `service_bite(op)` on by the
    /// service thread alone, bite by bite. `None`: evaluate it now (small, or `MAX_RUNNING`
    /// batches in progress). With the progress comes the batch's own copy of the request's
    /// loads (`self.loads`), if it has any: the workers read it while the batch runs. The
    /// caller keeps the request and the response, which own `input` and `output`, and the
    /// loads in `in_flight` until the batch is done.
    pub(crate) fn start_batch(
        &mut self,
        model: usize,
        op: Operation,
        count: usize,
        input: &[f64],
        output: &mut [std::mem::MaybeUninit<f64>],
    ) -> Option<(Progress, Option<Box<Loads>>)> {
        if count < service_bite(op) || self.in_flight.len() >= MAX_RUNNING {
            return None;
        }
        // Boxed, so that they stay where they are while the batch's record moves.
        let loads = (!self.loads.is_none()).then(|| Box::new(self.loads.clone()));
        if count >= service_shares_from(op) && self.pool.shares(count) {
            // SAFETY: both buffers and the loads stay alive and untouched until the pool reports
            // the batch done (see above; the loads are boxed in the batch's `InFlight`).
            let ticket = unsafe {
                self.pool.submit(
                    model,
                    op,
                    loads.as_deref().unwrap_or(&NO_LOADS),
                    input.as_ptr(),
                    count,
                    output.as_mut_ptr().cast(),
                )
            };
            if let Some(ticket) = ticket {
                return Some((Progress::Shared(ticket), loads));
            }
        }
        let progress = Progress::Here {
            model,
            count,
            next: 0,
            finite: true,
        };
        Some((progress, loads))
    }

    /// One bite of work on the large batches: of a batch the service thread runs alone if
    /// there is one, otherwise of the batches shared with the pool.
    pub(crate) fn advance_batches(&mut self) {
        let pool = &mut self.pool;
        if self.in_flight.iter_mut().any(|flight| flight.bite(pool)) {
            return;
        }
        if !self.pool.help(SERVICE_BITE) {
            // Nothing left to claim: the rest is held by workers. Where they share the cores
            // with other threads (clients, on a small machine), let them run.
            std::thread::yield_now();
        }
    }

    /// Sends the responses of the large batches that are complete.
    pub(crate) fn finish_batches(&mut self) {
        let mut k = 0;
        while k < self.in_flight.len() {
            let finite = match self.in_flight[k].progress {
                Progress::Shared(ticket) if self.pool.is_done(ticket) => {
                    self.pool.values_finite(ticket)
                }
                Progress::Here {
                    count,
                    next,
                    finite,
                    ..
                } if next >= count => finite,
                _ => {
                    k += 1;
                    continue;
                }
            };
            let done = self.in_flight.swap_remove(k);
            if !finite {
                // SAFETY: the batch is complete (see the send below): every value is written.
                unsafe {
                    reject_non_finite(
                        &done.request,
                        done.response,
                        done.op,
                        done.dof,
                        done.header.model_version,
                    )
                };
                continue;
            }
            let header = ResponseHeader {
                compute_ns: done.started.elapsed().as_nanos() as u64,
                ..done.header
            };
            // SAFETY: the batch is complete: a service-thread batch evaluated bites covering
            // 0..count (`next >= count`), each writing all its configurations' values; a shared
            // batch is reported done by the pool only once every configuration was written.
            // The payload was loaned with exactly count · output stride values (checked in
            // `answer`).
            unsafe { send_written(done.response, header) };
        }
    }
}
