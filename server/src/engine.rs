//! Batch evaluation on a persistent worker pool.
//!
//! A batch is published in one of a few fixed slots; every thread — the pool's workers and the
//! owner of the pool, which helps — claims ranges of configurations from the slot with one
//! compare-and-swap and writes its own part of the output in place. The owner can also leave a
//! batch running ([`Pool::submit`]) and keep doing other work (the server answers small
//! requests meanwhile), checking back with [`Pool::is_done`]. No thread is spawned and nothing
//! is allocated per batch.

use std::sync::atomic::{AtomicBool, AtomicPtr, AtomicU64, AtomicU8, AtomicUsize, Ordering};
use std::sync::{Arc, Condvar, Mutex};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

use crate::batch_json::Op;
use std::mem::MaybeUninit;

use crate::dynamics::batch::{all_finite, as_output, evaluate_scalar_into, input_stride};
use crate::dynamics::Data;
use crate::model::Model;
use crate::simd::{detected_isa, evaluate_simd_into, Isa, SimdData, W as SIMD_W};

/// Which kernel evaluates a batch.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum, Default)]
pub enum KernelChoice {
    /// One configuration at a time.
    Scalar,
    /// Lanes across configurations.
    Simd,
    /// SIMD for batches of at least one lane block, scalar otherwise.
    #[default]
    Auto,
}

/// The kernel actually run.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Kernel {
    Scalar,
    Simd,
}

impl Kernel {
    pub fn name(self) -> &'static str {
        match self {
            Kernel::Scalar => "scalar",
            Kernel::Simd => match detected_isa() {
                Isa::Avx512 => "simd-avx512",
                Isa::Avx2 => "simd-avx2",
                Isa::Portable => "simd-portable",
            },
        }
    }
}

/// Per-thread scratch for one model.
#[derive(Debug)]
struct Workspace {
    data: Data,
    lanes: SimdData,
}

impl Workspace {
    fn new(model: &Model) -> Self {
        Workspace {
            data: Data::new(model),
            lanes: SimdData::new(model),
        }
    }

    /// Evaluates, writing every value of `output`; returns whether every input was finite
    /// (otherwise the output is meaningless).
    fn run(
        &mut self,
        model: &Model,
        kernel: Kernel,
        op: Op,
        input: &[f64],
        output: &mut [MaybeUninit<f64>],
    ) -> bool {
        match kernel {
            Kernel::Scalar => {
                evaluate_scalar_into(model, &mut self.data, op, input, output);
                all_finite(input)
            }
            Kernel::Simd => {
                evaluate_simd_into(detected_isa(), model, &mut self.lanes, op, input, output)
            }
        }
    }
}

/// Batches that can run at once.
pub const MAX_RUNNING: usize = 8;
/// Batches below this size run on the calling thread alone.
const MIN_SHARED_BATCH: usize = 256;
/// `next` value of a segment that takes no claims (also the largest batch a slot accepts + 1).
const CLOSED: u64 = u32::MAX as u64;
/// A claim takes half of what is left of a segment, within these bounds: large claims while
/// much is left (few claims), small ones at the end (threads finish together).
const MIN_CLAIM: usize = 32;
const MAX_CLAIM: usize = 512;
/// How long an idle worker polls before it sleeps.
const WORKER_SPIN: Duration = Duration::from_micros(50);
/// After this long idle, a polling worker yields its core between polls.
const WORKER_YIELD_AFTER: Duration = Duration::from_micros(5);

/// The claim cursor of one thread's share of a batch, alone in its cache line(s).
/// It packs (generation << 32 | next configuration to claim).
#[repr(align(128))]
struct Segment {
    cursor: AtomicU64,
}

/// What a batch is: written by its owner before the batch opens, only read while it runs.
#[repr(align(128))]
struct Batch {
    count: AtomicUsize,
    model: AtomicUsize,
    op: AtomicU8,
    kernel: AtomicU8,
    input: AtomicPtr<f64>,
    output: AtomicPtr<f64>,
}

/// What the workers report of a batch, once each when they have no more of it to do.
#[repr(align(128))]
struct Reported {
    done: AtomicUsize,
    /// Cleared by a worker whose ranges had a non-finite input.
    finite: AtomicBool,
}

/// One published batch, cut into one contiguous segment per thread. Each thread claims from
/// its own segment first and takes from the others' only when its own is used up. Nothing
/// written often is shared: a thread's claims touch its own segment's line, and the batch's
/// description is read-only while it runs, so a claim costs no cache-line transfer between
/// cores; and a thread keeps working on the same part of a buffer that is evaluated again and
/// again, which stays in its core's cache.
struct Slot {
    batch: Batch,
    reported: Reported,
    segments: Box<[Segment]>,
}

