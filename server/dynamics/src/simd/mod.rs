//! Lane-per-configuration kernels: blocks of `W` configurations run through the recursion at
//! once. The block loop is compiled three times — for AVX-512, for AVX2+FMA and as portable
//! code — and the variant is picked at run time from what the processor reports, so a binary
//! built on one x86-64 machine runs correctly on another.

pub(crate) mod crba_block_chain;
pub(crate) mod crba_chain;
pub mod data;
mod forward;
mod joint;
mod lanes;
mod transpose;
mod transpose_avx2;

use crate::algorithm::{gravity, rnea};
pub use data::SimdData;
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
    let stride = op.input_stride(model.dof());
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
    dispatch::<false>(isa, model, data, op, loads, input, output)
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
        input.len() / op.input_stride(model.dof()) * model.dof(),
        "batch lengths"
    );
    dispatch::<true>(
        detected_isa(),
        model,
        data,
        op,
        &Loads::NONE,
        input,
        as_output(output),
    );
}

fn dispatch<const LAYOUT_ONLY: bool>(
    isa: Isa,
    model: &Model,
    data: &mut SimdData,
    op: Operation,
    loads: &Loads,
    input: &[f64],
    output: &mut [MaybeUninit<f64>],
) -> bool {
    #[cfg(target_arch = "x86_64")]
    {
        if isa == Isa::Avx512 && isa.supported() {
            // SAFETY: the processor has every feature the function is compiled for.
            return unsafe { blocks_avx512::<LAYOUT_ONLY>(model, data, op, loads, input, output) };
        }
        if isa != Isa::Portable && Isa::Avx2.supported() {
            // SAFETY: as above.
            return unsafe { blocks_avx2::<LAYOUT_ONLY>(model, data, op, loads, input, output) };
        }
    }
    let _ = isa;
    blocks::<LAYOUT_ONLY, false, false>(model, data, op, loads, input, output)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f,avx512vl,avx512dq,fma,avx2,avx")]
fn blocks_avx512<const LAYOUT_ONLY: bool>(
    model: &Model,
    data: &mut SimdData,
    op: Operation,
    loads: &Loads,
    input: &[f64],
    output: &mut [MaybeUninit<f64>],
) -> bool {
    blocks::<LAYOUT_ONLY, true, false>(model, data, op, loads, input, output)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma,avx")]
fn blocks_avx2<const LAYOUT_ONLY: bool>(
    model: &Model,
    data: &mut SimdData,
    op: Operation,
    loads: &Loads,
    input: &[f64],
    output: &mut [MaybeUninit<f64>],
) -> bool {
    blocks::<LAYOUT_ONLY, false, true>(model, data, op, loads, input, output)
}

/// The block loop; inlined into each instruction-set variant above. `AVX512_LAYOUT` selects the
/// shuffle transposition (only from the AVX-512 variant), `AVX2` the kernels written for AVX2
/// (only from the AVX2 variant): sin and cos, and the mass matrix of a chain.
#[inline(always)]
fn blocks<const LAYOUT_ONLY: bool, const AVX512_LAYOUT: bool, const AVX2: bool>(
    model: &Model,
    data: &mut SimdData,
    op: Operation,
    loads: &Loads,
    input: &[f64],
    output: &mut [MaybeUninit<f64>],
) -> bool {
    let stride = op.input_stride(model.dof());
    let count = input.len() / stride;
    let mut base = 0;
    // v · 0 is 0 for every finite v and NaN for NaN or ±∞; NaN then stays: one fused
    // operation per field vector marks any non-finite input.
    let mut poison = Lanes::ZERO;
    let n = model.dof();
    if op == Operation::NonlinearEffects {
        // C(q, q̇) q̇ + g(q) is inverse dynamics at q̈ = 0: the q̈ lanes, which an `[q | q̇]`
        // batch never loads, stay zero.
        data.input[2 * n..3 * n].fill(Lanes::ZERO);
    }
    while base < count {
        prefetch_ahead(input, (base + PREFETCH_BLOCKS * W) * stride, W * stride);
        let valid =
            load_block::<AVX512_LAYOUT, AVX2>(model, data, op, input, base, count, &mut poison);
        if LAYOUT_ONLY {
            for j in 0..n {
                data.tau[j] = data.q(j) + data.qd(j);
            }
        } else {
            match op {
                Operation::InverseDynamics | Operation::NonlinearEffects => {
                    joint::update_turns::<AVX2>(model, data);
                    rnea::newton_euler(model, loads, data);
                    // q̈ = 0 for nle, so its armature term vanishes.
                    rnea::add_joint_terms(model, loads, data);
                }
                Operation::Gravity => gravity::gravity_recursion(model, data),
                Operation::MassMatrix => mass_matrix_block::<AVX2>(model, data, false),
                Operation::ForwardDynamics => forward::forward_block::<AVX2>(model, loads, data),
            }
        }
        let results = if op == Operation::MassMatrix && !LAYOUT_ONLY {
            &data.mass[..n * n]
        } else {
            &data.tau[..n]
        };
        // The results too: finite inputs can overflow (q̇ = 1e200 gives NaN/∞ in τ).
        poison = poison + store_block::<AVX512_LAYOUT, AVX2>(results, output, base, valid);
        base += W;
    }
    poison.0.iter().all(|v| *v == 0.0)
}

/// M(q) for the block: the AVX2 chain kernel where `AVX2` and the model is a chain,
/// otherwise the lane recursion. `turns_ready`: `data.turns` already hold cos q and sin q.
#[inline(always)]
fn mass_matrix_block<const AVX2: bool>(model: &Model, data: &mut SimdData, turns_ready: bool) {
    if !turns_ready {
        joint::update_turns::<AVX2>(model, data);
    }
    #[cfg(target_arch = "x86_64")]
    if AVX2 {
        if let Some(chain) = model.block_chain_constants() {
            // SAFETY: AVX2 is true only in the block loop instantiated by `blocks_avx2`
            // (directly, and through `forward::forward_block`), which `dispatch` calls only
            // after the processor reported AVX2 and FMA, the features the kernel needs.
            unsafe { crba_block_chain::mass_matrix_block(chain, data) };
            return;
        }
    }
    // The matrix moves out of the workspace for the call (a pointer swap, no copy).
    let mut mass = std::mem::take(&mut data.mass);
    crate::algorithm::crba::composite_rigid_body(model, data, &mut mass);
    data.mass = mass;
}

/// NaN in each lane where some value of `values` is NaN or infinite, 0 elsewhere: v · 0 summed
/// in four independent chains rather than one chain of n² dependent operations.
#[inline(always)]
fn poison_of(values: &[Lanes]) -> Lanes {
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
fn load_block<const AVX512_LAYOUT: bool, const AVX2: bool>(
    model: &Model,
    data: &mut SimdData,
    op: Operation,
    input: &[f64],
    base: usize,
    count: usize,
    poison: &mut Lanes,
) -> usize {
    let stride = op.input_stride(model.dof());
    let valid = (count - base).min(W);
    if valid == W {
        let block = &input[base * stride..(base + W) * stride];
        #[cfg(target_arch = "x86_64")]
        if AVX512_LAYOUT {
            // SAFETY: only the AVX-512 variant, run after the processor reported AVX-512,
            // instantiates this with AVX512_LAYOUT.
            unsafe { transpose::rows_to_lanes(block, stride, &mut data.input, poison) };
            return valid;
        }
        #[cfg(target_arch = "x86_64")]
        if AVX2 {
            // SAFETY: as in `store_block`.
            unsafe { transpose_avx2::rows_to_lanes(block, stride, &mut data.input, poison) };
            return valid;
        }
        // A full block: gather each field's lanes and store them as one vector.
        for f in 0..stride {
            data.input[f] = Lanes(std::array::from_fn(|l| block[l * stride + f]));
        }
    } else {
        load_partial_block(&input[base * stride..], stride, valid, &mut data.input);
    }
    for field in &data.input[..stride] {
        *poison = field.mul_add(Lanes::ZERO, *poison);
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

/// Lanes → wire layout for the `valid` real configurations of the block at `base`: `results`
/// holds one vector per output value of a configuration. Returns the finiteness marks of the
/// results (see [`poison_of`]).
#[inline(always)]
fn store_block<const AVX512_LAYOUT: bool, const AVX2: bool>(
    results: &[Lanes],
    output: &mut [MaybeUninit<f64>],
    base: usize,
    valid: usize,
) -> Lanes {
    let width = results.len();
    let out = &mut output[base * width..(base + valid) * width];
    #[cfg(target_arch = "x86_64")]
    if AVX2 && valid == W {
        // SAFETY: AVX2 is true only in the block loop of the AVX2 variant, which `dispatch`
        // runs only after the processor reported AVX2 and FMA.
        return unsafe { transpose_avx2::lanes_to_rows(results, width, out) };
    }
    let marks = poison_of(results);
    #[cfg(target_arch = "x86_64")]
    if AVX512_LAYOUT {
        // SAFETY: as in `load_block`.
        unsafe { transpose::lanes_to_rows(results, width, out, valid) };
        return marks;
    }
    store_rows(results, out, valid);
    marks
}

/// Lanes → rows one value at a time, for the block's first `valid` configurations. Out of
/// line, as [`load_partial_block`] (it also stores the full blocks of the portable variant,
/// where one call per block is small beside the block's work).
#[inline(never)]
fn store_rows(results: &[Lanes], out: &mut [MaybeUninit<f64>], valid: usize) {
    let width = results.len();
    for l in 0..valid {
        let row = &mut out[l * width..][..width];
        for (value, lanes) in row.iter_mut().zip(results) {
            value.write(lanes.0[l]);
        }
    }
}
