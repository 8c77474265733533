//! [`super::sin_cos_array`] of eight values on AVX2: the same operations in the same order, so
//! the same results to the bit, written on two 256-bit registers side by side, the quadrant's
//! swap taken by a blend. It exists because the compiler's form of the array loop on AVX2
//! keeps the eight lanes in memory between steps; its saving is small (the measurements are in
//! bench/history/journal.md).

#![cfg(target_arch = "x86_64")]

use std::arch::x86_64::*;

use super::{
    C1, C2, C3, C4, C5, C6, PIO2_HI, PIO2_LO, PIO2_MID, REDUCTION_LIMIT, ROUNDING_MAGIC, S1, S2,
    S3, S4, S5, S6, TWO_OVER_PI,
};

/// Two registers, one operation applied to both.
type Pair = [__m256d; 2];

#[inline]
#[target_feature(enable = "avx")]
fn splat(v: f64) -> __m256d {
    _mm256_set1_pd(v)
}

/// One step of Horner's rule: p z + k.
#[inline]
#[target_feature(enable = "avx,fma")]
fn horner(p: Pair, z: Pair, k: f64) -> Pair {
    let k = splat(k);
    [
        _mm256_fmadd_pd(z[0], p[0], k),
        _mm256_fmadd_pd(z[1], p[1], k),
    ]
}

/// sin x and cos x of eight values (see `sin_cos_array`) into `sin` and `cos`.
#[inline]
#[target_feature(enable = "avx2,fma,avx")]
pub(crate) fn sin_cos8(values: &[f64; 8], sin: &mut [f64; 8], cos: &mut [f64; 8]) {
    // SAFETY: unaligned loads of lanes 0–3 and 4–7 of an array of eight.
    let x: Pair = unsafe {
        [
            _mm256_loadu_pd(values.as_ptr()),
            _mm256_loadu_pd(values.as_ptr().add(4)),
        ]
    };
    let sign_bit = splat(-0.0);
    let limit = splat(REDUCTION_LIMIT);
    let over = x.map(|v| _mm256_cmp_pd::<_CMP_GT_OQ>(_mm256_andnot_pd(sign_bit, v), limit));
    let shifted = x.map(|v| _mm256_fmadd_pd(v, splat(TWO_OVER_PI), splat(ROUNDING_MAGIC)));
    let mut r = x;
    for (i, r) in r.iter_mut().enumerate() {
        let k = _mm256_sub_pd(shifted[i], splat(ROUNDING_MAGIC));
        *r = _mm256_fnmadd_pd(k, splat(PIO2_HI), *r);
        *r = _mm256_fnmadd_pd(k, splat(PIO2_MID), *r);
        *r = _mm256_fnmadd_pd(k, splat(PIO2_LO), *r);
    }
    let z = r.map(|v| _mm256_mul_pd(v, v));
    // The polynomials nested as in `sin_cos_array`, from the highest coefficient.
    let sin_poly = horner(
        horner(
            horner(horner(horner([splat(S6); 2], z, S5), z, S4), z, S3),
            z,
            S2,
        ),
        z,
        S1,
    );
    let cos_poly = horner(
        horner(
            horner(horner(horner([splat(C6); 2], z, C5), z, C4), z, C3),
            z,
            C2,
        ),
        z,
        C1,
    );
    for i in 0..2 {
        let sin_r = _mm256_fmadd_pd(_mm256_mul_pd(r[i], z[i]), sin_poly[i], r[i]);
        let cos_r = _mm256_fmadd_pd(
            _mm256_mul_pd(z[i], z[i]),
            cos_poly[i],
            _mm256_fmadd_pd(splat(-0.5), z[i], splat(1.0)),
        );
        // Bit 0 of the quadrant moved to the sign bit picks the swap; bits 1 of the quadrant
        // and of the quadrant plus one, moved to the sign bit, negate sin and cos.
        let quadrant = _mm256_castpd_si256(shifted[i]);
        let swap = _mm256_castsi256_pd(_mm256_slli_epi64::<63>(quadrant));
        let sin_sign = _mm256_and_pd(
            _mm256_castsi256_pd(_mm256_slli_epi64::<62>(quadrant)),
            sign_bit,
        );
        let cos_sign = _mm256_and_pd(
            _mm256_castsi256_pd(_mm256_slli_epi64::<62>(_mm256_add_epi64(
                quadrant,
                _mm256_set1_epi64x(1),
            ))),
            sign_bit,
        );
        let s = _mm256_xor_pd(_mm256_blendv_pd(sin_r, cos_r, swap), sin_sign);
        let c = _mm256_xor_pd(_mm256_blendv_pd(cos_r, sin_r, swap), cos_sign);
        // SAFETY: unaligned stores of lanes 4i..4i + 4 of arrays of eight (i < 2).
        unsafe {
            _mm256_storeu_pd(sin.as_mut_ptr().add(4 * i), s);
            _mm256_storeu_pd(cos.as_mut_ptr().add(4 * i), c);
        }
    }
    if _mm256_movemask_pd(_mm256_or_pd(over[0], over[1])) != 0 {
        for i in 0..8 {
            if values[i].abs() > REDUCTION_LIMIT {
                (sin[i], cos[i]) = values[i].sin_cos();
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn same_bits_as_the_array_form() {
        if !(std::arch::is_x86_feature_detected!("avx2")
            && std::arch::is_x86_feature_detected!("fma"))
        {
            let message = "this processor has no AVX2 and FMA: sin_cos8 not run";
            assert!(
                std::env::var_os("TORQUED_ALLOW_MISSING_ISA").is_some(),
                "{message}; set TORQUED_ALLOW_MISSING_ISA=1 to accept that knowingly"
            );
            eprintln!("warning: {message} (accepted by TORQUED_ALLOW_MISSING_ISA)");
            return;
        }
        let mut values = vec![
            0.0,
            -0.0,
            f64::NAN,
            f64::INFINITY,
            f64::NEG_INFINITY,
            1e5,
            -1e5,
            1.0000001e5,
            3e7,
            -3e7,
            f64::MIN_POSITIVE,
            1e-300,
        ];
        let mut x = -2000.0;
        while x < 2000.0 {
            values.push(x);
            x += 0.01371;
        }
        for k in -64..64 {
            values.push(k as f64 * std::f64::consts::FRAC_PI_4);
        }
        for chunk in values.chunks(8) {
            let mut lanes = [0.5; 8];
            lanes[..chunk.len()].copy_from_slice(chunk);
            let expected = crate::sincos::sin_cos_array(lanes);
            // SAFETY: the processor has AVX2 and FMA (checked above).
            let mut got = ([0.0; 8], [0.0; 8]);
            unsafe { sin_cos8(&lanes, &mut got.0, &mut got.1) };
            for i in 0..8 {
                if lanes[i].is_nan() {
                    assert!(got.0[i].is_nan() && got.1[i].is_nan());
                    continue;
                }
                assert_eq!(
                    got.0[i].to_bits(),
                    expected.0[i].to_bits(),
                    "sin {}",
                    lanes[i]
                );
                assert_eq!(
                    got.1[i].to_bits(),
                    expected.1[i].to_bits(),
                    "cos {}",
                    lanes[i]
                );
            }
        }
    }
}
