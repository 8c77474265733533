//! Batch evaluation on a persistent worker pool.
//!
//! A batch is published in one of a few fixed slots; every thread — the pool's workers and the
//! owner of the pool, which helps — claims ranges of configurations from the slot with one
//! compare-and-swap and writes its own part of the output in place. The owner can also leave a
//! batch running ([`Pool::submit`]) and keep doing other work (the server answers small
//! requests meanwhile), checking back with [`Pool::is_done`]. No thread is spawned and nothing
//! is allocated per batch.
//!
//! A batch is evaluated with the pool's own version of its model, or with another version of
//! it that the caller gives (`*_as`: the same model with a payload, of the same dof, say), so
//! that callers with different versions of one model share the pool and its workspaces.

mod kernel;
mod pinning;
mod shared;
mod slot;
mod worker;

use std::mem::MaybeUninit;
use std::sync::atomic::{AtomicBool, AtomicU64, AtomicUsize, Ordering};
use std::sync::{Arc, Condvar, Mutex};
use std::thread::JoinHandle;

use kernel::Workspace;
pub use kernel::{Kernel, KernelChoice};
pub use pinning::pin_current_thread;
use shared::{encode_op, Shared};
use slot::{Slot, CLOSED};
use worker::worker_loop;

use crate::loads::Loads;
use crate::model::Model;
use crate::operation::Operation;
use crate::routing;

/// Batches that can run at once.
pub const MAX_RUNNING: usize = 8;

/// The owner's record of a batch it submitted; what the owner evaluates itself is counted
/// here and never published.
#[derive(Debug, Clone, Copy)]
struct Running {
    count: usize,
    done_here: usize,
}

/// A running batch.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Ticket {
    slot: usize,
}

/// Evaluates batches for a fixed set of models on `threads` threads, the owner included.
pub struct Pool {
    shared: Arc<Shared>,
    /// The current version of each model (see [`Pool::replace_model`]).
    models: Vec<Arc<Model>>,
    local: Vec<Workspace>,
    running: [Option<Running>; MAX_RUNNING],
    /// The model version each running batch is evaluated with, held until it is done (so that
    /// the caller may drop its own reference meanwhile; a clone moves no memory).
    holding: [Option<Arc<Model>>; MAX_RUNNING],
    /// Whether the inputs and results the owner evaluated itself were finite, per slot, since
    /// its last submission there.
    finite_here: [bool; MAX_RUNNING],
    generation: u64,
    workers: Vec<JoinHandle<()>>,
    choice: KernelChoice,
}

impl std::fmt::Debug for Pool {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Pool")
            .field("models", &self.shared.models.len())
            .field("threads", &self.threads())
            .finish()
    }
}

impl Pool {
    /// A pool of `threads` threads (the caller included) over `models`.
    pub fn new(models: Vec<Arc<Model>>, threads: usize, choice: KernelChoice) -> Pool {
        Pool::with_pinning(models, threads, choice, false)
    }

    /// Like [`Pool::new`]; with `pin`, worker w runs on core w only (the owner is expected to
    /// pin itself to core 0).
    pub fn with_pinning(
        models: Vec<Arc<Model>>,
        threads: usize,
        choice: KernelChoice,
        pin: bool,
    ) -> Pool {
        let shared = Arc::new(Shared {
            slots: (0..MAX_RUNNING)
                .map(|_| Slot::new(threads.max(1)))
                .collect(),
            models,
            publications: AtomicU64::new(0),
            sleepers: AtomicUsize::new(0),
            sleep_lock: Mutex::new(()),
            published: Condvar::new(),
            sleeps: AtomicU64::new(0),
            stop: AtomicBool::new(false),
        });
        // Workers are up (their start-up allocations done) before `new` returns.
        let started = Arc::new(std::sync::Barrier::new(threads.max(1)));
        let workers = (1..threads.max(1))
            .map(|w| {
                let workspaces: Vec<Workspace> =
                    shared.models.iter().map(|m| Workspace::new(m)).collect();
                let (shared, started) = (shared.clone(), started.clone());
                std::thread::Builder::new()
                    .name(format!("torqued-worker-{w}"))
                    .spawn(move || {
                        if pin && !pin_current_thread(w) {
                            eprintln!("torqued: warning: could not pin worker {w} to a core");
                        }
                        started.wait();
                        worker_loop(&shared, w, workspaces)
                    })
                    .expect("spawn worker thread")
            })
            .collect();
        started.wait();
        let local = shared.models.iter().map(|m| Workspace::new(m)).collect();
        Pool {
            models: shared.models.clone(),
            shared,
            local,
            running: [None; MAX_RUNNING],
            holding: std::array::from_fn(|_| None),
            finite_here: [true; MAX_RUNNING],
            generation: 0,
            workers,
            choice,
        }
    }

