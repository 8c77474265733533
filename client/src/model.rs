//! A handle on one served model: single-configuration calls and zero-copy batches.

use std::cell::Cell;
use std::mem::MaybeUninit;
use std::rc::Rc;
use std::time::{Duration, Instant};

use iceoryx2::prelude::*;
use torqued_shared::catalog::CatalogModel;
use torqued_shared::protocol::{Operation, RequestHeader, ResponseHeader, Status};
use torqued_shared::services::{model_service, ModelServiceFactory};

use crate::connection::{Connection, Polling};
use crate::error::{transport, ClientError};

type Port =
    iceoryx2::port::client::Client<ipc::Service, [f64], RequestHeader, [f64], ResponseHeader>;
type Pending = iceoryx2::pending_response::PendingResponse<
    ipc::Service,
    [f64],
    RequestHeader,
    [f64],
    ResponseHeader,
>;
type Response = iceoryx2::response::Response<ipc::Service, [f64], ResponseHeader>;
type RequestUninit = iceoryx2::request_mut_uninit::RequestMutUninit<
    ipc::Service,
    [MaybeUninit<f64>],
    RequestHeader,
    [f64],
    ResponseHeader,
>;

/// After this long a client waiting for a single configuration stops busy-polling and sleeps
/// between polls.
const SPIN_BEFORE_YIELD: Duration = Duration::from_micros(200);
/// The same for a batch of more than one lane block: the server computes on every core it has,
/// and a client spinning on one of them would slow it down.
const BATCH_SPIN_BEFORE_YIELD: Duration = Duration::from_micros(10);
/// After spinning, a waiting client polls between yields of its core this long, then sleeps
/// between polls: a yielding thread still competes for the cores the server computes on.
const YIELD_PHASE: Duration = Duration::from_micros(300);
/// How often a waiting client checks that the server is still alive.
const LIVENESS_PERIOD: Duration = Duration::from_millis(50);

/// Requests for one model of a connected server.
pub struct ModelHandle {
    connection: Rc<Connection>,
    info: CatalogModel,
    port: Port,
    next_id: Cell<u64>,
    _service: ModelServiceFactory<ipc::Service>,
}

impl std::fmt::Debug for ModelHandle {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("ModelHandle")
            .field("model", &self.info.name)
            .field("dof", &self.info.dof)
            .finish()
    }
}

impl ModelHandle {
    pub(crate) fn open(
        connection: Rc<Connection>,
        info: CatalogModel,
    ) -> Result<Self, ClientError> {
        let service = model_service(&connection.node, &info.name, false).map_err(|e| {
            ClientError::ServerUnavailable {
                instance: connection.instance.clone(),
                reason: e,
            }
        })?;
        let port = service
            .client_builder()
            .initial_max_slice_len(3 * info.dof.max(1) * 1024)
            .allocation_strategy(AllocationStrategy::PowerOfTwo)
            .create()
            .map_err(|e| transport("client port", e))?;
        let handle = ModelHandle {
            connection,
            info,
            port,
            next_id: Cell::new(1),
            _service: service,
        };
        let q = vec![0.0; handle.dof()];
        let mut tau = vec![0.0; handle.dof()];
        for _ in 0..handle.connection.options.warmup_round_trips {
            handle.echo(&q, &mut tau)?;
        }
        Ok(handle)
    }

    pub fn name(&self) -> &str {
        &self.info.name
    }

    pub fn dof(&self) -> usize {
        self.info.dof
    }

    /// Joint names in the order of every vector.
    pub fn joint_names(&self) -> impl Iterator<Item = &str> {
        self.info.joints.iter().map(|j| j.name.as_str())
    }

    /// Everything the server said about this model (limits, gravity, mass).
    pub fn info(&self) -> &CatalogModel {
        &self.info
    }

    /// τ = M(q) q̈ + C(q, q̇) q̇ + g(q) for one configuration.
    pub fn inverse_dynamics(
        &self,
        q: &[f64],
        qd: &[f64],
        qdd: &[f64],
        tau: &mut [f64],
    ) -> Result<(), ClientError> {
        self.single(
            Operation::InverseDynamics,
            &[("q", q), ("qd", qd), ("qdd", qdd)],
            tau,
        )
    }

