//! Lane-per-configuration kernels: blocks of `W` configurations run through the recursion at
//! once. The block loop is compiled three times — for AVX-512, for AVX2+FMA and as portable
//! code — and the variant is picked at run time from what the processor reports, so a binary
//! built on one x86-64 machine runs correctly on another.

pub(crate) mod chain_mass_matrix_avx2_blocks;
pub(crate) mod chain_mass_matrix_joints_in_lanes;
pub mod data;
mod forward;
mod instruction_set;
mod lanes;
mod transpose;
mod transpose_avx2;

use crate::algorithm::kinematics::{self, KinematicsQuery};
use crate::algorithm::{gravity, rnea};
pub use data::SimdData;
#[cfg(target_arch = "x86_64")]
use instruction_set::{Avx2, Avx512};
use instruction_set::{InstructionSet, Portable};
pub use lanes::Lanes;
pub use lanes::W;

use std::mem::MaybeUninit;

use crate::loads::Loads;
use crate::model::Model;
use crate::operation::Operation;
use crate::output::as_output;

/// The vector extension the lane kernels run on here.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Isa {
    /// AVX-512 (F, VL, DQ) with FMA and AVX2: one register per lane block.
    Avx512,
    /// AVX2 with FMA.
    Avx2,
    /// Portable code (what the compiler makes of it).
    Portable,
}

impl Isa {
    /// `avx512`, `avx2` or `portable`.
    pub fn name(self) -> &'static str {
        match self {
            Isa::Avx512 => "avx512",
            Isa::Avx2 => "avx2",
            Isa::Portable => "portable",
        }
    }
}

impl Isa {
    /// Whether this processor can run code built for `self`.
    pub fn supported(self) -> bool {
        match self {
            Isa::Portable => true,
            Isa::Avx2 => matches!(detected_isa(), Isa::Avx2 | Isa::Avx512),
            Isa::Avx512 => detected_isa() == Isa::Avx512,
        }
    }
}