    /// Threads that evaluate batches, the owner included.
    pub fn threads(&self) -> usize {
        self.workers.len() + 1
    }

    /// The models, by index.
    pub fn models(&self) -> &[Arc<Model>] {
        &self.models
    }

    /// Evaluates model `index` as `model` from now on (the same model with a payload changed,
    /// say). Only while no batch runs, and only for a model of the same dof (the threads'
    /// workspaces are sized by it): otherwise nothing changes and the reason is returned.
    /// (A caller that wants another version for some batches only passes it to the `*_as`
    /// methods instead.)
    pub fn replace_model(&mut self, index: usize, model: Arc<Model>) -> Result<(), &'static str> {
        if self.busy() {
            return Err("batches are running");
        }
        if model.dof() != self.models[index].dof() {
            return Err("the model's dof differs");
        }
        self.models[index] = model;
        Ok(())
    }

    /// How many times a worker has gone to sleep for want of work since the pool started.
    pub fn worker_sleeps(&self) -> u64 {
        self.shared.sleeps.load(Ordering::Relaxed)
    }

    /// The kernel a batch of `count` configurations will run on.
    pub fn kernel_for(&self, count: usize) -> Kernel {
        match self.choice {
            KernelChoice::Scalar => Kernel::Scalar,
            KernelChoice::Simd => Kernel::Simd,
            KernelChoice::Auto if count >= routing::SIMD_FROM => Kernel::Simd,
            KernelChoice::Auto => Kernel::Scalar,
        }
    }

    /// Whether a batch of `count` configurations is worth sharing with the workers.
    pub fn shares(&self, count: usize) -> bool {
        !self.workers.is_empty() && count >= routing::POOL_SHARES_FROM
    }

    /// Evaluates a wire-layout batch of model `model` into `output` (which need not be
    /// initialised: every one of its values is written), helping the workers until it is
    /// done. Returns whether every input and result was finite; where one was not, the output is
    /// meaningless (`algorithm::batch::find_non_finite` and `find_non_finite_output` tell
    /// which). Panics if `output` does
    /// not hold `count · output_stride` values for the `count` configurations of `input`.
    pub fn evaluate(
        &mut self,
        model: usize,
        op: Operation,
        input: &[f64],
        output: &mut [MaybeUninit<f64>],
    ) -> bool {
        self.evaluate_loaded(model, op, &Loads::NONE, input, output)
    }

    /// [`Pool::evaluate`] with `loads` on every configuration.
    pub fn evaluate_loaded(
        &mut self,
        model: usize,
        op: Operation,
        loads: &Loads,
        input: &[f64],
        output: &mut [MaybeUninit<f64>],
    ) -> bool {
        self.evaluate_loaded_as(model, None, op, loads, input, output)
    }

    /// [`Pool::evaluate_loaded`] with `version` instead of the pool's model `model`, if given:
    /// another version of that model (the same model with a payload, say). Panics if its dof
    /// is not the model's (the threads' workspaces are sized by it).
    pub fn evaluate_loaded_as(
        &mut self,
        model: usize,
        version: Option<&Model>,
        op: Operation,
        loads: &Loads,
        input: &[f64],
        output: &mut [MaybeUninit<f64>],
    ) -> bool {
        let n = self.models[model].dof();
        assert!(
            version.is_none_or(|v| v.dof() == n),
            "a version of another dof"
        );
        let stride = self.models[model].input_stride(op).max(1);
        assert!(
            input.len().is_multiple_of(stride)
                && output.len() == input.len() / stride * op.output_stride(n),
            "batch lengths"
        );
        if n == 0 || input.is_empty() {
            return true;
        }
        let count = input.len() / stride;
        if !self.shares(count) {
            return self.evaluate_here_loaded_as(model, version, op, loads, input, output);
        }
        let version: *const Model = match version {
            Some(version) => version,
            None => Arc::as_ptr(&self.models[model]),
        };
        // SAFETY: both buffers and `version` (borrowed by this call, or the pool's own, which
        // `&mut self` keeps from being replaced) outlive the batch and are not touched by this
        // thread outside the pool until it is done: this function returns only then. Their
        // lengths are asserted above.
        let ticket = unsafe {
            self.publish(
                model,
                version,
                None,
                op,
                loads,
                input.as_ptr(),
                count,
                output.as_mut_ptr().cast::<f64>(),
            )
        };
        match ticket {
            Some(ticket) => {
                while !self.is_done(ticket) {
                    if !self.help(usize::MAX) {
                        std::hint::spin_loop();
                    }
                }
                self.values_finite(ticket)
            }
            // SAFETY: `version` points at the caller's borrowed model or the pool's own (see
            // above), both alive for this call.
            None => {
                let version = unsafe { &*version };
                self.evaluate_here_loaded_as(model, Some(version), op, loads, input, output)
            }
        }
    }

    /// Evaluates on the calling thread alone, whatever the size (for example one chunk of a
    /// batch the caller interleaves with other work). Returns whether every input and result was
    /// finite.
    pub fn evaluate_here(
        &mut self,
        model: usize,
        op: Operation,
        input: &[f64],
        output: &mut [MaybeUninit<f64>],
    ) -> bool {
        self.evaluate_here_loaded(model, op, &Loads::NONE, input, output)
    }

    /// [`Pool::evaluate_here`] with `loads` on every configuration.
    pub fn evaluate_here_loaded(
        &mut self,
        model: usize,
        op: Operation,
        loads: &Loads,
        input: &[f64],
        output: &mut [MaybeUninit<f64>],
    ) -> bool {
        self.evaluate_here_loaded_as(model, None, op, loads, input, output)
    }

    /// [`Pool::evaluate_here_loaded`] with `version` instead of the pool's model `model`, if
    /// given (see [`Pool::evaluate_loaded_as`]).
    pub fn evaluate_here_loaded_as(
        &mut self,
        model: usize,
        version: Option<&Model>,
        op: Operation,
        loads: &Loads,
        input: &[f64],
        output: &mut [MaybeUninit<f64>],
    ) -> bool {
        let n = self.models[model].dof();
        assert!(
            version.is_none_or(|v| v.dof() == n),
            "a version of another dof"
        );
        if n == 0 || input.is_empty() {
            return true;
        }
        let kernel = self.kernel_for(input.len() / self.models[model].input_stride(op).max(1));
        let version = version.unwrap_or(&self.models[model]);
        self.local[model].run(version, kernel, op, loads, input, output)
    }

    /// A kinematics query (`query`'s links must exist) for every configuration of `input` (q
    /// only), on this thread, in lane blocks, with `version` instead of the pool's model
    /// `model` if given; false if an input or a result is not finite.
    pub fn evaluate_kinematics_here_as(
        &mut self,
        model: usize,
        version: Option<&Model>,
        query: &crate::algorithm::kinematics::KinematicsQuery,
        input: &[f64],
        output: &mut [MaybeUninit<f64>],
    ) -> bool {
        let version = version.unwrap_or(&self.models[model]);
        self.local[model].kinematics(version, query, input, output)
    }

    /// Whether every input and every result of a batch was finite; meaningful once
    /// [`Pool::is_done`] returned true for the ticket, until the next [`Pool::submit`].
    pub fn values_finite(&self, ticket: Ticket) -> bool {
        self.finite_here[ticket.slot]
            && self.shared.slots[ticket.slot]
                .reported
                .finite
                .load(Ordering::Acquire)
    }

    /// Publishes a batch for the workers and returns at once; `None` when `MAX_RUNNING`
    /// batches are already running.
    ///
    /// # Safety
    /// `input` must point to `count · stride` readable, initialised values and `output` to
    /// `count · op.output_stride(dof)` writable ones (initialised or not: the pool only writes
    /// them, every one), both valid and not otherwise accessed until [`Pool::is_done`] returns
    /// true for the ticket; `loads` must stay alive and unchanged until then too.
    pub unsafe fn submit(
        &mut self,
        model: usize,
        op: Operation,
        loads: &Loads,
        input: *const f64,
        count: usize,
        output: *mut f64,
    ) -> Option<Ticket> {
        // SAFETY: the caller's promise (see above).
        unsafe { self.submit_as(model, None, op, loads, input, count, output) }
    }

    /// [`Pool::submit`] with `version` instead of the pool's model `model`, if given (another
    /// version of that model, see [`Pool::evaluate_loaded_as`]). The pool holds a reference to
    /// the version the batch runs with until it is done: the caller may drop its own. Panics
    /// if its dof is not the model's.
    ///
    /// # Safety
    /// As [`Pool::submit`].
    pub unsafe fn submit_as(
        &mut self,
        model: usize,
        version: Option<&Arc<Model>>,
        op: Operation,
        loads: &Loads,
        input: *const f64,
        count: usize,
        output: *mut f64,
    ) -> Option<Ticket> {
        let version = version.unwrap_or(&self.models[model]);
        assert_eq!(
            version.dof(),
            self.models[model].dof(),
            "a version of another dof"
        );
        // A reference count, no allocation.
        let held = version.clone();
        // SAFETY: `held` keeps the version alive until the batch is done (`is_done` drops it);
        // the rest is the caller's promise.
        unsafe {
            self.publish(
                model,
                Arc::as_ptr(&held),
                Some(held),
                op,
                loads,
                input,
                count,
                output,
            )
        }
    }

    /// Publishes a batch evaluated with `version` (a version of model `model`), holding `held`
    /// until it is done.
    ///
    /// # Safety
    /// As [`Pool::submit`]; besides, `version` must stay alive and unchanged until the batch
    /// is done (`held` may be what keeps it alive).
    unsafe fn publish(
        &mut self,
        model: usize,
        version: *const Model,
        held: Option<Arc<Model>>,
        op: Operation,
        loads: &Loads,
        input: *const f64,
        count: usize,
        output: *mut f64,
    ) -> Option<Ticket> {
        let index = self.running.iter().position(|r| r.is_none())?;
        if count as u64 >= CLOSED {
            return None;
        }
        let kernel = self.kernel_for(count);
        let slot = &self.shared.slots[index];
        self.generation += 1;
        // Closed first, so that no claim can race with the fields of the new batch.
        slot.close(self.generation);
        let batch = &slot.batch;
        batch.count.store(count, Ordering::Relaxed);
        batch.model.store(model, Ordering::Relaxed);
        // Alive while the batch runs (the caller's promise).
        batch.model_ptr.store(version.cast_mut(), Ordering::Relaxed);
        let loads: *const Loads = if loads.is_none() {
            std::ptr::null()
        } else {
            loads
        };
        batch.loads.store(loads.cast_mut(), Ordering::Relaxed);
        batch.op.store(encode_op(op), Ordering::Relaxed);
        batch
            .kernel
            .store(u8::from(kernel == Kernel::Simd), Ordering::Relaxed);
        batch.input.store(input as *mut f64, Ordering::Relaxed);
        batch.output.store(output, Ordering::Relaxed);
        slot.reported.done.store(0, Ordering::Relaxed);
        slot.reported.finite.store(true, Ordering::Relaxed);
        for (index, segment) in slot.segments.iter().enumerate() {
            let start = slot.segment_start(index, count) as u64;
            segment
                .cursor
                .store((self.generation << 32) | start, Ordering::Release);
        }
        self.running[index] = Some(Running {
            count,
            done_here: 0,
        });
        self.holding[index] = held;
        self.finite_here[index] = true;
        self.shared.announce();
        Some(Ticket { slot: index })
    }

    /// Whether the batch is complete (its output fully written); frees its slot when it is.
    pub fn is_done(&mut self, ticket: Ticket) -> bool {
        let Some(running) = self.running[ticket.slot] else {
            return true;
        };
        let slot = &self.shared.slots[ticket.slot];
        if running.done_here + slot.reported.done.load(Ordering::Acquire) < running.count {
            return false;
        }
        slot.close(self.generation);
        self.running[ticket.slot] = None;
        // The last reference to a version given up meanwhile frees it here.
        self.holding[ticket.slot] = None;
        true
    }

    /// Whether any submitted batch is still running.
    pub fn busy(&self) -> bool {
        self.running.iter().any(|r| r.is_some())
    }

    /// Works on running batches, at most `limit` configurations at a time; returns whether
    /// there was anything to do.
    pub fn help(&mut self, limit: usize) -> bool {
        let Some(claim) = self.shared.claim(0, limit) else {
            return false;
        };
        let finite = self.shared.work(&claim, &mut self.local);
        self.finite_here[claim.slot] &= finite;
        if let Some(running) = &mut self.running[claim.slot] {
            running.done_here += claim.len;
        }
        true
    }
}

impl Drop for Pool {
    fn drop(&mut self) {
        // Running batches borrow memory of our owner: finish them first.
        for index in 0..MAX_RUNNING {
            while !self.is_done(Ticket { slot: index }) {
                self.help(usize::MAX);
            }
        }
        self.shared.stop.store(true, Ordering::Relaxed);
        self.shared.announce();
        for worker in self.workers.drain(..) {
            let _ = worker.join();
        }
    }
}
