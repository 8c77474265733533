//! Wire layout ↔ lanes with AVX2 shuffles, for full blocks: four fields of four configurations
//! are loaded as four vectors (one per configuration on the way in, one per field on the way
//! out), transposed in registers (two stages of two-source shuffles) and stored as four
//! vectors, instead of one scalar load or store per value. The last fields of a row go
//! through masked loads and stores, which never touch memory outside the mask. The
//! finiteness marks ride on the vectors that hold the values anyway.

#![cfg(target_arch = "x86_64")]

use std::arch::x86_64::*;
use std::mem::MaybeUninit;

use super::lanes::{Lanes, W};

const _: () = assert!(W == 8, "the AVX2 transposition is written for 8 lanes");

/// 4 × 4 transpose: vector k of the result holds element k of each of the four inputs.
#[inline]
#[target_feature(enable = "avx")]
fn transpose4([a, b, c, d]: [__m256d; 4]) -> [__m256d; 4] {
    let ab_low = _mm256_unpacklo_pd(a, b); // a0 b0 a2 b2
    let ab_high = _mm256_unpackhi_pd(a, b); // a1 b1 a3 b3
    let cd_low = _mm256_unpacklo_pd(c, d);
    let cd_high = _mm256_unpackhi_pd(c, d);
    [
        _mm256_permute2f128_pd::<0x20>(ab_low, cd_low), // a0 b0 c0 d0
        _mm256_permute2f128_pd::<0x20>(ab_high, cd_high),
        _mm256_permute2f128_pd::<0x31>(ab_low, cd_low), // a2 b2 c2 d2
        _mm256_permute2f128_pd::<0x31>(ab_high, cd_high),
    ]
}

/// Mask of the first `count` (≤ 4) elements of a vector, for masked loads and stores.
#[inline]
#[target_feature(enable = "avx")]
fn first(count: usize) -> __m256i {
    let k = count as i64;
    _mm256_set_epi64x(
        -i64::from(k > 3),
        -i64::from(k > 2),
        -i64::from(k > 1),
        -i64::from(k > 0),
    )
}

/// `block` holds 8 rows of `stride` fields; `lanes[f]` receives field f of the 8 rows.
/// `marks` becomes NaN in some lane if any value is NaN or infinite (v · 0 + marks).
#[inline]
#[target_feature(enable = "avx2,fma,avx")]
pub(crate) fn rows_to_lanes(block: &[f64], stride: usize, lanes: &mut [Lanes], marks: &mut Lanes) {
    assert!(block.len() == W * stride && lanes.len() >= stride);
    let zero = _mm256_setzero_pd();
    let full_groups = stride / 4;
    let rest = stride % 4;
    let rest_mask = first(rest);
    let start = block.as_ptr();
    for half in [0, 4] {
        // SAFETY: lanes half..half + 4 (half ≤ 4) of a `Lanes` of eight doubles.
        let mut mark = unsafe { _mm256_loadu_pd(marks.0.as_ptr().add(half)) };
        for (g, group) in lanes[..4 * full_groups].chunks_exact_mut(4).enumerate() {
            let rows: [__m256d; 4] = std::array::from_fn(|c| {
                // SAFETY: fields 4g..4g + 4 ≤ stride of row half + c < 8 are values
                // (half + c) · stride + 4g and the three after it, inside `block` (8 · stride
                // values, asserted above).
                unsafe { _mm256_loadu_pd(start.add((half + c) * stride + 4 * g)) }
            });
            for row in rows {
                mark = _mm256_fmadd_pd(row, zero, mark);
            }
            for (field, column) in group.iter_mut().zip(transpose4(rows)) {
                // SAFETY: lanes half..half + 4 of one `Lanes`.
                unsafe { _mm256_storeu_pd(field.0.as_mut_ptr().add(half), column) };
            }
        }
        if rest > 0 {
            let rows: [__m256d; 4] = std::array::from_fn(|c| {
                // SAFETY: the masked load touches only fields 4 · full_groups..stride of row
                // half + c < 8, inside `block`; the other elements read as 0.
                unsafe {
                    _mm256_maskload_pd(start.add((half + c) * stride + 4 * full_groups), rest_mask)
                }
            });
            for row in rows {
                mark = _mm256_fmadd_pd(row, zero, mark);
            }
            let fields = &mut lanes[4 * full_groups..stride];
            for (field, column) in fields.iter_mut().zip(transpose4(rows)) {
                // SAFETY: as in the full groups.
                unsafe { _mm256_storeu_pd(field.0.as_mut_ptr().add(half), column) };
            }
        }
        // SAFETY: as the load of the marks above.
        unsafe { _mm256_storeu_pd(marks.0.as_mut_ptr().add(half), mark) };
    }
}

