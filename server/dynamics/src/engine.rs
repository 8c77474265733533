//! [`BatchEngine`]: the pool over one model, for in-process callers and benchmarks.

use std::sync::Arc;

use crate::model::Model;
use crate::operation::Operation;
use crate::output::as_output;
use crate::pool::{Kernel, KernelChoice, Pool};

/// A pool over a single model, for in-process use and benchmarks.
#[derive(Debug)]
pub struct BatchEngine {
    pool: Pool,
}

impl BatchEngine {
    /// An engine on `threads` threads (the caller's included).
    pub fn new(model: Arc<Model>, threads: usize, choice: KernelChoice) -> Self {
        BatchEngine {
            pool: Pool::new(vec![model], threads, choice),
        }
    }

    /// The kernel a batch of `count` configurations runs on.
    pub fn kernel_for(&self, count: usize) -> Kernel {
        self.pool.kernel_for(count)
    }

    /// See [`Pool::worker_sleeps`].
    pub fn worker_sleeps(&self) -> u64 {
        self.pool.worker_sleeps()
    }

    /// See [`Pool::evaluate`].
    pub fn evaluate(&mut self, op: Operation, input: &[f64], output: &mut [f64]) -> bool {
        self.pool.evaluate(0, op, input, as_output(output))
    }

    /// See [`Pool::evaluate_loaded`].
    pub fn evaluate_loaded(
        &mut self,
        op: Operation,
        loads: &crate::loads::Loads,
        input: &[f64],
        output: &mut [f64],
    ) -> bool {
        self.pool
            .evaluate_loaded(0, op, loads, input, as_output(output))
    }
}
