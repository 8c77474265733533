//! Deterministic pseudo-random inputs for benchmarks and tests: the same seed gives the same
//! batch on every machine (xoshiro256++, a fixed, published generator).

use rand::{Rng, SeedableRng};
use rand_xoshiro::Xoshiro256PlusPlus;

use crate::model::{Model, RootJoint};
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
    random_batch(&limits, model.root_joint(), op, count, seed)
}

/// [`random_wire_batch`] from joint ranges alone (q within `limits[j]`).
pub fn random_batch_within(
    limits: &[(f64, f64)],
    op: Operation,
    count: usize,
    seed: u64,
) -> Vec<f64> {
    random_batch(limits, RootJoint::Fixed, op, count, seed)
}

/// [`random_batch_within`] for a model with `root_joint`: a free-flyer's base at a position
/// within ±1 m and a uniformly random orientation (a normalised Gaussian quaternion), its
/// velocity and acceleration as the joints'.
pub fn random_batch(
    limits: &[(f64, f64)],
    root_joint: RootJoint,
    op: Operation,
    count: usize,
    seed: u64,
) -> Vec<f64> {
    let n = limits.len() + root_joint.velocity_len();
    let nq = limits.len() + root_joint.configuration_len();
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed);
    let mut out = Vec::with_capacity(count * op.input_stride(nq, n));
    for _ in 0..count {
        if root_joint == RootJoint::FreeFlyer {
            for _ in 0..3 {
                out.push(rng.random_range(-1.0..1.0));
            }
            let quaternion: [f64; 4] = std::array::from_fn(|_| {
                // Box–Muller: a Gaussian from two uniforms.
                let (u, v): (f64, f64) = (rng.random_range(1e-12..1.0), rng.random::<f64>());
                (-2.0 * u.ln()).sqrt() * (std::f64::consts::TAU * v).cos()
            });
            let norm = quaternion.iter().map(|c| c * c).sum::<f64>().sqrt();
            out.extend(quaternion.iter().map(|c| c / norm));
        }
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
