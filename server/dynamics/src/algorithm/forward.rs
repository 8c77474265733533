//! Forward dynamics q̈ = M(q)⁻¹ (τ − C(q, q̇) q̇ − g(q)): the mass matrix by the composite rigid
//! body algorithm, the nonlinear effects by Newton–Euler, and nalgebra's Cholesky
//! factorisation for the solve. For the arms and legs torqued serves (n ≤ ~30) the O(n³)
//! factorisation costs less than the articulated-body algorithm's extra passes (see the
//! benchmarks); [`solve_mass_matrix`] exposes the solve itself.
//!
//! Allocation-free: the factorisation works in the workspace's own n × n matrix, which is
//! moved into nalgebra's `Cholesky` and back (for n ≤ 8: copied into a fixed-size matrix on
//! the stack and the factor copied back).

use nalgebra::{Cholesky, DMatrix, DVector, Dyn, SMatrix, SVector};

use super::crba::mass_matrix_unchecked;
use super::data::Data;
use super::input::{check_call, InputError};
use super::nle::nonlinear_effects_loaded_unchecked;
use crate::loads::Loads;
use crate::model::Model;

/// q̈ (rad/s², m/s²) that the torques τ (N·m, N) produce at (q, q̇).
pub fn forward_dynamics(
    model: &Model,
    data: &mut Data,
    q: &[f64],
    qd: &[f64],
    tau: &[f64],
    qdd: &mut [f64],
) -> Result<(), InputError> {
    forward_dynamics_with_loads(model, data, q, qd, tau, &Loads::NONE, qdd)
}

/// [`forward_dynamics`] with the external wrenches and friction switch of `loads`: the motion
/// under τ while the wrenches act.
pub fn forward_dynamics_with_loads(
    model: &Model,
    data: &mut Data,
    q: &[f64],
    qd: &[f64],
    tau: &[f64],
    loads: &Loads,
    qdd: &mut [f64],
) -> Result<(), InputError> {
    check_call(
        model,
        data,
        &[("q", q), ("qd", qd), ("tau", tau)],
        Some(("qdd", qdd.len())),
    )?;
    if !forward_dynamics_loaded_unchecked(model, data, q, qd, tau, loads, qdd) {
        return Err(InputError::NotPositiveDefinite);
    }
    super::input::check_result(qdd)
}

/// The kernel behind [`forward_dynamics`]; same contract as `rnea_unchecked`. Returns false
/// (and leaves `qdd` zero) if M(q) is not positive definite.
pub fn forward_dynamics_unchecked(
    model: &Model,
    data: &mut Data,
    q: &[f64],
    qd: &[f64],
    tau: &[f64],
    qdd: &mut [f64],
) -> bool {
    forward_dynamics_loaded_unchecked(model, data, q, qd, tau, &Loads::NONE, qdd)
}

/// The kernel behind [`forward_dynamics_with_loads`]; same contract as
/// [`forward_dynamics_unchecked`].
pub fn forward_dynamics_loaded_unchecked(
    model: &Model,
    data: &mut Data,
    q: &[f64],
    qd: &[f64],
    tau: &[f64],
    loads: &Loads,
    qdd: &mut [f64],
) -> bool {
    let n = model.dof();
    let qdd = &mut qdd[..n];
    // qdd holds the right-hand side τ − nle until the solve overwrites it.
    nonlinear_effects_loaded_unchecked(model, data, q, qd, loads, qdd);
    for (rhs, &t) in qdd.iter_mut().zip(&tau[..n]) {
        *rhs = t - *rhs;
    }
    let mut mass = std::mem::replace(&mut data.mass, DMatrix::zeros(0, 0));
    mass_matrix_unchecked(model, data, q, mass.as_mut_slice());
    let solved = solve_in_place(&mut mass, &mut data.rhs, qdd);
    data.mass = mass;
    solved
}

