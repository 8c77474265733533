//! Lane-per-configuration kernels: blocks of `W` configurations run through the recursion at
//! once. The instruction set is picked at run time (AVX-512, AVX2+FMA, or portable code), so a
//! binary built on one x86-64 machine runs correctly on another.

pub mod data;
mod gravity;
pub mod lanes;
mod rnea;
pub mod sincos;

use multiversion::multiversion;

pub use data::SimdData;
pub use lanes::W;

use crate::batch_json::Op;
use crate::dynamics::batch::input_stride;
use crate::model::Model;

/// The vector extension the lane kernels run on here.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Isa {
    Avx512,
    Avx2,
    Portable,
}

impl Isa {
    pub fn name(self) -> &'static str {
        match self {
            Isa::Avx512 => "avx512",
            Isa::Avx2 => "avx2",
            Isa::Portable => "portable",
        }
    }
}

/// What this processor offers (the same test multiversion's dispatch makes).
pub fn detected_isa() -> Isa {
    #[cfg(target_arch = "x86_64")]
    {
        if std::arch::is_x86_feature_detected!("avx512f")
            && std::arch::is_x86_feature_detected!("avx512vl")
            && std::arch::is_x86_feature_detected!("avx512dq")
            && std::arch::is_x86_feature_detected!("fma")
        {
            return Isa::Avx512;
        }
        if std::arch::is_x86_feature_detected!("avx2") && std::arch::is_x86_feature_detected!("fma")
        {
            return Isa::Avx2;
        }
    }
    Isa::Portable
}

/// Evaluates a checked wire-layout batch (see `dynamics::batch`) block by block. A last block
/// with fewer than `W` configurations repeats its last configuration in the spare lanes and
/// writes back only the real ones.
pub fn evaluate_simd(
    model: &Model,
    data: &mut SimdData,
    op: Op,
    input: &[f64],
    output: &mut [f64],
) {
    if model.dof == 0 || input.is_empty() {
        return;
    }
    assert!(data.fits(model), "SimdData made for another model");
    run_blocks(model, data, op, input, output);
}

#[multiversion(targets("x86_64+avx512f+avx512vl+avx512dq+fma+avx2+avx", "x86_64+avx2+fma+avx",))]
fn run_blocks(model: &Model, data: &mut SimdData, op: Op, input: &[f64], output: &mut [f64]) {
    let n = model.dof;
    let stride = input_stride(op, n);
    let count = input.len() / stride;
    let mut base = 0;
    while base < count {
        let valid = (count - base).min(W);
        // Wire layout → lanes.
        for l in 0..W {
            let config = &input[(base + l.min(valid - 1)) * stride..][..stride];
            for j in 0..n {
                data.q[j].0[l] = config[j];
            }
            if op == Op::Rnea {
                for j in 0..n {
                    data.qd[j].0[l] = config[n + j];
                    data.qdd[j].0[l] = config[2 * n + j];
                }
            }
        }
        match op {
            Op::Rnea => rnea::rnea_block(model, data),
            Op::Gravity => gravity::gravity_block(model, data),
        }
        // Lanes → wire layout.
        for l in 0..valid {
            let tau = &mut output[(base + l) * n..][..n];
            for j in 0..n {
                tau[j] = data.tau[j].0[l];
            }
        }
        base += W;
    }
}
