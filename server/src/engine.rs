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
use crate::dynamics::batch::{all_finite, evaluate_scalar, input_stride};
use crate::dynamics::Data;
use crate::model::Model;
use crate::simd::{detected_isa, evaluate_simd, Isa, SimdData, W as SIMD_W};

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

    /// Evaluates; returns whether every input was finite (otherwise the output is meaningless).
    fn run(
        &mut self,
        model: &Model,
        kernel: Kernel,
        op: Op,
        input: &[f64],
        output: &mut [f64],
    ) -> bool {
        match kernel {
            Kernel::Scalar => {
                evaluate_scalar(model, &mut self.data, op, input, output);
                all_finite(input)
            }
            Kernel::Simd => evaluate_simd(model, &mut self.lanes, op, input, output),
        }
    }
}

/// Batches that can run at once.
pub const MAX_RUNNING: usize = 8;
/// Batches below this size run on the calling thread alone.
const MIN_SHARED_BATCH: usize = 256;
/// `next` value of a slot that takes no claims (also the largest batch a slot accepts + 1).
const CLOSED: u64 = u32::MAX as u64;
/// How long an idle worker polls before it sleeps.
const WORKER_SPIN: Duration = Duration::from_micros(50);

/// One published batch. `cursor` packs (generation << 32 | next configuration to claim).
struct Slot {
    cursor: AtomicU64,
    count: AtomicUsize,
    chunk: AtomicUsize,
    done: AtomicUsize,
    /// Cleared by a thread whose range had a non-finite input.
    finite: AtomicBool,
    model: AtomicUsize,
    op: AtomicU8,
    kernel: AtomicU8,
    input: AtomicPtr<f64>,
    output: AtomicPtr<f64>,
}