/// Solves M x = b for x, in place in `b`, with M(q)'s Cholesky factor: `mass` is overwritten
/// (its lower triangle holds the factor afterwards). Returns false if M is not positive
/// definite (then `b` is zeroed). For n ≤ 8 with nalgebra's fixed-size factorisation
/// (unrolled; with the dynamic-size one, the scalar batch loop it was inlined into took about a
/// quarter of a Panda forward dynamics, bench/history/journal.md §8e), the dynamic-size one
/// above.
pub fn solve_mass_matrix(mass: &mut DMatrix<f64>, b: &mut DVector<f64>) -> bool {
    if mass.is_square() && b.len() == mass.nrows() {
        macro_rules! fixed {
            ($($n:literal)*) => {
                match b.len() {
                    $($n => return solve_fixed::<$n>(mass.as_mut_slice(), b.as_mut_slice()),)*
                    _ => {}
                }
            };
        }
        fixed!(1 2 3 4 5 6 7 8);
    }
    let matrix = std::mem::replace(mass, DMatrix::zeros(0, 0));
    let n = matrix.nrows();
    match Cholesky::<f64, Dyn>::new(matrix) {
        Some(factor) => {
            factor.solve_mut(b);
            *mass = factor.unpack();
            true
        }
        None => {
            // The matrix went into the failed factorisation; give the caller an n × n again.
            *mass = DMatrix::zeros(n, n);
            b.fill(0.0);
            false
        }
    }
}

/// [`solve_mass_matrix`] with the right-hand side in a slice, through the workspace's vector.
fn solve_in_place(mass: &mut DMatrix<f64>, rhs: &mut DVector<f64>, b: &mut [f64]) -> bool {
    rhs.as_mut_slice().copy_from_slice(b);
    let solved = solve_mass_matrix(mass, rhs);
    b.copy_from_slice(rhs.as_slice());
    solved
}

/// [`solve_mass_matrix`] for an N × N matrix (column-major in `mass`, as nalgebra keeps it)
/// and the right-hand side `b`, both overwritten in the same way.
fn solve_fixed<const N: usize>(mass: &mut [f64], b: &mut [f64]) -> bool {
    let matrix = SMatrix::<f64, N, N>::from_column_slice(mass);
    match Cholesky::new(matrix) {
        Some(factor) => {
            let mut x = SVector::<f64, N>::from_column_slice(b);
            factor.solve_mut(&mut x);
            b.copy_from_slice(x.as_slice());
            mass.copy_from_slice(factor.unpack().as_slice());
            true
        }
        None => {
            mass.fill(0.0);
            b.fill(0.0);
            false
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A symmetric positive definite n × n matrix: AᵀA + n I for a fixed A.
    fn spd(n: usize) -> DMatrix<f64> {
        let a = DMatrix::from_fn(n, n, |i, j| ((i * 7 + j * 3) % 5) as f64 - 2.0);
        a.transpose() * &a + DMatrix::identity(n, n) * n as f64
    }

    #[test]
    fn fixed_and_dynamic_solves_agree_with_a_direct_solve() {
        // n ≤ 8 takes the fixed-size factorisation, larger n the dynamic-size one.
        for n in [1, 3, 7, 8, 9, 12] {
            let m = spd(n);
            let b: Vec<f64> = (0..n).map(|i| i as f64 - 1.5).collect();
            let expected = m
                .clone()
                .lu()
                .solve(&DVector::from_column_slice(&b))
                .unwrap();
            let (mut mass, mut rhs, mut x) = (m.clone(), DVector::zeros(n), b.clone());
            assert!(solve_in_place(&mut mass, &mut rhs, &mut x), "n = {n}");
            for (got, want) in x.iter().zip(expected.iter()) {
                assert!((got - want).abs() <= 1e-12 * want.abs().max(1.0), "n = {n}");
            }
            // The factor is left in the lower triangle: L Lᵀ = M.
            let l = mass.lower_triangle();
            assert!(
                (&l * l.transpose() - &m).abs().max() <= 1e-10 * m.abs().max(),
                "n = {n}"
            );
        }
    }

    #[test]
    fn a_matrix_that_is_not_positive_definite_is_reported_and_zeroes_the_solution() {
        for n in [3, 9] {
            let mut m = spd(n);
            m[(1, 1)] = -1.0;
            let (mut rhs, mut x) = (DVector::zeros(n), vec![1.0; n]);
            assert!(!solve_in_place(&mut m, &mut rhs, &mut x), "n = {n}");
            assert!(x.iter().all(|v| *v == 0.0), "n = {n}");
            assert_eq!(m.shape(), (n, n));
        }
    }
}
