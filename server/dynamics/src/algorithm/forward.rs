//! Forward dynamics q̈ = M(q)⁻¹ (τ − C(q, q̇) q̇ − g(q)): the mass matrix by the composite rigid
//! body algorithm, the nonlinear effects by Newton–Euler, and nalgebra's Cholesky
//! factorisation for the solve. For the arms and legs torqued serves (n ≤ ~30) the O(n³)
//! factorisation costs less than the articulated-body algorithm's extra passes (see the
//! benchmarks); [`solve_mass_matrix`] exposes the solve itself.
//!
//! Allocation-free: the factorisation works in the workspace's own n × n matrix, which is
//! moved into nalgebra's `Cholesky` and back.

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
/// definite (then `b` is zeroed).
pub fn solve_mass_matrix(mass: &mut DMatrix<f64>, b: &mut DVector<f64>) -> bool {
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

/// [`solve_mass_matrix`] with the right-hand side in a slice, through the workspace's vector;
/// for n ≤ 8 with nalgebra's fixed-size factorisation (unrolled: it took about a quarter of a
/// single Panda forward dynamics in the dynamic-size form, see the benchmarks).
fn solve_in_place(mass: &mut DMatrix<f64>, rhs: &mut DVector<f64>, b: &mut [f64]) -> bool {
    macro_rules! fixed {
        ($($n:literal)*) => {
            match b.len() {
                $($n => return solve_fixed::<$n>(mass.as_mut_slice(), b),)*
                _ => {}
            }
        };
    }
    fixed!(1 2 3 4 5 6 7 8);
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
