//! [`Real`]: the number type the generic algorithms are written over. `f64` is one
//! configuration; a lane vector (`simd::Lanes`) holds one value per configuration of a block,
//! and the same text then computes every configuration of the block at once.
//!
//! Only what an algorithm needs of its numbers is here: arithmetic, a fused multiply-add, a
//! reciprocal, a square root, and a positivity test that marks a value as failed (NaN) where
//! a scalar algorithm would branch: a lane cannot take a branch of its own.

use std::ops::{Add, Div, Mul, Neg, Sub};

/// A real number, or a vector of them computed element-wise.
pub trait Real:
    Copy
    + Add<Output = Self>
    + Sub<Output = Self>
    + Mul<Output = Self>
    + Div<Output = Self>
    + Neg<Output = Self>
{
    /// The same value in every element.
    fn splat(value: f64) -> Self;
    /// self · b + c; fused where the code is compiled for a processor with FMA.
    fn mul_add(self, b: Self, c: Self) -> Self;
    /// c − self · b.
    #[inline(always)]
    fn neg_mul_add(self, b: Self, c: Self) -> Self {
        (-self).mul_add(b, c)
    }
    /// 1 / self, NaN where self is not strictly positive (a pivot of a factorisation that
    /// is not positive definite).
    fn positive_recip(self) -> Self;
    /// √self.
    fn sqrt(self) -> Self;
}

impl Real for f64 {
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
    fn sqrt(self) -> f64 {
        f64::sqrt(self)
    }
}
