//! Wire layout ↔ lanes with AVX-512 shuffles: eight configurations (rows of `stride` fields)
//! are loaded as whole vectors and turned into one vector per field by an 8 × 8 transpose of
//! each group of eight fields (three stages of two-source shuffles), and back for the results.
//! Partial groups and the buffer's end are handled with masked loads and stores, which never
//! touch memory outside the mask.

#![cfg(target_arch = "x86_64")]

use std::arch::x86_64::*;

use super::lanes::{Lanes, W};

const _: () = assert!(W == 8, "the AVX-512 transposition is written for 8 lanes");

/// 8 × 8 transpose of `rows` in place.
#[inline]
#[target_feature(enable = "avx512f")]
fn transpose8(rows: &mut [__m512d; 8]) {
    let pair_low = _mm512_set_epi64(13, 12, 5, 4, 9, 8, 1, 0);
    let pair_high = _mm512_set_epi64(15, 14, 7, 6, 11, 10, 3, 2);
    let [r0, r1, r2, r3, r4, r5, r6, r7] = *rows;
    // Stage 1: interleave neighbouring rows.
    let t0 = _mm512_unpacklo_pd(r0, r1);
    let t1 = _mm512_unpackhi_pd(r0, r1);
    let t2 = _mm512_unpacklo_pd(r2, r3);
    let t3 = _mm512_unpackhi_pd(r2, r3);
    let t4 = _mm512_unpacklo_pd(r4, r5);
    let t5 = _mm512_unpackhi_pd(r4, r5);
    let t6 = _mm512_unpacklo_pd(r6, r7);
    let t7 = _mm512_unpackhi_pd(r6, r7);
    // Stage 2: columns (k, k + 4) of four rows.
    let u0 = _mm512_permutex2var_pd(t0, pair_low, t2); // columns 0, 4 of rows 0–3
    let u1 = _mm512_permutex2var_pd(t0, pair_high, t2); // 2, 6
    let u2 = _mm512_permutex2var_pd(t1, pair_low, t3); // 1, 5
    let u3 = _mm512_permutex2var_pd(t1, pair_high, t3); // 3, 7
    let u4 = _mm512_permutex2var_pd(t4, pair_low, t6);
    let u5 = _mm512_permutex2var_pd(t4, pair_high, t6);
    let u6 = _mm512_permutex2var_pd(t5, pair_low, t7);
    let u7 = _mm512_permutex2var_pd(t5, pair_high, t7);
    // Stage 3: join the halves of rows 0–3 and 4–7.
    *rows = [
        _mm512_shuffle_f64x2::<0x44>(u0, u4),
        _mm512_shuffle_f64x2::<0x44>(u2, u6),
        _mm512_shuffle_f64x2::<0x44>(u1, u5),
        _mm512_shuffle_f64x2::<0x44>(u3, u7),
        _mm512_shuffle_f64x2::<0xEE>(u0, u4),
        _mm512_shuffle_f64x2::<0xEE>(u2, u6),
        _mm512_shuffle_f64x2::<0xEE>(u1, u5),
        _mm512_shuffle_f64x2::<0xEE>(u3, u7),
    ];
}

fn low_mask(count: usize) -> __mmask8 {
    ((1u32 << count.min(8)) - 1) as __mmask8
}

/// `block` holds 8 rows of `stride` fields; `lanes[f]` receives field `f` of the 8 rows.
/// `non_finite` becomes NaN in some lane if any value is NaN or infinite (v · 0 + non_finite).
#[inline]
#[target_feature(enable = "avx512f,fma")]
pub(crate) fn rows_to_lanes(
    block: &[f64],
    stride: usize,
    lanes: &mut [Lanes],
    non_finite: &mut Lanes,
) {
    assert!(block.len() == W * stride && lanes.len() >= stride);
    // SAFETY: aligned 64-byte load of one `Lanes`.
    let mut marks = unsafe { _mm512_load_pd(non_finite.0.as_ptr()) };
    let zero = _mm512_setzero_pd();
    let mut first = 0;
    while first < stride {
        let width = (stride - first).min(8);
        let mask = low_mask(width);
        let mut rows = [_mm512_setzero_pd(); 8];
        for (l, row) in rows.iter_mut().enumerate() {
            // SAFETY: the mask covers fields first..first + width of row l, all inside `block`.
            *row = unsafe { _mm512_maskz_loadu_pd(mask, block.as_ptr().add(l * stride + first)) };
            marks = _mm512_fmadd_pd(*row, zero, marks);
        }
        transpose8(&mut rows);
        for (k, field) in rows.iter().take(width).enumerate() {
            // SAFETY: `Lanes` is 8 f64 aligned to 64 bytes; first + k < stride ≤ lanes.len().
            unsafe { _mm512_store_pd(lanes[first + k].0.as_mut_ptr(), *field) };
        }
        first += 8;
    }
    // SAFETY: as above.
    unsafe { _mm512_store_pd(non_finite.0.as_mut_ptr(), marks) };
}

/// The inverse for results: `lanes[f]` (f < width) goes to field `f` of 8 rows of `width` in
/// `out`, for the first `valid` rows only; every one of those `valid · width` values is
/// written (the masked stores cover fields 0..width of each row), and `out` is never read.
#[inline]
#[target_feature(enable = "avx512f")]
pub(crate) fn lanes_to_rows(
    lanes: &[Lanes],
    width: usize,
    out: &mut [std::mem::MaybeUninit<f64>],
    valid: usize,
) {
    assert!(lanes.len() >= width && out.len() >= valid * width && valid <= W);
    let mut first = 0;
    while first < width {
        let count = (width - first).min(8);
        let mut rows = [_mm512_setzero_pd(); 8];
        for (k, row) in rows.iter_mut().take(count).enumerate() {
            // SAFETY: aligned 64-byte load of one `Lanes`.
            *row = unsafe { _mm512_load_pd(lanes[first + k].0.as_ptr()) };
        }
        transpose8(&mut rows);
        let mask = low_mask(count);
        for (l, row) in rows.iter().take(valid).enumerate() {
            // SAFETY: the mask covers fields first..first + count of row l < valid, inside `out`
            // (asserted above); a store of initialised values into `MaybeUninit<f64>` memory
            // through a raw pointer is defined whatever the memory held.
            unsafe {
                _mm512_mask_storeu_pd(
                    out.as_mut_ptr().add(l * width + first).cast::<f64>(),
                    mask,
                    *row,
                )
            };
        }
        first += 8;
    }
}
