//! Lane types: `W` f64 values, one per configuration, with element-wise arithmetic written as
//! plain loops over fixed-size arrays. Inlined into a function compiled for AVX-512 each
//! operation is one instruction on a zmm register; for AVX2 two on ymm; otherwise scalar.

use std::ops::{Add, Mul, Neg, Sub};

/// Configurations per block.
pub const W: usize = 8;

/// `W` values, one per configuration of a block: the number type of the lane kernels.
#[derive(Debug, Clone, Copy, PartialEq)]
#[repr(C, align(64))]
pub struct Lanes(pub [f64; W]);

impl Lanes {
    /// 0 in every lane.
    pub const ZERO: Lanes = Lanes([0.0; W]);

    /// `v` in every lane.
    #[inline(always)]
    pub fn splat(v: f64) -> Lanes {
        Lanes([v; W])
    }

    /// `f` of every lane.
    #[inline(always)]
    pub fn map(self, f: impl Fn(f64) -> f64) -> Lanes {
        let mut out = self.0;
        for v in &mut out {
            *v = f(*v);
        }
        Lanes(out)
    }

    /// `f` of every pair of lanes.
    #[inline(always)]
    pub fn zip(self, other: Lanes, f: impl Fn(f64, f64) -> f64) -> Lanes {
        let mut out = self.0;
        for (o, b) in out.iter_mut().zip(other.0) {
            *o = f(*o, b);
        }
        Lanes(out)
    }

    /// self · b + c (fused where the target has FMA).
    #[inline(always)]
    pub fn mul_add(self, b: Lanes, c: Lanes) -> Lanes {
        let mut out = [0.0; W];
        for i in 0..W {
            out[i] = self.0[i].mul_add(b.0[i], c.0[i]);
        }
        Lanes(out)
    }

    /// self · b − c.
    #[inline(always)]
    pub fn mul_sub(self, b: Lanes, c: Lanes) -> Lanes {
        self.mul_add(b, -c)
    }

    /// c − self · b.
    #[inline(always)]
    pub fn neg_mul_add(self, b: Lanes, c: Lanes) -> Lanes {
        (-self).mul_add(b, c)
    }

    /// self · s.
    #[inline(always)]
    pub fn scale(self, s: f64) -> Lanes {
        self.map(|v| v * s)
    }
}

impl Add for Lanes {
    type Output = Lanes;
    #[inline(always)]
    fn add(self, b: Lanes) -> Lanes {
        self.zip(b, |x, y| x + y)
    }
}

impl Sub for Lanes {
    type Output = Lanes;
    #[inline(always)]
    fn sub(self, b: Lanes) -> Lanes {
        self.zip(b, |x, y| x - y)
    }
}

impl Mul for Lanes {
    type Output = Lanes;
    #[inline(always)]
    fn mul(self, b: Lanes) -> Lanes {
        self.zip(b, |x, y| x * y)
    }
}

impl crate::real::Real for Lanes {
    const ZERO: Lanes = Lanes::ZERO;
    const ONE: Lanes = Lanes([1.0; W]);

    #[inline(always)]
    fn splat(value: f64) -> Lanes {
        Lanes::splat(value)
    }

    #[inline(always)]
    fn mul_add(self, b: Lanes, c: Lanes) -> Lanes {
        Lanes::mul_add(self, b, c)
    }

    #[inline(always)]
    fn neg_mul_add(self, b: Lanes, c: Lanes) -> Lanes {
        Lanes::neg_mul_add(self, b, c)
    }

    #[inline(always)]
    fn positive_recip(self) -> Lanes {
        // A select per lane, no branch.
        self.map(|x| if x > 0.0 { 1.0 / x } else { f64::NAN })
    }

    #[inline(always)]
    fn scale(self, s: f64) -> Lanes {
        Lanes::scale(self, s)
    }

    #[inline(always)]
    fn mul_sub(self, b: Lanes, c: Lanes) -> Lanes {
        Lanes::mul_sub(self, b, c)
    }

    #[inline(always)]
    fn sin_cos(self) -> (Lanes, Lanes) {
        lanes_sin_cos(self)
    }

    #[inline(always)]
    fn map(self, f: impl Fn(f64) -> f64) -> Lanes {
        Lanes::map(self, f)
    }
}

impl Neg for Lanes {
    type Output = Lanes;
    #[inline(always)]
    fn neg(self) -> Lanes {
        self.map(|x| -x)
    }
}

/// (sin x, cos x) of every lane (see `crate::sincos`).
#[inline(always)]
pub fn lanes_sin_cos(x: Lanes) -> (Lanes, Lanes) {
    let (s, c) = crate::sincos::sin_cos_array(x.0);
    (Lanes(s), Lanes(c))
}
