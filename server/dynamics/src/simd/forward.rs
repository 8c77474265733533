//! Forward dynamics on a block of configurations, one per lane: nonlinear effects by the lane
//! Newton–Euler kernel, M(q) by the lane composite rigid body kernel, and a Cholesky
//! factorisation M = L Lᵀ with its two triangular solves written out for lanes (the same
//! method as the scalar path's nalgebra `Cholesky`, which works on one matrix at a time).

use super::data::SimdData;
use super::joint_terms::add_joint_terms;
use super::lanes::Lanes;
use super::rnea::rnea_block;
use crate::loads::Loads;
use crate::model::Model;

/// q̈ for the block held in `data.input` (`[q | q̇ | τ]`), into `data.tau`. Where M(q) is not
/// positive definite the lane's q̈ is NaN (a square root of a negative number), which the
/// block loop's finiteness check reports. `AVX2` as in `super::mass_matrix_block`.
#[inline(always)]
pub(crate) fn forward_block<const AVX2: bool>(model: &Model, loads: &Loads, data: &mut SimdData) {
    let n = model.dof();
    // The τ lanes move aside; Newton–Euler then runs at q̈ = 0, giving the nonlinear effects.
    data.rhs[..n].copy_from_slice(&data.input[2 * n..3 * n]);
    data.input[2 * n..3 * n].fill(Lanes::ZERO);
    rnea_block::<AVX2>(model, loads, data);
    add_joint_terms(model, loads, data);
    for (rhs, nle) in data.rhs[..n].iter_mut().zip(&data.tau[..n]) {
        *rhs = *rhs - *nle;
    }
    // Newton–Euler left cos q and sin q in `data.turns`.
    super::mass_matrix_block::<AVX2>(model, data, true);
    cholesky_solve(n, &mut data.mass, &mut data.rhs);
    data.tau[..n].copy_from_slice(&data.rhs[..n]);
}

/// Solves M x = b in every lane, in place: `mass` (n × n row-major, symmetric) is overwritten
/// by L in its lower triangle with 1 / L_jj on the diagonal; `b` becomes x.
#[inline(always)]
fn cholesky_solve(n: usize, mass: &mut [Lanes], b: &mut [Lanes]) {
    for j in 0..n {
        let mut diagonal = mass[j * n + j];
        for k in 0..j {
            let l = mass[j * n + k];
            diagonal = l.neg_mul_add(l, diagonal);
        }
        let inverse = Lanes::splat(1.0).zip(diagonal.map(f64::sqrt), |one, d| one / d);
        mass[j * n + j] = inverse;
        for i in j + 1..n {
            let mut value = mass[i * n + j];
            for k in 0..j {
                value = mass[i * n + k].neg_mul_add(mass[j * n + k], value);
            }
            mass[i * n + j] = value * inverse;
        }
    }
    // L y = b.
    for i in 0..n {
        let mut value = b[i];
        for k in 0..i {
            value = mass[i * n + k].neg_mul_add(b[k], value);
        }
        b[i] = value * mass[i * n + i];
    }
    // Lᵀ x = y.
    for i in (0..n).rev() {
        let mut value = b[i];
        for k in i + 1..n {
            value = mass[k * n + i].neg_mul_add(b[k], value);
        }
        b[i] = value * mass[i * n + i];
    }
}