impl Slot {
    fn new(threads: usize) -> Slot {
        Slot {
            batch: Batch {
                count: AtomicUsize::new(0),
                model: AtomicUsize::new(0),
                op: AtomicU8::new(0),
                kernel: AtomicU8::new(0),
                input: AtomicPtr::new(std::ptr::null_mut()),
                output: AtomicPtr::new(std::ptr::null_mut()),
            },
            reported: Reported {
                done: AtomicUsize::new(0),
                finite: AtomicBool::new(true),
            },
            segments: (0..threads)
                .map(|_| Segment {
                    cursor: AtomicU64::new(CLOSED),
                })
                .collect(),
        }
    }

    /// Where segment `index` of a batch of `count` configurations starts (`index` = the
    /// number of segments: the end). Segments start on lane-block boundaries.
    fn segment_start(&self, index: usize, count: usize) -> usize {
        let segments = self.segments.len();
        if index >= segments {
            count
        } else {
            (count * index / segments) / SIMD_W * SIMD_W
        }
    }

    /// Closes every segment to claims, under `generation`.
    fn close(&self, generation: u64) {
        for segment in self.segments.iter() {
            segment
                .cursor
                .store((generation << 32) | CLOSED, Ordering::Release);
        }
    }
}

/// A claimed range of a published batch.
struct Claim {
    slot: usize,
    start: usize,
    len: usize,
}

struct Shared {
    models: Vec<Arc<Model>>,
    slots: Vec<Slot>,
    /// Bumped on every publication; idle workers sleep until it changes.
    publications: AtomicU64,
    /// Workers asleep (or about to be) on `published`; only then does a publication pay for
    /// the lock and the wake-up system call.
    sleepers: AtomicUsize,
    sleep_lock: Mutex<()>,
    published: Condvar,
    /// Times a worker went to sleep (a diagnostic: each costs a wake-up on the next batch).
    sleeps: AtomicU64,
    stop: AtomicBool,
}

fn encode_op(op: Op) -> u8 {
    match op {
        Op::Rnea => 0,
        Op::Gravity => 1,
    }
}

fn decode_op(v: u8) -> Op {
    if v == 0 {
        Op::Rnea
    } else {
        Op::Gravity
    }
}

impl Shared {
    /// Wakes the idle workers: something was published (or they are to stop).
    fn announce(&self) {
        // SeqCst on both counters, here and in `worker_loop`: either this thread sees the
        // sleeper, or the sleeper sees the new publication before it waits.
        self.publications.fetch_add(1, Ordering::SeqCst);
        if self.sleepers.load(Ordering::SeqCst) > 0 {
            drop(self.sleep_lock.lock().unwrap_or_else(|e| e.into_inner()));
            self.published.notify_all();
        }
    }

    /// Claims up to `limit` configurations of some running batch for thread `home`: from its
    /// own segment if anything is left there, otherwise from the next segment that has work.
    fn claim(&self, home: usize, limit: usize) -> Option<Claim> {
        for (index, slot) in self.slots.iter().enumerate() {
            let segments = slot.segments.len();
            for k in 0..segments {
                let segment = (home + k) % segments;
                if let Some(claim) = Self::claim_in(slot, index, segment, limit) {
                    return Some(claim);
                }
            }
        }
        None
    }

    fn claim_in(slot: &Slot, index: usize, segment: usize, limit: usize) -> Option<Claim> {
        let cursor_of = &slot.segments[segment].cursor;
        let mut cursor = cursor_of.load(Ordering::Acquire);
        loop {
            let next = (cursor & CLOSED) as usize;
            if cursor & CLOSED == CLOSED {
                return None;
            }
            // Read after `cursor`: the count of the same generation (see `Pool::submit`).
            let count = slot.batch.count.load(Ordering::Acquire);
            let end = slot.segment_start(segment + 1, count);
            if next >= end {
                return None;
            }
            let left = end - next;
            let len = (left / 2)
                .clamp(MIN_CLAIM, MAX_CLAIM)
                .next_multiple_of(SIMD_W)
                .min(limit)
                .min(left)
                .max(1);
            let claimed = cursor + len as u64;
            match cursor_of.compare_exchange_weak(
                cursor,
                claimed,
                Ordering::AcqRel,
                Ordering::Acquire,
            ) {
                Ok(_) => {
                    return Some(Claim {
                        slot: index,
                        start: next,
                        len,
                    })
                }
                Err(now) => cursor = now,
            }
        }
    }

