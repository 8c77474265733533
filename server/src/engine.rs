//! Batch evaluation: picks the kernel and splits a batch over a persistent worker pool. The
//! calling thread works on the first chunk itself, so one thread means no hand-off at all.
//! Each worker owns its workspaces; the pool never spawns a thread or allocates per batch.

use std::sync::{Arc, Condvar, Mutex};
use std::thread::JoinHandle;

use crate::batch_json::Op;
use crate::dynamics::batch::{evaluate_scalar, input_stride};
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

    fn run(&mut self, model: &Model, kernel: Kernel, op: Op, input: &[f64], output: &mut [f64]) {
        match kernel {
            Kernel::Scalar => evaluate_scalar(model, &mut self.data, op, input, output),
            Kernel::Simd => evaluate_simd(model, &mut self.lanes, op, input, output),
        }
    }
}

/// A chunk of a batch handed to a worker. The slices are raw because they borrow the caller's
/// buffers across threads; `evaluate` waits for every chunk before it returns.
struct Job {
    model: usize,
    kernel: Kernel,
    op: Op,
    input: *const f64,
    input_len: usize,
    output: *mut f64,
    output_len: usize,
}

// SAFETY: a Job's pointers are only dereferenced while `Pool::evaluate` blocks on the job's
// completion, so the borrowed buffers outlive every access, and chunks never overlap.
unsafe impl Send for Job {}

enum Message {
    Run(Job),
    Stop,
}

/// One worker's mailbox. Mutex and Condvar (futex-based) never touch the heap.
#[derive(Default)]
struct Mailbox {
    message: Mutex<Option<Message>>,
    ready: Condvar,
}

/// Counts chunks still running.
#[derive(Default)]
struct Completion {
    remaining: Mutex<usize>,
    finished: Condvar,
}

impl Completion {
    fn finish_one(&self) {
        let mut remaining = self.remaining.lock().unwrap_or_else(|e| e.into_inner());
        *remaining -= 1;
        if *remaining == 0 {
            self.finished.notify_all();
        }
    }

    fn wait_all(&self) {
        let mut remaining = self.remaining.lock().unwrap_or_else(|e| e.into_inner());
        while *remaining > 0 {
            remaining = self
                .finished
                .wait(remaining)
                .unwrap_or_else(|e| e.into_inner());
        }
    }
}

struct WorkerHandle {
    mailbox: Arc<Mailbox>,
    thread: Option<JoinHandle<()>>,
}

/// Evaluates batches for a fixed set of models on `threads` threads (the caller included).
pub struct Pool {
    models: Vec<Arc<Model>>,
    local: Vec<Workspace>,
    workers: Vec<WorkerHandle>,
    completion: Arc<Completion>,
    choice: KernelChoice,
}

impl std::fmt::Debug for Pool {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Pool")
            .field("models", &self.models.len())
            .field("threads", &(self.workers.len() + 1))
            .finish()
    }
}

/// Below this many configurations per thread a batch is not split.
const MIN_CONFIGS_PER_THREAD: usize = 64;

impl Pool {
    pub fn new(models: Vec<Arc<Model>>, threads: usize, choice: KernelChoice) -> Pool {
        let completion = Arc::new(Completion::default());
        // Workers are up (their start-up allocations done) before `new` returns.
        let started = Arc::new(std::sync::Barrier::new(threads.max(1)));
        let workers = (1..threads.max(1))
            .map(|w| {
                let mailbox = Arc::new(Mailbox::default());
                let workspaces: Vec<Workspace> = models.iter().map(|m| Workspace::new(m)).collect();
                let (models, inbox, completion, started) = (
                    models.clone(),
                    mailbox.clone(),
                    completion.clone(),
                    started.clone(),
                );
                let thread = std::thread::Builder::new()
                    .name(format!("torqued-worker-{w}"))
                    .spawn(move || {
                        started.wait();
                        worker_loop(models, workspaces, &inbox, &completion)
                    })
                    .expect("spawn worker thread");
                WorkerHandle {
                    mailbox,
                    thread: Some(thread),
                }
            })
            .collect();
        started.wait();
        let local = models.iter().map(|m| Workspace::new(m)).collect();
        Pool {
            models,
            local,
            workers,
            completion,
            choice,
        }
    }

    pub fn threads(&self) -> usize {
        self.workers.len() + 1
    }

    pub fn models(&self) -> &[Arc<Model>] {
        &self.models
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

    /// Evaluates a checked wire-layout batch of model `model` into `output`.
    pub fn evaluate(&mut self, model: usize, op: Op, input: &[f64], output: &mut [f64]) {
        let n = self.models[model].dof;
        if n == 0 {
            return;
        }
        let stride = input_stride(op, n);
        let count = input.len() / stride;
        let kernel = self.kernel_for(count);
        let threads = self.threads().min(count / MIN_CONFIGS_PER_THREAD).max(1);
        // Chunks are whole lane blocks, so only the last chunk has a partial block.
        let per_thread = count.div_ceil(threads).next_multiple_of(SIMD_W);
        let chunks = count.div_ceil(per_thread);
        *self
            .completion
            .remaining
            .lock()
            .unwrap_or_else(|e| e.into_inner()) = chunks - 1;
        for (w, worker) in self.workers.iter().enumerate().take(threads - 1) {
            let start = (w + 1) * per_thread;
            let end = ((w + 2) * per_thread).min(count);
            if start >= end {
                break;
            }
            let (inp, out) = (
                &input[start * stride..end * stride],
                &mut output[start * n..end * n],
            );
            let job = Job {
                model,
                kernel,
                op,
                input: inp.as_ptr(),
                input_len: inp.len(),
                output: out.as_mut_ptr(),
                output_len: out.len(),
            };
            worker.mailbox.post(Message::Run(job));
        }
        let first = per_thread.min(count);
        self.local[model].run(
            &self.models[model],
            kernel,
            op,
            &input[..first * stride],
            &mut output[..first * n],
        );
        self.completion.wait_all();
    }
}

impl Mailbox {
    fn post(&self, message: Message) {
        *self.message.lock().unwrap_or_else(|e| e.into_inner()) = Some(message);
        self.ready.notify_one();
    }

    fn take(&self) -> Message {
        let mut slot = self.message.lock().unwrap_or_else(|e| e.into_inner());
        loop {
            if let Some(message) = slot.take() {
                return message;
            }
            slot = self.ready.wait(slot).unwrap_or_else(|e| e.into_inner());
        }
    }
}

fn worker_loop(
    models: Vec<Arc<Model>>,
    mut workspaces: Vec<Workspace>,
    inbox: &Mailbox,
    completion: &Completion,
) {
    while let Message::Run(job) = inbox.take() {
        // SAFETY: see `Job`: the caller keeps both buffers alive and unaliased until every
        // chunk has called `finish_one`.
        let (input, output) = unsafe {
            (
                std::slice::from_raw_parts(job.input, job.input_len),
                std::slice::from_raw_parts_mut(job.output, job.output_len),
            )
        };
        workspaces[job.model].run(&models[job.model], job.kernel, job.op, input, output);
        completion.finish_one();
    }
}

impl Drop for Pool {
    fn drop(&mut self) {
        for worker in &self.workers {
            worker.mailbox.post(Message::Stop);
        }
        for worker in &mut self.workers {
            if let Some(thread) = worker.thread.take() {
                let _ = thread.join();
            }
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

    pub fn evaluate(&mut self, op: Op, input: &[f64], output: &mut [f64]) {
        self.pool.evaluate(0, op, input, output)
    }
}