impl Slot {
    fn new() -> Slot {
        Slot {
            cursor: AtomicU64::new(CLOSED),
            count: AtomicUsize::new(0),
            chunk: AtomicUsize::new(0),
            done: AtomicUsize::new(0),
            finite: AtomicBool::new(true),
            model: AtomicUsize::new(0),
            op: AtomicU8::new(0),
            kernel: AtomicU8::new(0),
            input: AtomicPtr::new(std::ptr::null_mut()),
            output: AtomicPtr::new(std::ptr::null_mut()),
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

    /// Claims up to `limit` configurations of some running batch.
    fn claim(&self, limit: usize) -> Option<Claim> {
        for (index, slot) in self.slots.iter().enumerate() {
            let mut cursor = slot.cursor.load(Ordering::Acquire);
            loop {
                let next = (cursor & CLOSED) as usize;
                // Read after `cursor`: the count of the same generation (see `Pool::publish`).
                let count = slot.count.load(Ordering::Acquire);
                if cursor & CLOSED == CLOSED || next >= count {
                    break;
                }
                let len = slot
                    .chunk
                    .load(Ordering::Relaxed)
                    .min(limit)
                    .min(count - next)
                    .max(1);
                let claimed = cursor + len as u64;
                match slot.cursor.compare_exchange_weak(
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
        None
    }

    /// Evaluates a claimed range with `workspaces` and reports it done.
    fn work(&self, claim: &Claim, workspaces: &mut [Workspace]) {
        let slot = &self.slots[claim.slot];
        let model_index = slot.model.load(Ordering::Relaxed);
        let model = &self.models[model_index];
        let op = decode_op(slot.op.load(Ordering::Relaxed));
        let kernel = if slot.kernel.load(Ordering::Relaxed) == 0 {
            Kernel::Scalar
        } else {
            Kernel::Simd
        };
        let (n, stride) = (model.dof, input_stride(op, model.dof));
        // SAFETY: the publisher keeps both buffers alive and untouched until `done` reaches
        // `count`, which cannot happen before this range is reported below; claimed ranges
        // never overlap, so this is the only reference to this part of the output.
        let (input, output) = unsafe {
            (
                std::slice::from_raw_parts(
                    slot.input.load(Ordering::Relaxed).add(claim.start * stride),
                    claim.len * stride,
                ),
                std::slice::from_raw_parts_mut(
                    slot.output.load(Ordering::Relaxed).add(claim.start * n),
                    claim.len * n,
                ),
            )
        };
        if !workspaces[model_index].run(model, kernel, op, input, output) {
            slot.finite.store(false, Ordering::Relaxed);
        }
        // Release: the output and `finite` are visible to whoever sees `done` complete.
        slot.done.fetch_add(claim.len, Ordering::AcqRel);
    }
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
    running: [bool; MAX_RUNNING],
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
            slots: (0..MAX_RUNNING).map(|_| Slot::new()).collect(),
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
                        worker_loop(&shared, workspaces)
                    })
                    .expect("spawn worker thread")
            })
            .collect();
        started.wait();
        let local = shared.models.iter().map(|m| Workspace::new(m)).collect();
        Pool {
            shared,
            local,
            running: [false; MAX_RUNNING],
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

    /// Evaluates a wire-layout batch of model `model` (lengths checked) into `output`, helping
    /// the workers until it is done. Returns whether every input was finite; where one was
    /// not, the output is meaningless (`dynamics::batch::find_non_finite` tells which).
    pub fn evaluate(&mut self, model: usize, op: Op, input: &[f64], output: &mut [f64]) -> bool {
        let n = self.shared.models[model].dof;
        if n == 0 || input.is_empty() {
            return true;
        }
        let count = input.len() / input_stride(op, n);
        if !self.shares(count) {
            return self.evaluate_here(model, op, input, output);
        }
        // SAFETY: both buffers outlive the batch: this function returns only once it is done.
        let ticket = unsafe { self.submit(model, op, input.as_ptr(), count, output.as_mut_ptr()) };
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
        output: &mut [f64],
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
        self.shared.slots[ticket.slot]
            .finite
            .load(Ordering::Acquire)
    }

    /// Publishes a batch for the workers and returns at once; `None` when `MAX_RUNNING`
    /// batches are already running.
    ///
    /// # Safety
    /// `input` must point to `count · stride` readable values and `output` to `count · dof`
    /// writable ones, both valid and not otherwise accessed until [`Pool::is_done`] returns true
    /// for the ticket.
    pub unsafe fn submit(
        &mut self,
        model: usize,
        op: Op,
        input: *const f64,
        count: usize,
        output: *mut f64,
    ) -> Option<Ticket> {
        let index = self.running.iter().position(|r| !r)?;
        if count as u64 >= CLOSED {
            return None;
        }
        let threads = self.threads();
        // Small claims, so that threads slowed by the host still finish together.
        let chunk = (count / (16 * threads))
            .clamp(64, 1024)
            .next_multiple_of(SIMD_W);
        let kernel = self.kernel_for(count);
        let slot = &self.shared.slots[index];
        self.generation += 1;
        // Closed first, so that no claim can race with the fields of the new batch.
        slot.cursor
            .store((self.generation << 32) | CLOSED, Ordering::Release);
        slot.count.store(count, Ordering::Relaxed);
        slot.chunk.store(chunk, Ordering::Relaxed);
        slot.done.store(0, Ordering::Relaxed);
        slot.finite.store(true, Ordering::Relaxed);
        slot.model.store(model, Ordering::Relaxed);
        slot.op.store(encode_op(op), Ordering::Relaxed);
        slot.kernel
            .store(u8::from(kernel == Kernel::Simd), Ordering::Relaxed);
        slot.input.store(input as *mut f64, Ordering::Relaxed);
        slot.output.store(output, Ordering::Relaxed);
        slot.cursor.store(self.generation << 32, Ordering::Release);
        self.running[index] = true;
        self.shared.announce();
        Some(Ticket { slot: index })
    }

    /// Whether the batch is complete (its output fully written); frees its slot when it is.
    pub fn is_done(&mut self, ticket: Ticket) -> bool {
        let slot = &self.shared.slots[ticket.slot];
        if !self.running[ticket.slot] {
            return true;
        }
        if slot.done.load(Ordering::Acquire) < slot.count.load(Ordering::Relaxed) {
            return false;
        }
        slot.cursor
            .store((self.generation << 32) | CLOSED, Ordering::Release);
        self.running[ticket.slot] = false;
        true
    }

    /// Whether any submitted batch is still running.
    pub fn busy(&self) -> bool {
        self.running.iter().any(|r| *r)
    }

    /// Works on running batches, at most `limit` configurations at a time; returns whether
    /// there was anything to do.
    pub fn help(&mut self, limit: usize) -> bool {
        match self.shared.claim(limit) {
            Some(claim) => {
                self.shared.work(&claim, &mut self.local);
                true
            }
            None => false,
        }
    }
}

fn worker_loop(shared: &Shared, mut workspaces: Vec<Workspace>) {
    loop {
        let seen = shared.publications.load(Ordering::SeqCst);
        // Idle since the last piece of work, not since waking up: a worker busy on batch after
        // batch must not fall asleep in the short gap between two of them.
        let mut idle_since = Instant::now();
        loop {
            if shared.stop.load(Ordering::Relaxed) {
                return;
            }
            if let Some(claim) = shared.claim(usize::MAX) {
                shared.work(&claim, &mut workspaces);
                idle_since = Instant::now();
                continue;
            }
            if idle_since.elapsed() > WORKER_SPIN {
                break;
            }
            std::hint::spin_loop();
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
            while self.running[index] && !self.is_done(Ticket { slot: index }) {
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
        self.pool.evaluate(0, op, input, output)
    }
}
