//! Large batches in progress: evaluated on the pool or by the service thread in chunks, while
//! the service thread keeps answering other requests; sent once complete.

use std::sync::Arc;
use std::time::Instant;

use torqued_dynamics::loads::{Loads, NO_LOADS};
use torqued_dynamics::model::Model;
use torqued_dynamics::operation::Operation;
use torqued_dynamics::pool::{Pool, Ticket, MAX_RUNNING};
use torqued_dynamics::routing::{service_bite, service_shares_from, SERVICE_CHUNK};
use torqued_shared::protocol::ResponseHeader;

use super::answer::reject_non_finite;
use super::exchange::{Exchange, Reply};
use super::Server;

/// A real-time service thread still evaluates batches up to this size at once (a few
/// microseconds); larger ones go to the workers.
const REALTIME_INLINE_BATCH: usize = 16;
/// How a large batch is being evaluated.
pub(crate) enum Progress {
    /// Published to the pool; its workers and the service thread claim parts of it.
    Shared(Ticket),
    /// For the pool, when it has a free slot: a real-time service thread evaluates no large
    /// batch itself (see [`Server::start_batch`]).
    Queued { model: usize, count: usize },
    /// Evaluated by the service thread alone, one chunk per turn of the loop.
    Here {
        model: usize,
        count: usize,
        next: usize,
        finite: bool,
    },
}

/// A large batch in progress while the service thread keeps answering.
pub(crate) struct InFlight {
    /// The client handle it came on (which stays until the batch is answered); `None` over
    /// Zenoh.
    pub(crate) handle: Option<u64>,
    /// The handle's own version of the model when the batch came (its payloads), if it had one:
    /// the whole batch is evaluated with it, whatever the handle changes meanwhile. `None`: the
    /// served model, which changes only between batches (`--shared-payloads`).
    pub(crate) version: Option<Arc<Model>>,
    pub(crate) progress: Progress,
    pub(crate) header: ResponseHeader,
    pub(crate) response: Reply,
    pub(crate) started: Instant,
    pub(crate) op: Operation,
    pub(crate) shape: torqued_shared::Shape,
    /// The request's wrenches and friction switch, if any (the workers read them: boxed, so
    /// that they stay where they are while this record moves).
    pub(crate) loads: Option<Box<Loads>>,
    /// Owns the request's values (in shared memory, or on the heap for Zenoh: a buffer that
    /// stays where it is while this record moves), which the workers are reading.
    pub(crate) request: Exchange,
}

impl InFlight {
    /// Hands a queued batch to the pool if it has a free slot; true if it did.
    fn submit_queued(&mut self, pool: &mut Pool) -> bool {
        let Progress::Queued { model, count } = self.progress else {
            return false;
        };
        let input = self.request.payload().as_ptr();
        let output = self.response.payload_mut().as_mut_ptr().cast();
        let loads = self.loads.as_deref().unwrap_or(&NO_LOADS);
        // SAFETY: the request and the response own `input` (count · input stride values,
        // checked with the request) and `output` (loaned with count · output stride values):
        // shared memory, or for Zenoh heap buffers of their own, which stay where they are when
        // this record moves (a Vec moves its pointer, not its buffer, and neither is resized).
        // They and the boxed loads live in this record, untouched by the service thread, until
        // `finish_batches` sees the pool report the ticket done (the pool holds the model
        // version itself).
        match unsafe {
            pool.submit_as(
                model,
                self.version.as_ref(),
                self.op,
                loads,
                input,
                count,
                output,
            )
        } {
            Some(ticket) => {
                self.progress = Progress::Shared(ticket);
                true
            }
            None => false,
        }
    }

    /// Evaluates the next chunk of a batch the service thread runs alone; false if this batch
    /// is not one, or has nothing left.
    pub(crate) fn chunk(&mut self, pool: &mut Pool) -> bool {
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
        let (op, dof) = (self.op, self.shape.nv);
        let len = service_bite(op).min(*count - *next);
        let stride = op.input_stride(self.shape.nq, dof);
        let input = &self.request.payload()[*next * stride..(*next + len) * stride];
        let out_stride = op.output_stride(dof);
        let out = &mut self.response.payload_mut()[*next * out_stride..(*next + len) * out_stride];
        let loads = self.loads.as_deref().unwrap_or(&NO_LOADS);
        *finite &=
            pool.evaluate_here_loaded_as(*model, self.version.as_deref(), op, loads, input, out);
        *next += len;
        true
    }
}