    /// τ = g(q) for one configuration.
    pub fn gravity(&self, q: &[f64], tau: &mut [f64]) -> Result<(), ClientError> {
        self.single(Operation::Gravity, &[("q", q)], tau)
    }

    /// A round trip with no computation: the transport's own cost.
    pub fn echo(&self, q: &[f64], tau: &mut [f64]) -> Result<(), ClientError> {
        self.single(Operation::Echo, &[("q", q)], tau)
    }

    fn single(
        &self,
        operation: Operation,
        fields: &[(&'static str, &[f64])],
        tau: &mut [f64],
    ) -> Result<(), ClientError> {
        let n = self.dof();
        for &(field, values) in fields.iter().chain(std::iter::once(&("tau", &*tau))) {
            self.check_len(field, values.len())?;
        }
        let mut request = self.loan(operation, 1, fields.len() * n)?;
        let payload = request.payload_mut();
        if payload.len() != fields.len() * n {
            return Err(ClientError::Transport(format!(
                "loaned {} values for a request of {}",
                payload.len(),
                fields.len() * n
            )));
        }
        let mut written = 0;
        for (slot, &(_, values)) in payload.chunks_exact_mut(n.max(1)).zip(fields) {
            for (dst, &src) in slot.iter_mut().zip(values) {
                dst.write(src);
                written += 1;
            }
        }
        debug_assert_eq!(written, payload.len());
        // SAFETY: the payload holds exactly fields.len() · n values (checked above), and the
        // loop wrote each of them: `fields` has fields.len() slices of n values each (every
        // length checked against dof at the top), one per chunk of n.
        let request = unsafe { request.assume_init() };
        let pending = request.send().map_err(|e| transport("send", e))?;
        self.wake_server();
        let response = self.wait(&pending, SPIN_BEFORE_YIELD)?;
        tau.copy_from_slice(&response.payload()[..n]);
        Ok(())
    }

    fn check_len(&self, field: &'static str, got: usize) -> Result<(), ClientError> {
        if got == self.dof() {
            Ok(())
        } else {
            Err(ClientError::WrongLength {
                model: self.info.name.clone(),
                field,
                expected: self.dof(),
                got,
            })
        }
    }

    fn loan(
        &self,
        operation: Operation,
        count: usize,
        len: usize,
    ) -> Result<RequestUninit, ClientError> {
        let mut request = self
            .port
            .loan_slice_uninit(len)
            .map_err(|e| transport("loan request", e))?;
        let id = self.next_id.get();
        self.next_id.set(id.wrapping_add(1));
        *request.user_header_mut() = RequestHeader {
            operation: operation as u32,
            count: count as u32,
            dof: self.dof() as u32,
            request_id: id,
            ..RequestHeader::default()
        };
        Ok(request)
    }

    fn wake_server(&self) {
        if let Some(notifier) = &self.connection.wake {
            let _ = notifier.notify();
        }
    }

    /// Polls for the response: spins first (lowest latency), then yields the core, checks the
    /// server is alive, and gives up after the timeout.
    fn wait(&self, pending: &Pending, spin: Duration) -> Result<Response, ClientError> {
        let start = Instant::now();
        let timeout = self.connection.options.timeout;
        let mut last_liveness = start;
        let mut polls = 0u32;
        loop {
            match pending.receive() {
                Ok(Some(response)) => return check_status(response),
                Ok(None) => {}
                Err(e) => return Err(transport("receive", e)),
            }
            polls = polls.wrapping_add(1);
            if !polls.is_multiple_of(64) {
                std::hint::spin_loop();
                continue;
            }
            let now = Instant::now();
            let waited = now - start;
            if waited > timeout {
                return Err(ClientError::Timeout {
                    timeout_ms: timeout.as_millis(),
                });
            }
            if now - last_liveness > LIVENESS_PERIOD {
                last_liveness = now;
                // A killed server never answers; once its node is cleaned up the request is
                // no longer connected to any server.
                self.connection.node.try_cleanup_dead_nodes();
                if !pending.is_connected() {
                    // Answered just before the server let go of the request?
                    if let Ok(Some(response)) = pending.receive() {
                        return check_status(response);
                    }
                    return Err(ClientError::ServerGone {
                        instance: self.connection.instance.clone(),
                    });
                }
            }
            if self.connection.options.polling == Polling::Sleep || waited > spin + YIELD_PHASE {
                std::thread::sleep(Duration::from_micros(20));
            } else if waited > spin {
                // Give the core to any thread that wants it (the server's, on a small
                // machine) but keep polling: a sleep lasts 50–100 µs on Linux whatever it
                // asks for (timer slack), too long for a batch of a few thousand.
                std::thread::yield_now();
            }
        }
    }

    /// Loans a request for `count` configurations in shared memory; fill it in place, then send.
    /// (`Operation::Echo` batches carry 3·dof values per configuration, like inverse dynamics.)
    pub fn batch(
        &self,
        operation: Operation,
        count: usize,
    ) -> Result<BatchRequest<'_>, ClientError> {
        let max = self.connection.catalog.max_batch;
        if count == 0 || count > max {
            return Err(ClientError::BatchSize { got: count, max });
        }
        // An echo carries an inverse-dynamics-sized payload: the same bytes, no computation.
        let stride = operation.input_stride(self.dof()).unwrap_or(3 * self.dof());
        let request = self.loan(operation, count, count * stride)?;
        Ok(BatchRequest {
            handle: self,
            request,
            stride,
            count,
            written: 0,
        })
    }
}

fn check_status(response: Response) -> Result<Response, ClientError> {
    let header = *response.user_header();
    match Status::from_u32(header.status) {
        Status::Ok => Ok(response),
        status => Err(ClientError::Rejected {
            status,
            header: Box::new(header),
        }),
    }
}

/// A batch request being written in shared memory.
///
/// The loan starts unwritten (it may hold an earlier request's bytes). Write it front to back
/// with [`push`](Self::push) / [`write_all`](Self::write_all), which initialise as they go, or
/// take the whole payload with [`values_mut`](Self::values_mut), which first sets every value
/// not yet written to 0.0. [`submit`](Self::submit) refuses a batch with unwritten values, so
/// safe code can neither read nor send memory this request did not write.
pub struct BatchRequest<'h> {
    handle: &'h ModelHandle,
    request: RequestUninit,
    stride: usize,
    count: usize,
    /// The payload's first `written` values have been written by this request.
    written: usize,
}

