//! [`InstructionSet`]: what differs between the instruction sets the lane kernels run on, as a
//! type. The algorithms are one generic text over [`Lanes`](super::Lanes) (see
//! `crate::real`); the block loop is instantiated once per instruction-set type, and only the
//! primitives below — the transposition between the wire layout and lanes, sin and cos, and
//! the AVX2 mass-matrix kernel of a chain — have intrinsics of their own.
//!
//! A value of [`Avx512`] or [`Avx2`] exists only where the processor reported the features
//! (its constructor checks them), so that a method that runs code built for them is safe to
//! call: holding the value is the proof. The variants run inside functions compiled with those
//! features enabled (`super::dispatch`), where the primitives inline.

use std::mem::MaybeUninit;

use super::data::{CosSin, SimdData};
use super::lanes::{Lanes, W};
use crate::model::{Model, Motion};

/// The primitives of one instruction set.
pub(crate) trait InstructionSet: Copy {
    /// A full block of `W` wire rows of `stride` values into `lanes[..stride]`, and the
    /// finiteness marks of every value added to `non_finite` (v · 0: NaN where one is not finite).
    fn rows_to_lanes(
        self,
        block: &[f64],
        stride: usize,
        lanes: &mut [Lanes],
        non_finite: &mut Lanes,
    );

    /// `results` (one vector per output value) into the first `valid` rows of `out`, each of
    /// `results.len()` values, every one of them written and none read; returns the
    /// finiteness marks of the results.
    fn lanes_to_rows(self, results: &[Lanes], out: &mut [MaybeUninit<f64>], valid: usize) -> Lanes;

    /// cos q and sin q of every revolute joint of the block into `data.cos_sin`.
    #[inline(always)]
    fn update_cos_sin(self, model: &Model, data: &mut SimdData) {
        crate::algorithm::rnea::update_cos_sin(model, data)
    }

    /// M(q) of the block by a kernel of this instruction set's own, where it has one for the
    /// model (a chain, on AVX2); false, with nothing written, where it has none.
    #[inline(always)]
    fn chain_mass_matrix(self, model: &Model, data: &mut SimdData) -> bool {
        let _ = (model, data);
        false
    }
}

/// Portable code: what the compiler makes of the lane loops for the baseline target.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Portable;

impl InstructionSet for Portable {
    #[inline(always)]
    fn rows_to_lanes(
        self,
        block: &[f64],
        stride: usize,
        lanes: &mut [Lanes],
        non_finite: &mut Lanes,
    ) {
        // Gather each field's lanes and store them as one vector.
        for f in 0..stride {
            lanes[f] = Lanes(std::array::from_fn(|l| block[l * stride + f]));
        }
        for field in &lanes[..stride] {
            *non_finite = field.mul_add(Lanes::ZERO, *non_finite);
        }
    }

    #[inline(always)]
    fn lanes_to_rows(self, results: &[Lanes], out: &mut [MaybeUninit<f64>], valid: usize) -> Lanes {
        let marks = super::non_finite_marks_of(results);
        super::store_rows(results, out, valid);
        marks
    }
}

/// AVX-512 (F, VL, DQ) with FMA and AVX2: a lane block is one register.
#[cfg(target_arch = "x86_64")]
#[derive(Debug, Clone, Copy)]
pub(crate) struct Avx512(());

#[cfg(target_arch = "x86_64")]
impl Avx512 {
    /// The token, where the processor has every feature the variant is compiled for.
    pub(crate) fn detect() -> Option<Avx512> {
        (super::detected_isa() == super::Isa::Avx512).then_some(Avx512(()))
    }
}

#[cfg(target_arch = "x86_64")]
impl InstructionSet for Avx512 {
    #[inline(always)]
    fn rows_to_lanes(
        self,
        block: &[f64],
        stride: usize,
        lanes: &mut [Lanes],
        non_finite: &mut Lanes,
    ) {
        // SAFETY: a value of Avx512 exists only where the processor reported AVX-512 F, VL
        // and DQ, FMA and AVX2 (`Avx512::detect`), a superset of what this is compiled for.
        unsafe { super::transpose::rows_to_lanes(block, stride, lanes, non_finite) }
    }

    #[inline(always)]
    fn lanes_to_rows(self, results: &[Lanes], out: &mut [MaybeUninit<f64>], valid: usize) -> Lanes {
        let marks = super::non_finite_marks_of(results);
        // SAFETY: as in `rows_to_lanes`.
        unsafe { super::transpose::lanes_to_rows(results, results.len(), out, valid) };
        marks
    }
}

/// AVX2 with FMA: a lane block is two registers.
#[cfg(target_arch = "x86_64")]
#[derive(Debug, Clone, Copy)]
pub(crate) struct Avx2(());

#[cfg(target_arch = "x86_64")]
impl Avx2 {
    /// The token, where the processor has AVX2 and FMA.
    pub(crate) fn detect() -> Option<Avx2> {
        super::Isa::Avx2.supported().then_some(Avx2(()))
    }
}

#[cfg(target_arch = "x86_64")]
impl InstructionSet for Avx2 {
    #[inline(always)]
    fn rows_to_lanes(
        self,
        block: &[f64],
        stride: usize,
        lanes: &mut [Lanes],
        non_finite: &mut Lanes,
    ) {
        // SAFETY: a value of Avx2 exists only where the processor reported AVX2 and FMA
        // (`Avx2::detect`), the features this is compiled for.
        unsafe { super::transpose_avx2::rows_to_lanes(block, stride, lanes, non_finite) }
    }

    #[inline(always)]
    fn lanes_to_rows(self, results: &[Lanes], out: &mut [MaybeUninit<f64>], valid: usize) -> Lanes {
        if valid == W {
            // SAFETY: as in `rows_to_lanes`.
            return unsafe { super::transpose_avx2::lanes_to_rows(results, results.len(), out) };
        }
        Portable.lanes_to_rows(results, out, valid)
    }

    #[inline(always)]
    fn update_cos_sin(self, model: &Model, data: &mut SimdData) {
        for (i, joint) in model.constants().iter().enumerate() {
            if joint.motion == Motion::Revolute {
                let CosSin { cos, sin } = &mut data.cos_sin[i];
                let q = &data.input[data.base_q + i].0;
                // SAFETY: as in `rows_to_lanes`. Same results as the portable form, to the bit.
                unsafe { crate::sincos::avx2::sin_cos8(q, &mut sin.0, &mut cos.0) };
            }
        }
    }

    #[inline(always)]
    fn chain_mass_matrix(self, model: &Model, data: &mut SimdData) -> bool {
        match model.block_chain_constants() {
            Some(chain) => {
                // SAFETY: as in `rows_to_lanes`.
                unsafe { super::chain_mass_matrix_avx2_blocks::mass_matrix_block(chain, data) };
                true
            }
            None => false,
        }
    }
}
