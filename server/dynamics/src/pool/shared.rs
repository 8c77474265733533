//! What the pool's threads share: the models, the batch slots, and the state idle workers
//! sleep on; claiming a range of a running batch, evaluating it and reporting it done.

use std::mem::MaybeUninit;
use std::sync::atomic::{AtomicBool, AtomicU64, AtomicUsize, Ordering};
use std::sync::{Arc, Condvar, Mutex};

use super::kernel::{Kernel, Workspace};
use super::slot::{Claim, Slot, CLOSED, MAX_CLAIM, MIN_CLAIM};
use crate::loads::NO_LOADS;
use crate::model::Model;
use crate::operation::Operation;
use crate::simd::W as SIMD_W;

pub(crate) struct Shared {
    /// The models as the pool was made (for sizing workspaces; batches carry the current ones).
    pub(crate) models: Vec<Arc<Model>>,
    pub(crate) slots: Vec<Slot>,
    /// Bumped on every publication; idle workers sleep until it changes.
    pub(crate) publications: AtomicU64,
    /// Workers asleep (or about to be) on `published`; only then does a publication pay for
    /// the lock and the wake-up system call.
    pub(crate) sleepers: AtomicUsize,
    pub(crate) sleep_lock: Mutex<()>,
    pub(crate) published: Condvar,
    /// Times a worker went to sleep (a diagnostic: each costs a wake-up on the next batch).
    pub(crate) sleeps: AtomicU64,
    pub(crate) stop: AtomicBool,
}

pub(crate) fn encode_op(op: Operation) -> u8 {
    Operation::ALL
        .iter()
        .position(|&o| o == op)
        .expect("every operation is in Operation::ALL") as u8
}

fn decode_op(v: u8) -> Operation {
    Operation::ALL[v as usize]
}

impl Shared {
    /// Wakes the idle workers: something was published (or they are to stop).
    pub(crate) fn announce(&self) {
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
    pub(crate) fn claim(&self, home: usize, limit: usize) -> Option<Claim> {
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
    pub(crate) fn work(&self, claim: &Claim, workspaces: &mut [Workspace]) -> bool {
        let batch = &self.slots[claim.slot].batch;
        let model_index = batch.model.load(Ordering::Relaxed);
        let loads = batch.loads.load(Ordering::Relaxed);
        // SAFETY: the owner stored pointers to a model and (if not null) loads that it keeps
        // alive and unchanged until the whole batch is reported done (`Pool::submit`'s
        // contract; a model is replaced only while no batch runs), which cannot happen before
        // this range is.
        let (model, loads) = unsafe {
            (
                &*batch.model_ptr.load(Ordering::Relaxed),
                loads.as_ref().unwrap_or(&NO_LOADS),
            )
        };
        let op = decode_op(batch.op.load(Ordering::Relaxed));
        let kernel = if batch.kernel.load(Ordering::Relaxed) == 0 {
            Kernel::Scalar
        } else {
            Kernel::Simd
        };
        let (stride, out_stride) = (model.input_stride(op), op.output_stride(model.dof()));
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
                        .add(claim.start * out_stride)
                        .cast::<MaybeUninit<f64>>(),
                    claim.len * out_stride,
                ),
            )
        };
        workspaces[model_index].run(model, kernel, op, loads, input, output)
    }

    /// Reports a worker's finished ranges of one batch.
    pub(crate) fn report(&self, done: &Done) {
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
pub(crate) struct Done {
    pub(crate) slot: usize,
    pub(crate) count: usize,
    pub(crate) finite: bool,
}
