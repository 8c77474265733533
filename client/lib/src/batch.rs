//! Zero-copy batches: a request loaned in shared memory and written in place by a writer that
//! initialises as it goes, and the answer read in place.

use std::mem::MaybeUninit;
use std::time::Duration;

use torqued_shared::protocol::{Operation, WRENCH_VALUES};

use crate::error::{transport, ClientError};
use crate::loads::Loads;
use crate::model::ModelHandle;
use crate::ports::{Pending, RequestUninit, Response};
use crate::shm_space::check_room;
use crate::wait::{wait_for, BATCH_SPIN_BEFORE_YIELD, SPIN_BEFORE_YIELD};

impl ModelHandle {
    /// Loans a request for `count` configurations in shared memory; fill it in place, then send.
    /// (`Operation::Echo` batches carry 3·dof values per configuration, like inverse dynamics.)
    pub fn batch(
        &self,
        operation: Operation,
        count: usize,
    ) -> Result<BatchRequest<'_>, ClientError> {
        self.batch_loaded(operation, count, None)
    }

    /// [`ModelHandle::batch`] with external wrenches and the friction switch, applied to every
    /// configuration (inverse dynamics, nonlinear effects, forward dynamics).
    pub fn batch_with(
        &self,
        operation: Operation,
        count: usize,
        loads: &Loads,
    ) -> Result<BatchRequest<'_>, ClientError> {
        self.batch_loaded(operation, count, Some(loads))
    }

    fn batch_loaded(
        &self,
        operation: Operation,
        count: usize,
        loads: Option<&Loads>,
    ) -> Result<BatchRequest<'_>, ClientError> {
        let out_stride = operation.output_stride(self.dof());
        let max = operation.max_count(self.dof(), self.connection.catalog.max_batch);
        if count == 0 || count > max {
            return Err(ClientError::BatchSize { got: count, max });
        }
        // An echo carries an inverse-dynamics-sized payload: the same bytes, no computation.
        let stride = operation
            .input_stride(self.shape())
            .unwrap_or(3 * self.dof());
        // Every value of a large request is about to be written into pages that /dev/shm may
        // not be able to back (`shm_space` says what this cannot rule out).
        let wrench_values = loads.map_or(0, |l| l.wrenches.len() * WRENCH_VALUES);
        check_room((count * stride + wrench_values) * std::mem::size_of::<f64>())?;
        // The wrenches after the configurations are written with the loan.
        let request = self.loan_with_loads(operation, count, count * stride, loads)?;
        Ok(BatchRequest {
            handle: self,
            request,
            stride,
            out_stride,
            count,
            written: 0,
        })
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
    out_stride: usize,
    count: usize,
    /// The payload's first `written` values have been written by this request; the wrenches
    /// after the configurations' `count · stride` values were written when it was loaned.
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
    /// A batch of `count` configurations of `stride` values in `request`, whose values after
    /// the configurations are already written; `out_stride` values per configuration back.
    pub(crate) fn new(
        handle: &'h ModelHandle,
        request: RequestUninit,
        stride: usize,
        out_stride: usize,
        count: usize,
    ) -> BatchRequest<'h> {
        BatchRequest {
            handle,
            request,
            stride,
            out_stride,
            count,
            written: 0,
        }
    }

    /// The configurations' part of the loan (the wrenches follow it).
    fn configs(&mut self) -> &mut [MaybeUninit<f64>] {
        let len = self.count * self.stride;
        &mut self.request.payload_mut()[..len]
    }

    /// Configurations in the batch.
    pub fn count(&self) -> usize {
        self.count
    }

    /// Values per configuration: 3·dof for inverse dynamics (`[q | q̇ | q̈]`), dof for gravity.
    pub fn stride(&self) -> usize {
        self.stride
    }

    /// Configurations written so far (front to back).
    pub fn configs_written(&self) -> usize {
        self.written / self.stride.max(1)
    }

    /// Writes the next configuration (`stride` values: `[q | q̇ | q̈]` or `[q]`).
    pub fn push(&mut self, config: &[f64]) -> Result<(), ClientError> {
        if config.len() != self.stride {
            return Err(ClientError::WrongBatchLength {
                what: "the configuration",
                expected: self.stride,
                got: config.len(),
            });
        }
        let written = self.written;
        let payload = self.configs();
        let Some(slots) = payload.get_mut(written..written + config.len()) else {
            return Err(ClientError::BatchFull { count: self.count });
        };
        for (slot, &value) in slots.iter_mut().zip(config) {
            slot.write(value);
        }
        self.written += config.len();
        Ok(())
    }

    /// Writes the next configuration from its fields, one slice per field in layout order
    /// (`[q, q̇, q̈]`, `[q]`, ...), q of nq values, the others of dof: the same as [`push`](Self::push) of
    /// their concatenation, without assembling it.
    pub fn push_fields(&mut self, fields: &[&[f64]]) -> Result<(), ClientError> {
        let total: usize = fields.iter().map(|f| f.len()).sum();
        let (nq, dof) = (self.handle.nq(), self.handle.dof());
        let lengths_fit = fields
            .iter()
            .enumerate()
            .all(|(k, f)| f.len() == if k == 0 { nq } else { dof });
        if total != self.stride || !lengths_fit {
            return Err(ClientError::WrongBatchLength {
                what: "the configuration",
                expected: self.stride,
                got: total,
            });
        }
        let written = self.written;
        let payload = self.configs();
        let Some(slots) = payload.get_mut(written..written + total) else {
            return Err(ClientError::BatchFull { count: self.count });
        };
        for (slot, &value) in slots.iter_mut().zip(fields.iter().flat_map(|f| f.iter())) {
            slot.write(value);
        }
        self.written += total;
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
        for (slot, &value) in self.configs().iter_mut().zip(values) {
            slot.write(value);
        }
        self.written = len;
        Ok(())
    }

    /// The whole payload, configuration-major, to fill in place. Values not yet written are set
    /// to 0.0 first (a pass over the rest of the loan), so the slice never shows memory this
    /// request did not write.
    pub fn values_mut(&mut self) -> &mut [f64] {
        let written = self.written;
        let payload = self.configs();
        for slot in &mut payload[written..] {
            slot.write(0.0);
        }
        let len = payload.len();
        self.written = len;
        let payload = self.configs();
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
    pub fn submit(self) -> Result<PendingBatch<'h>, ClientError> {
        let len = self.count * self.stride;
        if self.written != len {
            return Err(ClientError::Unwritten {
                written: self.configs_written(),
                count: self.count,
            });
        }
        // SAFETY: all `len` configuration values were written by this request (`written ==
        // len`, the invariant of `written`), and the wrenches after them when it was loaned
        // (`loan_with_loads` writes every one), so the payload is initialised.
        let request = unsafe { self.request.assume_init() };
        let pending = request.send().map_err(|e| transport("send", e))?;
        self.handle.wake_server();
        Ok(PendingBatch {
            handle: self.handle,
            pending,
            count: self.count,
            out_stride: self.out_stride,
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
    out_stride: usize,
}

impl std::fmt::Debug for PendingBatch<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("PendingBatch").finish()
    }
}

