//! Lane types: `W` f64 values, one per configuration, with element-wise arithmetic written as
//! plain loops over fixed-size arrays. Inlined into a function compiled for AVX-512 each
//! operation is one instruction on a zmm register; for AVX2 two on ymm; otherwise scalar.

use std::ops::{Add, Div, Mul, Neg, Sub};

/// Configurations per block.
pub const W: usize = 8;

#[derive(Debug, Clone, Copy, PartialEq)]
#[repr(C, align(64))]
pub struct Lanes(pub [f64; W]);

impl Lanes {
    pub const ZERO: Lanes = Lanes([0.0; W]);

    #[inline(always)]
    pub fn splat(v: f64) -> Lanes {
        Lanes([v; W])
    }

    #[inline(always)]
    pub fn map(self, f: impl Fn(f64) -> f64) -> Lanes {
        let mut out = self.0;
        for v in &mut out {
            *v = f(*v);
        }
        Lanes(out)
    }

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

impl Div for Lanes {
    type Output = Lanes;
    #[inline(always)]
    fn div(self, b: Lanes) -> Lanes {
        self.zip(b, |x, y| x / y)
    }
}

impl crate::real::Real for Lanes {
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
    fn sqrt(self) -> Lanes {
        self.map(f64::sqrt)
    }
}

impl Neg for Lanes {
    type Output = Lanes;
    #[inline(always)]
    fn neg(self) -> Lanes {
        self.map(|x| -x)
    }
}

/// A 3-vector per lane.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct V3 {
    pub x: Lanes,
    pub y: Lanes,
    pub z: Lanes,
}

impl V3 {
    pub const ZERO: V3 = V3 {
        x: Lanes::ZERO,
        y: Lanes::ZERO,
        z: Lanes::ZERO,
    };

    #[inline(always)]
    pub fn splat(v: glam::DVec3) -> V3 {
        V3 {
            x: Lanes::splat(v.x),
            y: Lanes::splat(v.y),
            z: Lanes::splat(v.z),
        }
    }

    #[inline(always)]
    pub fn cross(self, b: V3) -> V3 {
        V3 {
            x: self.y.mul_sub(b.z, self.z * b.y),
            y: self.z.mul_sub(b.x, self.x * b.z),
            z: self.x.mul_sub(b.y, self.y * b.x),
        }
    }

    /// acc + self × b, two fused operations per component.
    #[inline(always)]
    pub fn cross_add(self, b: V3, acc: V3) -> V3 {
        V3 {
            x: self.y.mul_add(b.z, self.z.neg_mul_add(b.y, acc.x)),
            y: self.z.mul_add(b.x, self.x.neg_mul_add(b.z, acc.y)),
            z: self.x.mul_add(b.y, self.y.neg_mul_add(b.x, acc.z)),
        }
    }

    /// Component `k` (0 = x, 1 = y, 2 = z). A reference, so that a run-time `k` selects an
    /// address and one vector load, not lane by lane.
    #[inline(always)]
    pub fn component(&self, k: usize) -> &Lanes {
        match k {
            0 => &self.x,
            1 => &self.y,
            _ => &self.z,
        }
    }
}

impl Add for V3 {
    type Output = V3;
    #[inline(always)]
    fn add(self, b: V3) -> V3 {
        V3 {
            x: self.x + b.x,
            y: self.y + b.y,
            z: self.z + b.z,
        }
    }
}

/// mᵀ v for a constant matrix m.
#[inline(always)]
pub fn const_tr_mul(m: &glam::DMat3, v: V3) -> V3 {
    V3 {
        x: dot_const(m.x_axis, v),
        y: dot_const(m.y_axis, v),
        z: dot_const(m.z_axis, v),
    }
}

/// m v for a constant matrix m.
#[inline(always)]
pub fn const_mat_mul(m: &glam::DMat3, v: V3) -> V3 {
    V3 {
        x: dot_const(m.row(0), v),
        y: dot_const(m.row(1), v),
        z: dot_const(m.row(2), v),
    }
}

/// acc + m v for a constant matrix m (three fused operations per component).
#[inline(always)]
pub fn const_mat_mul_add(m: &glam::DMat3, v: V3, acc: V3) -> V3 {
    V3 {
        x: dot_const_add(m.row(0), v, acc.x),
        y: dot_const_add(m.row(1), v, acc.y),
        z: dot_const_add(m.row(2), v, acc.z),
    }
}

/// a · v for a constant a: one multiply, two fused operations.
#[inline(always)]
fn dot_const(a: glam::DVec3, v: V3) -> Lanes {
    v.z.mul_add(
        Lanes::splat(a.z),
        v.y.mul_add(Lanes::splat(a.y), v.x.scale(a.x)),
    )
}

/// acc + a · v for a constant a: three fused operations.
#[inline(always)]
fn dot_const_add(a: glam::DVec3, v: V3, acc: Lanes) -> Lanes {
    v.z.mul_add(
        Lanes::splat(a.z),
        v.y.mul_add(Lanes::splat(a.y), v.x.mul_add(Lanes::splat(a.x), acc)),
    )
}

/// (sin x, cos x) of every lane (see `crate::sincos`).
#[inline(always)]
pub fn lanes_sin_cos(x: Lanes) -> (Lanes, Lanes) {
    let (s, c) = crate::sincos::sin_cos_array(x.0);
    (Lanes(s), Lanes(c))
}