/// The widest instruction set this processor offers.
pub fn detected_isa() -> Isa {
    #[cfg(target_arch = "x86_64")]
    {
        // The AVX-512 variants are compiled with AVX2 too, and `Isa::Avx2.supported()` holds
        // wherever AVX-512 does: both ask for it here.
        if std::arch::is_x86_feature_detected!("avx512f")
            && std::arch::is_x86_feature_detected!("avx2")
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

/// Evaluates a wire-layout batch (see `dynamics::batch`) block by block, with the widest
/// instruction set this processor has. A last block with fewer than `W` configurations
/// repeats its last configuration in the spare lanes and writes back only the real ones.
///
/// Returns whether every input and every result was finite. The test rides on the
/// transposition and the stores, while the values are in registers anyway, instead of a
/// separate pass over the batch (which for a batch just written by another core costs as much
/// as the memory traffic). Where it returns false the output is meaningless and the caller
/// locates the non-finite input or result.
pub fn evaluate_simd(
    model: &Model,
    data: &mut SimdData,
    op: Operation,
    input: &[f64],
    output: &mut [f64],
) -> bool {
    evaluate_simd_into(detected_isa(), model, data, op, input, as_output(output))
}

/// [`evaluate_simd`] compiled for a chosen instruction set (one this processor supports; an
/// unsupported choice falls back to portable code).
pub fn evaluate_simd_on(
    isa: Isa,
    model: &Model,
    data: &mut SimdData,
    op: Operation,
    input: &[f64],
    output: &mut [f64],
) -> bool {
    evaluate_simd_into(isa, model, data, op, input, as_output(output))
}

/// [`evaluate_simd_on`] into memory that need not be initialised (a loaned response): every
/// one of the `count · output_stride` output values is written (each block stores its `valid`
/// configurations, and the blocks cover the batch), none is read. Panics if the lengths do
/// not match, so that no output value can be left unwritten.
pub fn evaluate_simd_into(
    isa: Isa,
    model: &Model,
    data: &mut SimdData,
    op: Operation,
    input: &[f64],
    output: &mut [MaybeUninit<f64>],
) -> bool {
    evaluate_simd_loaded_into(isa, model, data, op, &Loads::NONE, input, output)
}

/// [`evaluate_simd_into`] with `loads` on every configuration (inverse dynamics, nonlinear
/// effects and forward dynamics; gravity and the mass matrix do not depend on them).
pub fn evaluate_simd_loaded_into(
    isa: Isa,
    model: &Model,
    data: &mut SimdData,
    op: Operation,
    loads: &Loads,
    input: &[f64],
    output: &mut [MaybeUninit<f64>],
) -> bool {
    let stride = model.input_stride(op);
    if model.dof() == 0 {
        assert!(input.is_empty() && output.is_empty(), "batch lengths");
        return true;
    }
    assert!(
        input.len().is_multiple_of(stride)
            && output.len() == input.len() / stride * op.output_stride(model.dof()),
        "batch lengths"
    );
    if input.is_empty() {
        return true;
    }
    assert!(data.fits(model), "SimdData made for another model");
    dispatch::<false>(isa, model, data, Work::Dynamics(op, loads), input, output)
}

/// Only the layout work of [`evaluate_simd`]: wire layout into lanes and lanes back out, no
/// dynamics (τ = q + q̇ lane-wise). For measuring what the transposition costs.
pub fn transpose_only(
    model: &Model,
    data: &mut SimdData,
    op: Operation,
    input: &[f64],
    output: &mut [f64],
) {
    if model.dof() == 0 || input.is_empty() {
        return;
    }
    assert!(data.fits(model), "SimdData made for another model");
    assert_eq!(
        output.len(),
        input.len() / model.input_stride(op) * model.dof(),
        "batch lengths"
    );
    dispatch::<true>(
        detected_isa(),
        model,
        data,
        Work::Dynamics(op, &Loads::NONE),
        input,
        as_output(output),
    );
}

/// What a block loop computes: an operation of the dynamics (with its loads), or kinematics.
#[derive(Clone, Copy)]
enum Work<'a> {
    Dynamics(Operation, &'a Loads),
    Kinematics(&'a KinematicsQuery),
}

impl Work<'_> {
    /// Input values per configuration.
    fn input_stride(self, model: &Model) -> usize {
        match self {
            Work::Dynamics(op, _) => model.input_stride(op),
            Work::Kinematics(_) => model.nq(),
        }
    }
}

/// `query` for every configuration of `input` (q only, nq values each) into `output`
/// (`query.output_stride(dof)` values each), by the block loop compiled for `isa` (a choice
/// the processor cannot run falls back as [`evaluate_simd_on`] does); false if an input or a
/// result is not finite. The query's links must exist (`KinematicsQuery::check`).
pub fn evaluate_kinematics_simd_into(
    isa: Isa,
    model: &Model,
    data: &mut SimdData,
    query: &KinematicsQuery,
    input: &[f64],
    output: &mut [MaybeUninit<f64>],
) -> bool {
    let (stride, out_stride) = (model.nq(), query.output_stride(model.dof()));
    assert!(
        input.len().is_multiple_of(stride) && output.len() == input.len() / stride * out_stride,
        "batch lengths"
    );
    if input.is_empty() {
        return true;
    }
    assert!(data.fits(model), "SimdData made for another model");
    if data.results.len() < out_stride {
        data.results.resize(out_stride, Lanes::ZERO);
    }
    dispatch::<false>(isa, model, data, Work::Kinematics(query), input, output)
}

fn dispatch<const LAYOUT_ONLY: bool>(
    isa: Isa,
    model: &Model,
    data: &mut SimdData,
    work: Work<'_>,
    input: &[f64],
    output: &mut [MaybeUninit<f64>],
) -> bool {
    #[cfg(target_arch = "x86_64")]
    {
        if isa == Isa::Avx512 {
            if let Some(avx512) = Avx512::detect() {
                // SAFETY: the processor has every feature the function is compiled for
                // (`detect` checked them).
                return unsafe {
                    blocks_avx512::<LAYOUT_ONLY>(avx512, model, data, work, input, output)
                };
            }
        }
        if isa != Isa::Portable {
            if let Some(avx2) = Avx2::detect() {
                // SAFETY: as above.
                return unsafe {
                    blocks_avx2::<LAYOUT_ONLY>(avx2, model, data, work, input, output)
                };
            }
        }
    }
    let _ = isa;
    blocks::<LAYOUT_ONLY, _>(Portable, model, data, work, input, output)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f,avx512vl,avx512dq,fma,avx2,avx")]
fn blocks_avx512<const LAYOUT_ONLY: bool>(
    isa: Avx512,
    model: &Model,
    data: &mut SimdData,
    work: Work<'_>,
    input: &[f64],
    output: &mut [MaybeUninit<f64>],
) -> bool {
    blocks::<LAYOUT_ONLY, _>(isa, model, data, work, input, output)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma,avx")]
fn blocks_avx2<const LAYOUT_ONLY: bool>(
    isa: Avx2,
    model: &Model,
    data: &mut SimdData,
    work: Work<'_>,
    input: &[f64],
    output: &mut [MaybeUninit<f64>],
) -> bool {
    blocks::<LAYOUT_ONLY, _>(isa, model, data, work, input, output)
}

/// The block loop, the same text for every instruction set `I` (inlined into each variant
/// above, compiled with its features).
#[inline(always)]
fn blocks<const LAYOUT_ONLY: bool, I: InstructionSet>(
    isa: I,
    model: &Model,
    data: &mut SimdData,
    work: Work<'_>,
    input: &[f64],
    output: &mut [MaybeUninit<f64>],
) -> bool {
    let stride = work.input_stride(model);
    let count = input.len() / stride;
    let mut base = 0;
    // Every input value is multiplied by zero and added into `non_finite`: one fused
    // operation per field vector marks any non-finite input.
    let mut non_finite = Lanes::ZERO;
    let (n, nq) = (model.dof(), model.nq());
    if let Work::Dynamics(Operation::NonlinearEffects, _) = work {
        // C(q, q̇) q̇ + g(q) is inverse dynamics at q̈ = 0: the q̈ lanes, which an `[q | q̇]`
        // batch never loads, stay zero.
        data.input[nq + n..nq + 2 * n].fill(Lanes::ZERO);
    }
    while base < count {
        prefetch_ahead(input, (base + PREFETCH_BLOCKS * W) * stride, W * stride);
        let valid = load_block(isa, data, stride, input, base, count, &mut non_finite);
        if LAYOUT_ONLY {
            for j in 0..model.joint_count() {
                data.tau[model.base_dofs() + j] = data.q(j) + data.qd(j);
            }
        } else {
            match work {
                Work::Dynamics(op, loads) => match op {
                    Operation::InverseDynamics | Operation::NonlinearEffects => {
                        isa.update_cos_sin(model, data);
                        rnea::newton_euler(model, loads, data);
                        // q̈ = 0 for nle, so its armature term vanishes.
                        rnea::add_joint_terms(model, loads, data);
                    }
                    Operation::Gravity => gravity::gravity_recursion(model, data),
                    Operation::MassMatrix => {
                        isa.update_cos_sin(model, data);
                        mass_matrix_block(isa, model, data);
                    }
                    Operation::ForwardDynamics => forward::forward_block(isa, model, loads, data),
                },
                Work::Kinematics(query) => {
                    isa.update_cos_sin(model, data);
                    let mut results = std::mem::take(&mut data.results);
                    kinematics::kinematics(model, data, query, &mut results);
                    data.results = results;
                }
            }
        }
        let results = match work {
            _ if LAYOUT_ONLY => &data.tau[..n],
            Work::Dynamics(Operation::MassMatrix, _) => &data.mass[..n * n],
            Work::Dynamics(..) => &data.tau[..n],
            Work::Kinematics(query) => &data.results[..query.output_stride(n)],
        };
        let out = &mut output[base * results.len()..(base + valid) * results.len()];
        non_finite = non_finite + isa.lanes_to_rows(results, out, valid);
        base += W;
    }
    non_finite.0.iter().all(|v| *v == 0.0)
}

/// M(q) for the block, `data.cos_sin` already holding cos q and sin q: the instruction set's
/// own chain kernel where it has one for the model, otherwise the composite rigid body text.
#[inline(always)]
pub(crate) fn mass_matrix_block<I: InstructionSet>(isa: I, model: &Model, data: &mut SimdData) {
    if isa.chain_mass_matrix(model, data) {
        return;
    }
    // The matrix moves out of the workspace for the call (a pointer swap, no copy).
    let mut mass = std::mem::take(&mut data.mass);
    crate::algorithm::crba::composite_rigid_body(model, data, &mut mass);
    data.mass = mass;
}

/// NaN in each lane where some value of `values` is NaN or infinite, 0 elsewhere: v · 0 summed
/// in four independent chains rather than one chain of n² dependent operations.
#[inline(always)]
pub(crate) fn non_finite_marks_of(values: &[Lanes]) -> Lanes {
    let mut marks = [Lanes::ZERO; 4];
    let mut chunks = values.chunks_exact(4);
    for chunk in &mut chunks {
        for (mark, value) in marks.iter_mut().zip(chunk) {
            *mark = value.mul_add(Lanes::ZERO, *mark);
        }
    }
    for (mark, value) in marks.iter_mut().zip(chunks.remainder()) {
        *mark = value.mul_add(Lanes::ZERO, *mark);
    }
    (marks[0] + marks[1]) + (marks[2] + marks[3])
}

/// Blocks ahead whose input is fetched into the cache while the current block computes: a
/// batch in shared memory was just written by another core, so it is not in this one's caches.
const PREFETCH_BLOCKS: usize = 4;

/// Asks for the cache lines of `input[start..start + len]` (what exists of it).
#[inline(always)]
fn prefetch_ahead(input: &[f64], start: usize, len: usize) {
    #[cfg(target_arch = "x86_64")]
    {
        let end = (start + len).min(input.len());
        let mut at = start;
        while at < end {
            // SAFETY: a prefetch is only a hint; it never faults and the address is in `input`.
            unsafe {
                std::arch::x86_64::_mm_prefetch::<{ std::arch::x86_64::_MM_HINT_T0 }>(
                    input.as_ptr().add(at).cast(),
                )
            };
            at += 8; // one 64-byte line
        }
    }
    #[cfg(not(target_arch = "x86_64"))]
    let _ = (input, start, len);
}

/// Wire layout → lanes for the block starting at configuration `base`; returns how many lanes
/// hold real configurations (the rest repeat the last one).
#[inline(always)]
fn load_block<I: InstructionSet>(
    isa: I,
    data: &mut SimdData,
    stride: usize,
    input: &[f64],
    base: usize,
    count: usize,
    non_finite: &mut Lanes,
) -> usize {
    let valid = (count - base).min(W);
    if valid == W {
        let block = &input[base * stride..(base + W) * stride];
        isa.rows_to_lanes(block, stride, &mut data.input, non_finite);
    } else {
        load_partial_block(&input[base * stride..], stride, valid, &mut data.input);
        for field in &data.input[..stride] {
            *non_finite = field.mul_add(Lanes::ZERO, *non_finite);
        }
    }
    valid
}

/// The last, partial block of a batch (`valid` < W configurations of `stride` values at the
/// start of `rows`) into lanes, the last configuration repeated in the lanes beyond them. Out
/// of line: it runs once per batch, and inlined it would keep its own counters in the loop
/// over the full blocks.
#[cold]
#[inline(never)]
fn load_partial_block(rows: &[f64], stride: usize, valid: usize, lanes: &mut [Lanes]) {
    for l in 0..W {
        let config = &rows[l.min(valid - 1) * stride..][..stride];
        for (f, &value) in config.iter().enumerate() {
            lanes[f].0[l] = value;
        }
    }
}

/// Lanes → rows one value at a time, for the block's first `valid` configurations. Out of
/// line, as [`load_partial_block`] (it also stores the full blocks of the portable variant,
/// where one call per block is small beside the block's work).
#[inline(never)]
pub(crate) fn store_rows(results: &[Lanes], out: &mut [MaybeUninit<f64>], valid: usize) {
    let width = results.len();
    for l in 0..valid {
        let row = &mut out[l * width..][..width];
        for (value, lanes) in row.iter_mut().zip(results) {
            value.write(lanes.0[l]);
        }
    }
}
