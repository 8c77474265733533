//! A published batch and the claim protocol on it: one contiguous segment per thread, each
//! with its own claim cursor, so that a claim touches no cache line another core writes.

use std::sync::atomic::{AtomicBool, AtomicPtr, AtomicU64, AtomicU8, AtomicUsize, Ordering};

use crossbeam_utils::CachePadded;

use crate::loads::Loads;
use crate::model::Model;
use crate::simd::W as SIMD_W;

/// `next` value of a segment that takes no claims (also the largest batch a slot accepts + 1).
pub(crate) const CLOSED: u64 = u32::MAX as u64;
/// A claim takes half of what is left of a segment, within these bounds: large claims while
/// much is left (few claims), small ones at the end (threads finish together).
pub(crate) const MIN_CLAIM: usize = 32;
pub(crate) const MAX_CLAIM: usize = 512;

/// The claim cursor of one thread's share of a batch, alone in its cache line(s).
/// It packs (generation << 32 | next configuration to claim).
pub(crate) struct Segment {
    pub(crate) cursor: AtomicU64,
}

/// What a batch is: written by its owner before the batch opens, only read while it runs.
pub(crate) struct Batch {
    pub(crate) count: AtomicUsize,
    pub(crate) model: AtomicUsize,
    /// The model's current version (the owner keeps it alive while the batch runs).
    pub(crate) model_ptr: AtomicPtr<Model>,
    /// The request's loads; null for none.
    pub(crate) loads: AtomicPtr<Loads>,
    pub(crate) op: AtomicU8,
    pub(crate) kernel: AtomicU8,
    pub(crate) input: AtomicPtr<f64>,
    pub(crate) output: AtomicPtr<f64>,
}

/// What the workers report of a batch, once each when they have no more of it to do.
pub(crate) struct Reported {
    pub(crate) done: AtomicUsize,
    /// Cleared by a worker whose ranges had a non-finite input or result.
    pub(crate) finite: AtomicBool,
}

/// One published batch, cut into one contiguous segment per thread. Each thread claims from
/// its own segment first and takes from the others' only when its own is used up. Nothing
/// written often is shared: a thread's claims touch its own segment's line, and the batch's
/// description is read-only while it runs, so a claim costs no cache-line transfer between
/// cores; and a thread keeps working on the same part of a buffer that is evaluated again and
/// again, which stays in its core's cache.
pub(crate) struct Slot {
    /// Each part in cache lines of its own (`CachePadded`: 128 bytes on x86-64, where the
    /// adjacent-line prefetcher pairs lines).
    pub(crate) batch: CachePadded<Batch>,
    pub(crate) reported: CachePadded<Reported>,
    pub(crate) segments: Box<[CachePadded<Segment>]>,
}

impl Slot {
    pub(crate) fn new(threads: usize) -> Slot {
        Slot {
            batch: CachePadded::new(Batch {
                count: AtomicUsize::new(0),
                model: AtomicUsize::new(0),
                model_ptr: AtomicPtr::new(std::ptr::null_mut()),
                loads: AtomicPtr::new(std::ptr::null_mut()),
                op: AtomicU8::new(0),
                kernel: AtomicU8::new(0),
                input: AtomicPtr::new(std::ptr::null_mut()),
                output: AtomicPtr::new(std::ptr::null_mut()),
            }),
            reported: CachePadded::new(Reported {
                done: AtomicUsize::new(0),
                finite: AtomicBool::new(true),
            }),
            segments: (0..threads)
                .map(|_| {
                    CachePadded::new(Segment {
                        cursor: AtomicU64::new(CLOSED),
                    })
                })
                .collect(),
        }
    }

    /// Where segment `index` of a batch of `count` configurations starts (`index` = the
    /// number of segments: the end). Segments start on lane-block boundaries.
    pub(crate) fn segment_start(&self, index: usize, count: usize) -> usize {
        let segments = self.segments.len();
        if index >= segments {
            count
        } else {
            (count * index / segments) / SIMD_W * SIMD_W
        }
    }

    /// Closes every segment to claims, under `generation`.
    pub(crate) fn close(&self, generation: u64) {
        for segment in self.segments.iter() {
            segment
                .cursor
                .store((generation << 32) | CLOSED, Ordering::Release);
        }
    }
}

/// A claimed range of a published batch.
pub(crate) struct Claim {
    pub(crate) slot: usize,
    pub(crate) start: usize,
    pub(crate) len: usize,
}