    /// Evaluates a claimed range with `workspaces`; returns whether its inputs were finite.
    /// The caller reports it done.
    fn work(&self, claim: &Claim, workspaces: &mut [Workspace]) -> bool {
        let batch = &self.slots[claim.slot].batch;
        let model_index = batch.model.load(Ordering::Relaxed);
        let model = &self.models[model_index];
        let op = decode_op(batch.op.load(Ordering::Relaxed));
        let kernel = if batch.kernel.load(Ordering::Relaxed) == 0 {
            Kernel::Scalar
        } else {
            Kernel::Simd
        };
        let (n, stride) = (model.dof, input_stride(op, model.dof));
        // SAFETY: the publisher keeps both buffers alive and untouched until the whole batch
        // is reported done, which cannot happen before this range is; claimed ranges never
        // overlap, so this is the only reference to this part of the output. The output is
        // viewed as `MaybeUninit<f64>` (it may be an unwritten loan), which the kernel only
        // writes.
        let (input, output) = unsafe {
            (
                std::slice::from_raw_parts(
                    batch
                        .input
                        .load(Ordering::Relaxed)
                        .add(claim.start * stride),
                    claim.len * stride,
                ),
                std::slice::from_raw_parts_mut(
                    batch
                        .output
                        .load(Ordering::Relaxed)
                        .add(claim.start * n)
                        .cast::<MaybeUninit<f64>>(),
                    claim.len * n,
                ),
            )
        };
        workspaces[model_index].run(model, kernel, op, input, output)
    }

    /// Reports a worker's finished ranges of one batch.
    fn report(&self, done: &Done) {
        let reported = &self.slots[done.slot].reported;
        if !done.finite {
            reported.finite.store(false, Ordering::Relaxed);
        }
        // Release: the output and `finite` are visible to whoever sees `done` complete.
        reported.done.fetch_add(done.count, Ordering::AcqRel);
    }
}

/// Configurations of one batch a thread has evaluated and not yet reported.
#[derive(Debug, Clone, Copy)]
struct Done {
    slot: usize,
    count: usize,
    finite: bool,
}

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
    local: Vec<Workspace>,
    running: [Option<Running>; MAX_RUNNING],
    /// Whether the inputs the owner evaluated itself were finite, per slot, since its last
    /// submission there.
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

/// Pins the calling thread to core `index` (modulo the cores there are); false if it could not.
pub fn pin_current_thread(index: usize) -> bool {
    match core_affinity::get_core_ids() {
        Some(cores) if !cores.is_empty() => {
            core_affinity::set_for_current(cores[index % cores.len()])
        }
        _ => false,
    }
}