impl PendingBatch<'_> {
    /// Waits for the answer (spinning, then yielding, then sleeping; see
    /// [`crate::ClientOptions`]) and checks its status.
    pub fn wait(self) -> Result<BatchResponse, ClientError> {
        let spin = if self.count > 16 {
            BATCH_SPIN_BEFORE_YIELD
        } else {
            SPIN_BEFORE_YIELD
        };
        let response = wait_for(&self.handle.connection, &self.pending, spin)?;
        self.handle
            .record_model_version(response.user_header().model_version);
        let len = response.payload().len();
        if len != self.count * self.out_stride {
            return Err(ClientError::Transport(format!(
                "an ok answer of {len} values for {} configurations of {}",
                self.count, self.out_stride
            )));
        }
        Ok(BatchResponse {
            stride: self.out_stride,
            response,
        })
    }
}

/// The result for every configuration of a batch (τ, q̈, or M row-major, as the operation
/// says), read in place from shared memory.
pub struct BatchResponse {
    /// Values per configuration: dof, or dof² for the mass matrix.
    stride: usize,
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
    /// Configurations answered.
    pub fn count(&self) -> usize {
        self.response.payload().len() / self.stride.max(1)
    }

    /// Every result, configuration-major.
    pub fn as_slice(&self) -> &[f64] {
        self.response.payload()
    }

    /// Configuration k's result: τ (N·m, N), q̈ (rad/s², m/s²) or M (dof × dof, row-major).
    pub fn result(&self, k: usize) -> &[f64] {
        &self.as_slice()[k * self.stride..(k + 1) * self.stride]
    }

    /// Configuration k's torques (the same as [`result`](Self::result)).
    pub fn tau(&self, k: usize) -> &[f64] {
        self.result(k)
    }

    /// The version of the model the batch was computed with (see
    /// [`ModelHandle::model_version`]).
    pub fn model_version(&self) -> u32 {
        self.response.user_header().model_version
    }

    /// Time the server spent computing.
    pub fn compute_time(&self) -> Duration {
        Duration::from_nanos(self.response.user_header().compute_ns)
    }
}