/// `lanes[f]` (f < width) goes to field f of the 8 rows of `width` values in `out` (all 8
/// rows real: a full block). Every one of the `8 · width` values is written and none is read.
/// Returns the finiteness marks of every value of `lanes[..width]`: v · 0 summed per lane, NaN
/// where some value is NaN or infinite, 0 elsewhere.
#[inline]
#[target_feature(enable = "avx2,fma,avx")]
pub(crate) fn lanes_to_rows(lanes: &[Lanes], width: usize, out: &mut [MaybeUninit<f64>]) -> Lanes {
    assert!(lanes.len() >= width && out.len() == W * width);
    let zero = _mm256_setzero_pd();
    // One chain of marks per field of a group and per half: eight short chains of dependent
    // operations rather than four long ones.
    let mut marks = [[zero; 4]; 2];
    let base = out.as_mut_ptr().cast::<f64>();
    let full_groups = width / 4;
    for (half, marks) in [0, 4].into_iter().zip(&mut marks) {
        // SAFETY (both loads): `Lanes` is eight doubles, so lanes half..half + 4 (half ≤ 4)
        // are inside it.
        let load = |values: &Lanes| unsafe { _mm256_loadu_pd(values.0.as_ptr().add(half)) };
        for (g, group) in lanes[..4 * full_groups].chunks_exact(4).enumerate() {
            let columns = [
                load(&group[0]),
                load(&group[1]),
                load(&group[2]),
                load(&group[3]),
            ];
            for (mark, column) in marks.iter_mut().zip(columns) {
                *mark = _mm256_fmadd_pd(column, zero, *mark);
            }
            for (c, row) in transpose4(columns).into_iter().enumerate() {
                // SAFETY: the four values from (half + c) · width + 4g are fields 4g..4g + 4
                // ≤ width of row half + c < 8, inside `out` (8 · width values, asserted
                // above); a store of initialised values into `MaybeUninit<f64>` memory is
                // defined whatever it held.
                unsafe { _mm256_storeu_pd(base.add((half + c) * width + 4 * g), row) };
            }
        }
        let rest = &lanes[4 * full_groups..width];
        if !rest.is_empty() {
            let mut columns = [zero; 4];
            for (k, (column, values)) in columns.iter_mut().zip(rest).enumerate() {
                *column = load(values);
                marks[k] = _mm256_fmadd_pd(*column, zero, marks[k]);
            }
            let mask = first(rest.len());
            for (c, row) in transpose4(columns).into_iter().enumerate() {
                // SAFETY: the masked store touches only the rest.len() values from
                // (half + c) · width + 4 · full_groups, the last fields of row half + c < 8,
                // inside `out`.
                unsafe {
                    _mm256_maskstore_pd(base.add((half + c) * width + 4 * full_groups), mask, row)
                };
            }
        }
    }
    let sum = |m: [__m256d; 4]| _mm256_add_pd(_mm256_add_pd(m[0], m[1]), _mm256_add_pd(m[2], m[3]));
    let mut lanes_marks = Lanes::ZERO;
    // SAFETY: unaligned stores of lanes 0–3 and 4–7 of one `Lanes`.
    unsafe {
        _mm256_storeu_pd(lanes_marks.0.as_mut_ptr(), sum(marks[0]));
        _mm256_storeu_pd(lanes_marks.0.as_mut_ptr().add(4), sum(marks[1]));
    }
    lanes_marks
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Whether the processor runs these tests (it must, unless TORQUED_ALLOW_MISSING_ISA says
    /// otherwise knowingly).
    fn runs_avx2() -> bool {
        if std::arch::is_x86_feature_detected!("avx2") && std::arch::is_x86_feature_detected!("fma")
        {
            return true;
        }
        let message = "this processor has no AVX2 and FMA: the AVX2 transpositions not run";
        assert!(
            std::env::var_os("TORQUED_ALLOW_MISSING_ISA").is_some(),
            "{message}; set TORQUED_ALLOW_MISSING_ISA=1 to accept that knowingly"
        );
        eprintln!("warning: {message} (accepted by TORQUED_ALLOW_MISSING_ISA)");
        false
    }

    #[test]
    fn every_input_value_lands_in_its_lane_and_non_finite_ones_are_marked() {
        if !runs_avx2() {
            return;
        }
        for stride in (1..=13).chain([14, 21]) {
            let block: Vec<f64> = (0..W * stride).map(|i| i as f64).collect();
            let mut lanes = vec![Lanes::splat(-1.0); stride + 2];
            let mut marks = Lanes::ZERO;
            // SAFETY: the processor has AVX2 and FMA (checked above).
            unsafe { rows_to_lanes(&block, stride, &mut lanes, &mut marks) };
            assert!(marks.0.iter().all(|m| *m == 0.0), "stride {stride}");
            for (f, field) in lanes.iter().enumerate() {
                for (l, value) in field.0.iter().enumerate() {
                    let expected = if f < stride {
                        (l * stride + f) as f64
                    } else {
                        -1.0
                    };
                    assert_eq!(*value, expected, "stride {stride}");
                }
            }
            for at in [0, W * stride - 1, W * stride / 2] {
                let mut bad = block.clone();
                bad[at] = f64::INFINITY;
                let mut marks = Lanes::ZERO;
                // SAFETY: as above.
                unsafe { rows_to_lanes(&bad, stride, &mut lanes, &mut marks) };
                assert!(
                    marks.0.iter().any(|m| m.is_nan()),
                    "stride {stride} at {at}"
                );
            }
        }
    }

    #[test]
    fn every_value_lands_in_its_row_and_non_finite_ones_are_marked() {
        if !runs_avx2() {
            return;
        }
        for width in (1..=13).chain([36, 49]) {
            let lanes: Vec<Lanes> = (0..width)
                .map(|f| Lanes(std::array::from_fn(|l| (100 * f + l) as f64)))
                .collect();
            let mut out = vec![MaybeUninit::new(-1.0); W * width];
            // SAFETY: the processor has AVX2 and FMA (checked above).
            let marks = unsafe { lanes_to_rows(&lanes, width, &mut out) };
            assert!(marks.0.iter().all(|m| *m == 0.0), "width {width}");
            for (i, value) in out.iter().enumerate() {
                // SAFETY: every value was initialised (to −1, then by the store).
                let value = unsafe { value.assume_init() };
                assert_eq!(
                    value,
                    (100 * (i % width) + i / width) as f64,
                    "width {width}"
                );
            }
            for (field, lane) in [(0, 0), (width - 1, 7), (width / 2, 3), (width - 1, 4)] {
                for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
                    let mut lanes = lanes.clone();
                    lanes[field].0[lane] = bad;
                    // SAFETY: as above.
                    let marks = unsafe { lanes_to_rows(&lanes, width, &mut out) };
                    assert!(
                        marks.0.iter().any(|m| m.is_nan()),
                        "width {width} {field} {lane}"
                    );
                }
            }
        }
    }
}