impl std::fmt::Debug for BatchRequest<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("BatchRequest")
            .field("count", &self.count)
            .field("stride", &self.stride)
            .field("written", &self.written)
            .finish()
    }
}

impl<'h> BatchRequest<'h> {
    pub fn count(&self) -> usize {
        self.count
    }

    /// Values per configuration: 3·dof for inverse dynamics ([q | q̇ | q̈]), dof for gravity.
    pub fn stride(&self) -> usize {
        self.stride
    }

    /// Configurations written so far (front to back).
    pub fn configs_written(&self) -> usize {
        self.written / self.stride.max(1)
    }

    /// Writes the next configuration (`stride` values: [q | q̇ | q̈] or [q]).
    pub fn push(&mut self, config: &[f64]) -> Result<(), ClientError> {
        if config.len() != self.stride {
            return Err(ClientError::WrongBatchLength {
                what: "the configuration",
                expected: self.stride,
                got: config.len(),
            });
        }
        let payload = self.request.payload_mut();
        let Some(slots) = payload.get_mut(self.written..self.written + config.len()) else {
            return Err(ClientError::BatchFull { count: self.count });
        };
        for (slot, &value) in slots.iter_mut().zip(config) {
            slot.write(value);
        }
        self.written += config.len();
        Ok(())
    }

