//! Where a batch is evaluated, by its size: every threshold of the routing in one place.
//!
//! From smallest to largest, for a server with workers:
//! - below [`SIMD_FROM`] configurations: the scalar kernel, at once;
//! - below [`SERVICE_CHUNK`]: the lane kernels, at once, on the service thread;
//! - below [`SERVICE_SHARES_FROM`]: the service thread alone, in chunks of [`SERVICE_CHUNK`]
//!   between which it answers other requests;
//! - from [`SERVICE_SHARES_FROM`] on: shared with the pool's workers (the service thread helps
//!   in chunks of [`SERVICE_CHUNK`]).
//!
//! In process, [`crate::pool::Pool::evaluate`] shares a batch from [`POOL_SHARES_FROM`] on.

use crate::operation::Operation;
use crate::simd::W;

/// The lane kernels run from one full lane block on (`KernelChoice::Auto`).
pub const SIMD_FROM: usize = W;

/// An in-process pool shares batches of at least this many configurations with its workers.
pub const POOL_SHARES_FROM: usize = 256;

/// Configurations the service thread evaluates at a time while a large batch is in progress,
/// so that a control loop's request waits at most that long; batches from this size on are
/// not evaluated at once.
pub const SERVICE_CHUNK: usize = 256;

/// The server shares batches from this size on with the pool's workers; smaller ones of at
/// least [`SERVICE_CHUNK`] are evaluated by the service thread alone, chunk by chunk. On a small
/// machine a worker woken for a few tens of microseconds of work competes with the service
/// thread and the waiting client for the cores (measured: 1024-batch round trips 85–90 µs
/// shared, 68–70 µs on the service thread alone).
pub const SERVICE_SHARES_FROM: usize = 2048;

/// How many times a configuration of `op` costs more than one of inverse dynamics on the lane
/// kernels, rounded up (Panda, one core, `torqued bench --op … --batch 4096 --threads 1`: RNEA
/// 37 ns, mass matrix 70 ns, forward dynamics 108 ns per configuration; forward dynamics kept
/// at 4, measured at 120 ns before the lane permutations got faster): the service thread's
/// chunks and sharing threshold shrink by it, so that a control loop's request waits no longer
/// behind a large batch of them.
pub fn cost_scale(op: Operation) -> usize {
    match op {
        Operation::InverseDynamics | Operation::Gravity | Operation::NonlinearEffects => 1,
        Operation::MassMatrix => 2,
        Operation::ForwardDynamics => 4,
    }
}

/// [`SERVICE_CHUNK`] for `op`.
pub fn service_bite(op: Operation) -> usize {
    SERVICE_CHUNK / cost_scale(op)
}

/// [`SERVICE_SHARES_FROM`] for `op`.
pub fn service_shares_from(op: Operation) -> usize {
    SERVICE_SHARES_FROM / cost_scale(op)
}