impl Pool {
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
                            tracing::warn!(worker = w, "could not pin the worker to a core");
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
            shared,
            local,
            running: [None; MAX_RUNNING],
            finite_here: [true; MAX_RUNNING],
            generation: 0,
            workers,
            choice,
        }
    }

    pub fn threads(&self) -> usize {
        self.workers.len() + 1
    }

    pub fn models(&self) -> &[Arc<Model>] {
        &self.shared.models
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
            KernelChoice::Auto if count >= SIMD_W => Kernel::Simd,
            KernelChoice::Auto => Kernel::Scalar,
        }
    }

    /// Whether a batch of `count` configurations is worth sharing with the workers.
    pub fn shares(&self, count: usize) -> bool {
        !self.workers.is_empty() && count >= MIN_SHARED_BATCH
    }

    /// Evaluates a wire-layout batch of model `model` into `output` (which need not be
    /// initialised: every one of its values is written), helping the workers until it is
    /// done. Returns whether every input was finite; where one was not, the output is
    /// meaningless (`dynamics::batch::find_non_finite` tells which). Panics if `output` does
    /// not hold `count · dof` values for the `count` configurations of `input`.
    pub fn evaluate(
        &mut self,
        model: usize,
        op: Op,
        input: &[f64],
        output: &mut [MaybeUninit<f64>],
    ) -> bool {
        let n = self.shared.models[model].dof;
        let stride = input_stride(op, n).max(1);
        assert!(
            input.len().is_multiple_of(stride) && output.len() == input.len() / stride * n,
            "batch lengths"
        );
        if n == 0 || input.is_empty() {
            return true;
        }
        let count = input.len() / stride;
        if !self.shares(count) {
            return self.evaluate_here(model, op, input, output);
        }
        // SAFETY: both buffers outlive the batch and are not touched by this thread outside the
        // pool until it is done: this function returns only then. Their lengths are asserted
        // above.
        let ticket = unsafe {
            self.submit(
                model,
                op,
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
                self.inputs_finite(ticket)
            }
            None => self.evaluate_here(model, op, input, output),
        }
    }

    /// Evaluates on the calling thread alone, whatever the size (for example one bite of a
    /// batch the caller interleaves with other work). Returns whether every input was finite.
    pub fn evaluate_here(
        &mut self,
        model: usize,
        op: Op,
        input: &[f64],
        output: &mut [MaybeUninit<f64>],
    ) -> bool {
        let n = self.shared.models[model].dof;
        if n == 0 || input.is_empty() {
            return true;
        }
        let kernel = self.kernel_for(input.len() / input_stride(op, n));
        self.local[model].run(&self.shared.models[model], kernel, op, input, output)
    }

    /// Whether every input of a batch was finite; meaningful once [`Pool::is_done`] returned
    /// true for the ticket, until the next [`Pool::submit`].
    pub fn inputs_finite(&self, ticket: Ticket) -> bool {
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
    /// `count · dof` writable ones (initialised or not: the pool only writes them, every one),
    /// both valid and not otherwise accessed until [`Pool::is_done`] returns true for the
    /// ticket.
    pub unsafe fn submit(
        &mut self,
        model: usize,
        op: Op,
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

fn worker_loop(shared: &Shared, home: usize, mut workspaces: Vec<Workspace>) {
    // Finished ranges of the batch this worker is on, reported when it has no more of it.
    let mut unreported: Option<Done> = None;
    loop {
        let seen = shared.publications.load(Ordering::SeqCst);
        // Idle since the last piece of work, not since waking up: a worker busy on batch after
        // batch must not fall asleep in the short gap between two of them.
        let mut idle_since = Instant::now();
        loop {
            if shared.stop.load(Ordering::Relaxed) {
                return;
            }
            let claim = shared.claim(home, usize::MAX);
            if let Some(done) = unreported {
                if claim.as_ref().is_none_or(|c| c.slot != done.slot) {
                    shared.report(&done);
                    unreported = None;
                }
            }
            if let Some(claim) = claim {
                let finite = shared.work(&claim, &mut workspaces);
                let done = unreported.get_or_insert(Done {
                    slot: claim.slot,
                    count: 0,
                    finite: true,
                });
                done.count += claim.len;
                done.finite &= finite;
                idle_since = Instant::now();
                continue;
            }
            let idle = idle_since.elapsed();
            if idle > WORKER_SPIN {
                break;
            }
            if idle > WORKER_YIELD_AFTER {
                // Still polling, but a thread that wants this core (one holding the rest of a
                // batch, where threads outnumber cores) gets it.
                std::thread::yield_now();
            } else {
                std::hint::spin_loop();
            }
        }
        let mut guard = shared.sleep_lock.lock().unwrap_or_else(|e| e.into_inner());
        shared.sleepers.fetch_add(1, Ordering::SeqCst);
        // The announcer takes the lock before notifying, so a publication after this check
        // cannot be missed by the wait below.
        if shared.publications.load(Ordering::SeqCst) == seen {
            shared.sleeps.fetch_add(1, Ordering::Relaxed);
        }
        while shared.publications.load(Ordering::SeqCst) == seen
            && !shared.stop.load(Ordering::Relaxed)
        {
            guard = shared
                .published
                .wait(guard)
                .unwrap_or_else(|e| e.into_inner());
        }
        shared.sleepers.fetch_sub(1, Ordering::SeqCst);
        drop(guard);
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

/// A pool over a single model, for in-process use and benchmarks.
#[derive(Debug)]
pub struct BatchEngine {
    pool: Pool,
}

impl BatchEngine {
    pub fn new(model: Arc<Model>, threads: usize, choice: KernelChoice) -> Self {
        BatchEngine {
            pool: Pool::new(vec![model], threads, choice),
        }
    }

    pub fn kernel_for(&self, count: usize) -> Kernel {
        self.pool.kernel_for(count)
    }

    /// See [`Pool::worker_sleeps`].
    pub fn worker_sleeps(&self) -> u64 {
        self.pool.worker_sleeps()
    }

    /// See [`Pool::evaluate`].
    pub fn evaluate(&mut self, op: Op, input: &[f64], output: &mut [f64]) -> bool {
        self.pool.evaluate(0, op, input, as_output(output))
    }
}
