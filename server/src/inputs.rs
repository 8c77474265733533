//! Deterministic pseudo-random inputs for benchmarks and tests (no external RNG needed).

use crate::batch_json::Op;
use crate::dynamics::batch::input_stride;
use crate::model::Model;

/// splitmix64: a small, well-mixed deterministic generator.
#[derive(Debug, Clone)]
pub struct SplitMix(u64);

impl SplitMix {
    pub fn new(seed: u64) -> Self {
        SplitMix(seed)
    }

    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// Uniform in [lo, hi).
    pub fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        let unit = (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64;
        lo + (hi - lo) * unit
    }
}

/// A wire-layout batch: q within the joint limits (±π without), q̇ in ±2, q̈ in ±5.
pub fn random_wire_batch(model: &Model, op: Op, count: usize, seed: u64) -> Vec<f64> {
    let n = model.dof;
    let mut rng = SplitMix::new(seed);
    let mut out = Vec::with_capacity(count * input_stride(op, n));
    for _ in 0..count {
        for joint in &model.joints {
            let (lo, hi) = joint
                .limits
                .map(|l| (l.lower, l.upper))
                .unwrap_or((-std::f64::consts::PI, std::f64::consts::PI));
            out.push(rng.uniform(lo, hi));
        }
        if op == Op::Rnea {
            for _ in 0..n {
                out.push(rng.uniform(-2.0, 2.0));
            }
            for _ in 0..n {
                out.push(rng.uniform(-5.0, 5.0));
            }
        }
    }
    out
}
