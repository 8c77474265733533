//! Deterministic pseudo-random inputs for benchmarks and tests: the same seed gives the same
//! batch on every machine (xoshiro256++, a fixed, published generator).

use rand::{Rng, SeedableRng};
use rand_xoshiro::Xoshiro256PlusPlus;

use crate::model::Model;
use crate::operation::Operation;

/// A wire-layout batch: q within the joint limits (±π rad without), q̇ in ±2, q̈ in ±5.
pub fn random_wire_batch(model: &Model, op: Operation, count: usize, seed: u64) -> Vec<f64> {
    let limits: Vec<(f64, f64)> = model
        .joints()
        .iter()
        .map(|joint| {
            joint
                .limits
                .map(|l| (l.lower, l.upper))
                .unwrap_or((-std::f64::consts::PI, std::f64::consts::PI))
        })
        .collect();
    random_batch_within(&limits, op, count, seed)
}

/// [`random_wire_batch`] from joint ranges alone (q within `limits[j]`).
pub fn random_batch_within(
    limits: &[(f64, f64)],
    op: Operation,
    count: usize,
    seed: u64,
) -> Vec<f64> {
    let n = limits.len();
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed);
    let mut out = Vec::with_capacity(count * op.input_stride(n));
    for _ in 0..count {
        for &(lo, hi) in limits {
            out.push(if lo < hi {
                rng.random_range(lo..hi)
            } else {
                lo
            });
        }
        for field in &op.input_fields()[1..] {
            let bound = match *field {
                "qd" => 2.0,
                "qdd" => 5.0,
                _ => 20.0, // tau
            };
            for _ in 0..n {
                out.push(rng.random_range(-bound..bound));
            }
        }
    }
    out
}