    /// Writes every configuration at once: `values` holds count · stride values,
    /// configuration-major.
    pub fn write_all(&mut self, values: &[f64]) -> Result<(), ClientError> {
        let len = self.count * self.stride;
        if values.len() != len {
            return Err(ClientError::WrongBatchLength {
                what: "the batch",
                expected: len,
                got: values.len(),
            });
        }
        for (slot, &value) in self.request.payload_mut().iter_mut().zip(values) {
            slot.write(value);
        }
        self.written = len;
        Ok(())
    }

    /// The whole payload, configuration-major, to fill in place. Values not yet written are set
    /// to 0.0 first (a pass over the rest of the loan), so the slice never shows memory this
    /// request did not write.
    pub fn values_mut(&mut self) -> &mut [f64] {
        let payload = self.request.payload_mut();
        for slot in &mut payload[self.written..] {
            slot.write(0.0);
        }
        self.written = payload.len();
        // SAFETY: every element of `payload` is initialised: the first `written` values by
        // `push`/`write_all`/an earlier call (the invariant of `written`), the rest just above.
        // `MaybeUninit<f64>` has the layout of `f64`, and the slice borrows `self` mutably, so
        // nothing else touches the loan while it lives.
        unsafe { &mut *(payload as *mut [MaybeUninit<f64>] as *mut [f64]) }
    }

    /// Configuration k's values (see [`values_mut`](Self::values_mut)).
    pub fn config_mut(&mut self, k: usize) -> &mut [f64] {
        let stride = self.stride;
        &mut self.values_mut()[k * stride..(k + 1) * stride]
    }

    /// Sends the batch; the answer is collected with [`PendingBatch::wait`]. Refused with
    /// [`ClientError::Unwritten`] unless every value was written.
    pub fn submit(mut self) -> Result<PendingBatch<'h>, ClientError> {
        let len = self.request.payload_mut().len();
        if self.written != len {
            return Err(ClientError::Unwritten {
                written: self.configs_written(),
                count: self.count,
            });
        }
        // SAFETY: all `len` payload values were written by this request (`written == len`,
        // the invariant of `written`), so the payload is initialised.
        let request = unsafe { self.request.assume_init() };
        let pending = request.send().map_err(|e| transport("send", e))?;
        self.handle.wake_server();
        Ok(PendingBatch {
            handle: self.handle,
            pending,
            count: self.count,
        })
    }

    /// Sends the batch and waits for its answer.
    pub fn send(self) -> Result<BatchResponse, ClientError> {
        self.submit()?.wait()
    }
}

/// A batch on its way.
pub struct PendingBatch<'h> {
    handle: &'h ModelHandle,
    pending: Pending,
    count: usize,
}

impl std::fmt::Debug for PendingBatch<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("PendingBatch").finish()
    }
}

impl PendingBatch<'_> {
    pub fn wait(self) -> Result<BatchResponse, ClientError> {
        let spin = if self.count > 16 {
            BATCH_SPIN_BEFORE_YIELD
        } else {
            SPIN_BEFORE_YIELD
        };
        let response = self.handle.wait(&self.pending, spin)?;
        Ok(BatchResponse {
            dof: self.handle.dof(),
            response,
        })
    }
}

/// τ for every configuration of a batch, read in place from shared memory.
pub struct BatchResponse {
    dof: usize,
    response: Response,
}

impl std::fmt::Debug for BatchResponse {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("BatchResponse")
            .field("count", &self.count())
            .finish()
    }
}

impl BatchResponse {
    pub fn count(&self) -> usize {
        self.response.payload().len() / self.dof.max(1)
    }

    /// All torques, configuration-major.
    pub fn as_slice(&self) -> &[f64] {
        self.response.payload()
    }

    /// Configuration k's torques.
    pub fn tau(&self, k: usize) -> &[f64] {
        &self.as_slice()[k * self.dof..(k + 1) * self.dof]
    }

    /// Time the server spent computing.
    pub fn compute_time(&self) -> Duration {
        Duration::from_nanos(self.response.user_header().compute_ns)
    }
}
