//! sin and cos, for one value (the scalar kernels) and for every lane of an array at once
//! (the lane kernels), by one method, branch-free in the array form (so it vectorises): Cody–Waite reduction
//! by π/2 in three parts, then the classic minimax polynomials (as in fdlibm's kernels) on
//! [−π/4, π/4] and a quadrant swap. Accurate to a few ulp for |x| ≤ 1e5; larger lanes fall
//! back to the standard library.

// The coefficients are written with all the digits they were published with.
#![allow(clippy::excessive_precision)]

pub(crate) mod avx2;

const TWO_OVER_PI: f64 = std::f64::consts::FRAC_2_PI;
// π/2 split so that k · PIO2_HI is exact for |k| < 2^20.
const PIO2_HI: f64 = 1.570_796_326_734_125_614_17;
const PIO2_MID: f64 = 6.077_100_506_303_965_976_60e-11;
const PIO2_LO: f64 = 2.022_266_248_795_950_631_54e-21;

const S1: f64 = -1.666_666_666_666_663_243_48e-01;
const S2: f64 = 8.333_333_333_322_489_461_24e-03;
const S3: f64 = -1.984_126_982_985_794_931_34e-04;
const S4: f64 = 2.755_731_370_707_006_767_89e-06;
const S5: f64 = -2.505_076_025_340_686_341_95e-08;
const S6: f64 = 1.589_690_995_211_550_102_21e-10;

const C1: f64 = 4.166_666_666_666_660_190_37e-02;
const C2: f64 = -1.388_888_888_887_410_957_49e-03;
const C3: f64 = 2.480_158_728_947_672_941_78e-05;
const C4: f64 = -2.755_731_435_139_066_330_35e-07;
const C5: f64 = 2.087_572_321_298_174_827_90e-09;
const C6: f64 = -1.135_964_755_778_819_482_65e-11;

/// Largest |x| the reduction handles to full accuracy.
const REDUCTION_LIMIT: f64 = 1e5;

/// (sin x, cos x) of one value, by the same method as the lane version (unfused, so it may differ in the last bit).
#[inline(always)]
pub fn sin_cos_one(x: f64) -> (f64, f64) {
    if x.abs() > REDUCTION_LIMIT {
        return x.sin_cos();
    }
    // No mul_add here: without FMA hardware enabled at build time it is a library call.
    let shifted = x * TWO_OVER_PI + ROUNDING_MAGIC;
    let k = shifted - ROUNDING_MAGIC;
    let quadrant = shifted.to_bits();
    let r = ((x - k * PIO2_HI) - k * PIO2_MID) - k * PIO2_LO;
    let z = r * r;
    let sin_r = r + r * z * (S1 + z * (S2 + z * (S3 + z * (S4 + z * (S5 + z * S6)))));
    let cos_r = 1.0 - 0.5 * z + z * z * (C1 + z * (C2 + z * (C3 + z * (C4 + z * (C5 + z * C6)))));
    // The quadrant applied with bit masks, as in the array form: with q of a moving robot the
    // quadrant is as good as random, and branches on it would be mispredicted half the time.
    let swap = 0u64.wrapping_sub(quadrant & 1);
    let (sin_bits, cos_bits) = (sin_r.to_bits(), cos_r.to_bits());
    let s = (sin_bits & !swap) | (cos_bits & swap);
    let c = (cos_bits & !swap) | (sin_bits & swap);
    (
        f64::from_bits(s ^ ((quadrant & 2) << 62)),
        f64::from_bits(c ^ ((quadrant.wrapping_add(1) & 2) << 62)),
    )
}

/// 1.5 · 2^52: adding it rounds to an integer that then sits in the low mantissa bits.
const ROUNDING_MAGIC: f64 = 6_755_399_441_055_744.0;

/// (sin x, cos x) of every element. The quadrant is read from the mantissa bits of a rounded
/// value and applied with bit masks, so the loop vectorises with no branch and no float→int
/// conversion.
#[inline(always)]
pub fn sin_cos_array<const N: usize>(x: [f64; N]) -> ([f64; N], [f64; N]) {
    let mut s = [0.0; N];
    let mut c = [0.0; N];
    let mut over = [0u64; N];
    for i in 0..N {
        let xi = x[i];
        over[i] = u64::from(xi.abs() > REDUCTION_LIMIT);
        let shifted = xi.mul_add(TWO_OVER_PI, ROUNDING_MAGIC);
        let k = shifted - ROUNDING_MAGIC;
        let quadrant = shifted.to_bits();
        let r = (-k).mul_add(PIO2_LO, (-k).mul_add(PIO2_MID, (-k).mul_add(PIO2_HI, xi)));
        let z = r * r;
        let sin_poly = z.mul_add(
            z.mul_add(z.mul_add(z.mul_add(z.mul_add(S6, S5), S4), S3), S2),
            S1,
        );
        let sin_r = (r * z).mul_add(sin_poly, r);
        let cos_poly = z.mul_add(
            z.mul_add(z.mul_add(z.mul_add(z.mul_add(C6, C5), C4), C3), C2),
            C1,
        );
        let cos_r = (z * z).mul_add(cos_poly, (-0.5f64).mul_add(z, 1.0));
        // Odd quadrants swap sin and cos; quadrants 2, 3 negate sin, 1, 2 negate cos.
        let swap = 0u64.wrapping_sub(quadrant & 1);
        let (sin_bits, cos_bits) = (sin_r.to_bits(), cos_r.to_bits());
        let si = (sin_bits & !swap) | (cos_bits & swap);
        let ci = (cos_bits & !swap) | (sin_bits & swap);
        s[i] = f64::from_bits(si ^ ((quadrant & 2) << 62));
        c[i] = f64::from_bits(ci ^ ((quadrant.wrapping_add(1) & 2) << 62));
    }
    if over.iter().fold(0, |a, b| a | b) != 0 {
        for i in 0..N {
            if x[i].abs() > REDUCTION_LIMIT {
                (s[i], c[i]) = x[i].sin_cos();
            }
        }
    }
    (s, c)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn matches_the_standard_library() {
        let mut worst: f64 = 0.0;
        let mut x = -1000.0;
        while x < 1000.0 {
            let lanes: [f64; 8] = std::array::from_fn(|i| x + i as f64 * 0.0137);
            let (s, c) = sin_cos_array(lanes);
            for i in 0..8 {
                let (es, ec) = lanes[i].sin_cos();
                worst = worst.max((s[i] - es).abs()).max((c[i] - ec).abs());
                // The scalar version rounds differently (no fused operations).
                let (s1, c1) = sin_cos_one(lanes[i]);
                assert!((s1 - s[i]).abs() < 4e-16 && (c1 - c[i]).abs() < 4e-16);
            }
            x += 0.0991;
        }
        assert!(worst < 4e-16, "worst abs error {worst:e}");
        let (s, c) = sin_cos_array([3.0e7; 8]);
        assert_eq!((s[0], c[0]), 3.0e7f64.sin_cos());
    }
}
