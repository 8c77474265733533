//! [`V3`]: a 3-vector of any [`Real`] — one configuration's (`V3<f64>`) or a lane block's
//! (`V3<Lanes>`, the default) — and its products with constant matrices of the model, the
//! vocabulary every recursion is written in. Every product is spelled as fused operations.

use std::ops::{Add, Sub};

use glam::{DMat3, DVec3};

use crate::real::Real;
use crate::simd::Lanes;

/// A 3-vector whose components are `T`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct V3<T = Lanes> {
    /// x component.
    pub x: T,
    /// y component.
    pub y: T,
    /// z component.
    pub z: T,
}

impl<T: Real> V3<T> {
    /// The zero vector.
    pub const ZERO: V3<T> = V3 {
        x: T::ZERO,
        y: T::ZERO,
        z: T::ZERO,
    };

    /// A constant vector in every element.
    #[inline(always)]
    pub fn splat(v: DVec3) -> V3<T> {
        V3 {
            x: T::splat(v.x),
            y: T::splat(v.y),
            z: T::splat(v.z),
        }
    }

    /// self × b.
    #[inline(always)]
    pub fn cross(self, b: V3<T>) -> V3<T> {
        V3 {
            x: self.y.mul_sub(b.z, self.z * b.y),
            y: self.z.mul_sub(b.x, self.x * b.z),
            z: self.x.mul_sub(b.y, self.y * b.x),
        }
    }

    /// acc + self × b, two fused operations per component.
    #[inline(always)]
    pub fn cross_add(self, b: V3<T>, acc: V3<T>) -> V3<T> {
        V3 {
            x: self.y.mul_add(b.z, self.z.neg_mul_add(b.y, acc.x)),
            y: self.z.mul_add(b.x, self.x.neg_mul_add(b.z, acc.y)),
            z: self.x.mul_add(b.y, self.y.neg_mul_add(b.x, acc.z)),
        }
    }

    /// self · s.
    #[inline(always)]
    pub fn times(self, s: T) -> V3<T> {
        V3 {
            x: self.x * s,
            y: self.y * s,
            z: self.z * s,
        }
    }

    /// acc + self · s.
    #[inline(always)]
    pub fn times_add(self, s: T, acc: V3<T>) -> V3<T> {
        V3 {
            x: self.x.mul_add(s, acc.x),
            y: self.y.mul_add(s, acc.y),
            z: self.z.mul_add(s, acc.z),
        }
    }

    /// Component `k` (0 = x, 1 = y, 2 = z). A reference, so that a run-time `k` selects an
    /// address and one vector load, not lane by lane.
    #[inline(always)]
    pub fn component(&self, k: usize) -> &T {
        match k {
            0 => &self.x,
            1 => &self.y,
            _ => &self.z,
        }
    }
}

impl<T: Real> Add for V3<T> {
    type Output = V3<T>;
    #[inline(always)]
    fn add(self, b: V3<T>) -> V3<T> {
        V3 {
            x: self.x + b.x,
            y: self.y + b.y,
            z: self.z + b.z,
        }
    }
}

impl<T: Real> Sub for V3<T> {
    type Output = V3<T>;
    #[inline(always)]
    fn sub(self, b: V3<T>) -> V3<T> {
        V3 {
            x: self.x - b.x,
            y: self.y - b.y,
            z: self.z - b.z,
        }
    }
}

/// mᵀ v for a constant matrix m.
#[inline(always)]
pub fn const_tr_mul<T: Real>(m: &DMat3, v: V3<T>) -> V3<T> {
    V3 {
        x: dot_const(m.x_axis, v),
        y: dot_const(m.y_axis, v),
        z: dot_const(m.z_axis, v),
    }
}

/// m v for a constant matrix m.
#[inline(always)]
pub fn const_mat_mul<T: Real>(m: &DMat3, v: V3<T>) -> V3<T> {
    V3 {
        x: dot_const(m.row(0), v),
        y: dot_const(m.row(1), v),
        z: dot_const(m.row(2), v),
    }
}

/// acc + m v for a constant matrix m (three fused operations per component).
#[inline(always)]
pub fn const_mat_mul_add<T: Real>(m: &DMat3, v: V3<T>, acc: V3<T>) -> V3<T> {
    V3 {
        x: dot_const_add(m.row(0), v, acc.x),
        y: dot_const_add(m.row(1), v, acc.y),
        z: dot_const_add(m.row(2), v, acc.z),
    }
}

/// a · v for a constant a: one multiply, two fused operations.
#[inline(always)]
fn dot_const<T: Real>(a: DVec3, v: V3<T>) -> T {
    v.z.mul_add(T::splat(a.z), v.y.mul_add(T::splat(a.y), v.x.scale(a.x)))
}

/// acc + a · v for a constant a: three fused operations.
#[inline(always)]
fn dot_const_add<T: Real>(a: DVec3, v: V3<T>, acc: T) -> T {
    v.z.mul_add(
        T::splat(a.z),
        v.y.mul_add(T::splat(a.y), v.x.mul_add(T::splat(a.x), acc)),
    )
}
