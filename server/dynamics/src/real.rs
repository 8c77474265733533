//! [`Real`]: the number type the generic algorithms are written over. `f64` is one
//! configuration; a lane vector (`simd::Lanes`) holds one value per configuration of a block,
//! and the same text then computes every configuration of the block at once.
//!
//! Only what an algorithm needs of its numbers is here: arithmetic, a fused multiply-add, sin
//! and cos, a reciprocal, an element-wise map (for what has a branch, such as
//! Coulomb friction's sign), and a positivity test that marks a value as failed (NaN) where a
//! scalar algorithm would branch: a lane cannot take a branch of its own.

use std::ops::{Add, Mul, Neg, Sub};

/// A real number, or a vector of them computed element-wise.
pub trait Real:
    Copy + Add<Output = Self> + Sub<Output = Self> + Mul<Output = Self> + Neg<Output = Self>
{
    /// Zero in every element.
    const ZERO: Self;
    /// One in every lane.
    const ONE: Self;
    /// The same value in every element.
    fn splat(value: f64) -> Self;
    /// self · s for a constant s.
    #[inline(always)]
    fn scale(self, s: f64) -> Self {
        self * Self::splat(s)
    }
    /// self · b + c; fused where the code is compiled for a processor with FMA.
    fn mul_add(self, b: Self, c: Self) -> Self;
    /// c − self · b.
    #[inline(always)]
    fn neg_mul_add(self, b: Self, c: Self) -> Self {
        (-self).mul_add(b, c)
    }
    /// self · b − c.
    #[inline(always)]
    fn mul_sub(self, b: Self, c: Self) -> Self {
        self.mul_add(b, -c)
    }
    /// (sin self, cos self), by `crate::sincos`'s method.
    fn sin_cos(self) -> (Self, Self);
    /// `f` applied to every element.
    fn map(self, f: impl Fn(f64) -> f64) -> Self;
    /// 1 / self, NaN where self is not strictly positive (a pivot of a factorisation that
    /// is not positive definite).
    fn positive_recip(self) -> Self;
}

impl Real for f64 {
    const ZERO: f64 = 0.0;
    const ONE: f64 = 1.0;

    #[inline(always)]
    fn splat(value: f64) -> f64 {
        value
    }

    #[inline(always)]
    fn mul_add(self, b: f64, c: f64) -> f64 {
        // `f64::mul_add` is a library call unless FMA is enabled at build time; the scalar
        // algorithms are compiled for the baseline instruction set.
        self * b + c
    }

    #[inline(always)]
    fn positive_recip(self) -> f64 {
        if self > 0.0 {
            1.0 / self
        } else {
            f64::NAN
        }
    }

    #[inline(always)]
    fn sin_cos(self) -> (f64, f64) {
        crate::sincos::sin_cos_one(self)
    }

    #[inline(always)]
    fn map(self, f: impl Fn(f64) -> f64) -> f64 {
        f(self)
    }
}