impl Server {
    /// Starts a batch that is not to be evaluated at once: from `service_shares_from(op)`
    /// configurations on on the pool (where it has workers), from `service_bite(op)` on by the
    /// service thread alone, chunk by chunk; with `batches_on_workers`, from
    /// `REALTIME_INLINE_BATCH` on, queued for the pool. `None`: evaluate it now (small, or
    /// `MAX_RUNNING` batches in progress). With the progress comes the batch's own copy of the request's
    /// loads (`self.loads`), if it has any: the workers read it while the batch runs. The
    /// caller keeps the request and the response, which own `input` and `output`, and the
    /// loads in `in_flight` until the batch is done. `version`: the handle's own version of the
    /// model, if it has one (the caller keeps it with the batch, for its chunks and its queued
    /// submission).
    pub(crate) fn start_batch(
        &mut self,
        model: usize,
        version: Option<&Arc<Model>>,
        op: Operation,
        count: usize,
        input: &[f64],
        output: &mut [std::mem::MaybeUninit<f64>],
    ) -> Option<(Progress, Option<Box<Loads>>)> {
        if self.batches_on_workers
            && count > REALTIME_INLINE_BATCH
            // At most one per client handle, usually; beyond it a batch is evaluated as
            // without real-time priority.
            && self.in_flight.len() < self.max_clients
        {
            // A real-time service thread that computed the large batches itself would, under
            // a steady stream of them, use its core beyond the kernel's real-time share
            // (sched_rt_runtime_us, 95%) and be stopped for the rest of each second (50 ms):
            // every client, the control loop's included, would wait that long. The workers
            // (ordinary threads) take them: `advance_batches`, next in the loop, hands the
            // batch to the pool, or it waits there for a free slot.
            return Some((Progress::Queued { model, count }, self.batch_loads()));
        }
        if count < service_bite(op) || self.in_flight.len() >= MAX_RUNNING {
            return None;
        }
        let loads = self.batch_loads();
        if count >= service_shares_from(op) && self.pool.shares(count) {
            // SAFETY: both buffers (shared memory, or a Zenoh exchange's heap buffers, which do
            // not move with their record) and the loads stay alive and untouched until the pool
            // reports the batch done: the caller keeps them in the batch's `InFlight` (see
            // `InFlight::submit_queued`; the loads are boxed there).
            let ticket = unsafe {
                self.pool.submit_as(
                    model,
                    version,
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

    /// The batch's own copy of the request's loads, if it has any: boxed, so that they stay
    /// where they are while the batch's record moves.
    fn batch_loads(&self) -> Option<Box<Loads>> {
        (!self.loads.is_none()).then(|| Box::new(self.loads.clone()))
    }

    /// One chunk of work on the large batches: of a batch the service thread runs alone if
    /// there is one, otherwise of the batches shared with the pool.
    /// Returns whether it did anything (a chunk, a claim helped with, a queued batch handed
    /// to the pool). With `batches_on_workers` it computes nothing: it hands queued batches to
    /// the pool, in arrival order, as slots free up.
    pub(crate) fn advance_batches(&mut self) -> bool {
        let pool = &mut self.pool;
        if self.batches_on_workers {
            let mut submitted = false;
            for flight in &mut self.in_flight {
                if matches!(flight.progress, Progress::Queued { .. }) {
                    if !flight.submit_queued(pool) {
                        break;
                    }
                    submitted = true;
                }
            }
            return submitted;
        }
        if self.in_flight.iter_mut().any(|flight| flight.chunk(pool)) {
            return true;
        }
        if self.pool.help(SERVICE_CHUNK) {
            return true;
        }
        // Nothing left to claim: the rest is held by workers. Where they share the cores
        // with other threads (clients, on a small machine), let them run.
        std::thread::yield_now();
        false
    }

    /// Sends the responses of the large batches that are complete; returns how many.
    pub(crate) fn finish_batches(&mut self) -> usize {
        let mut finished = 0;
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
            // `remove`, not `swap_remove`: the list stays in arrival order, so that queued
            // batches go to the pool first come, first served (at most 64 entries).
            let done = self.in_flight.remove(k);
            finished += 1;
            if !finite {
                // SAFETY: the batch is complete (see the send below): every value is written.
                unsafe {
                    reject_non_finite(
                        &done.request,
                        done.response,
                        done.op,
                        done.shape,
                        done.header.model_version,
                    )
                };
                continue;
            }
            let header = ResponseHeader {
                compute_ns: done.started.elapsed().as_nanos() as u64,
                ..done.header
            };
            // SAFETY: the batch is complete: a service-thread batch evaluated chunks covering
            // 0..count (`next >= count`), each writing all its configurations' values; a shared
            // batch is reported done by the pool only once every configuration was written.
            // The payload was loaned with exactly count · output stride values (checked in
            // `answer`).
            unsafe { done.request.send_written(done.response, header) };
        }
        finished
    }
}
