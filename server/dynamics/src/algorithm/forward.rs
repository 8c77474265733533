//! Forward dynamics q̈ = M(q)⁻¹ (τ − C(q, q̇) q̇ − g(q)): the mass matrix by the composite rigid
//! body algorithm, the nonlinear effects by Newton–Euler, and the solve by the factorisation
//! M = U D Uᵀ that the tree's branches make sparse ([`super::tree_ldl`], the same text the lane
//! kernels run). [`solve_mass_matrix`] exposes the solve itself.
//!
//! Allocation-free: the factorisation works in the workspace's own n × n matrix.

use nalgebra::{DMatrix, DVector};

use super::aba::articulated_body;
use super::crba::mass_matrix_unchecked;
use super::data::Data;
use super::input::{check_call, InputError};
use super::nle::nonlinear_effects_loaded_unchecked;
use super::rnea::update_cos_sin;
use super::tree_ldl;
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
    if model.plan().forward_methods().one == ForwardMethod::ArticulatedBody {
        return by_articulated_body(model, data, q, qd, tau, loads, qdd);
    }
    // qdd holds the right-hand side τ − nle until the solve overwrites it.
    nonlinear_effects_loaded_unchecked(model, data, q, qd, loads, qdd);
    for (rhs, &t) in qdd.iter_mut().zip(&tau[..n]) {
        *rhs = t - *rhs;
    }
    // The workspace's matrix moves out for the calls (a pointer swap, no copy).
    let mut mass = std::mem::take(&mut data.work.mass);
    mass_matrix_unchecked(model, data, q, &mut mass);
    let solved = solve_in_place(model, data, &mut mass, qdd);
    data.work.mass = mass;
    solved
}

/// How forward dynamics is computed for a model (chosen when its plan is built).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ForwardMethod {
    /// The articulated-body algorithm (`algorithm::aba`): O(n) on any tree.
    ArticulatedBody,
    /// M(q) by the composite rigid body algorithm, then its tree-sparse factorisation.
    FactorisedMassMatrix,
}

/// The method of one configuration and of lane blocks.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ForwardMethods {
    /// One configuration at a time (`f64`).
    pub one: ForwardMethod,
    /// Lane blocks of a batch.
    pub lanes: ForwardMethod,
}

/// [`forward_dynamics_loaded_unchecked`] by the articulated-body algorithm.
fn by_articulated_body(
    model: &Model,
    data: &mut Data,
    q: &[f64],
    qd: &[f64],
    tau: &[f64],
    loads: &Loads,
    qdd: &mut [f64],
) -> bool {
    let (n, nq) = (model.dof(), model.nq());
    let work = &mut data.work;
    work.input[..nq].copy_from_slice(&q[..nq]);
    work.input[nq..nq + n].copy_from_slice(&qd[..n]);
    work.input[nq + n..nq + 2 * n].copy_from_slice(&tau[..n]);
    update_cos_sin(model, work);
    articulated_body(model, loads, work);
    if !work.tau[..n].iter().all(|v| v.is_finite()) {
        qdd.fill(0.0);
        return false;
    }
    qdd.copy_from_slice(&work.tau[..n]);
    true
}

/// Solves M x = b for x, in place in `b`, with the factor U D Uᵀ of M(q) (the mass matrix of
/// `model`, n × n: every entry off the tree's pattern is ignored). `mass` is overwritten: its
/// diagonal holds D afterwards and, below it, entry (i, j) holds U's entry (j, i) (the
/// factorisation reads nalgebra's column-major storage as the rows of the symmetric M).
/// Returns false if M is not positive definite (then `b` is zeroed). Checks the shapes and that `data` fits the model.
pub fn solve_mass_matrix(
    model: &Model,
    data: &mut Data,
    mass: &mut DMatrix<f64>,
    b: &mut DVector<f64>,
) -> Result<bool, InputError> {
    let n = model.dof();
    let (rows, cols) = mass.shape();
    if (rows, cols) != (n, n) {
        return Err(InputError::WrongShape {
            field: "M",
            rows,
            cols,
            dof: n,
        });
    }
    check_call(model, data, &[("b", b.as_slice())], None)?;
    // M is symmetric: nalgebra's column-major storage reads as row-major.
    Ok(solve_in_place(
        model,
        data,
        mass.as_mut_slice(),
        b.as_mut_slice(),
    ))
}

/// Factorises `mass` (n × n, row-major or symmetric) and solves into `b`, with the workspace's
/// vectors; false (and `b` zeroed) where a pivot is not positive.
fn solve_in_place(model: &Model, data: &mut Data, mass: &mut [f64], b: &mut [f64]) -> bool {
    let tree = model.plan().sparsity();
    let work = &mut data.work;
    tree_ldl::factor(tree, mass, &mut work.inverse_pivots, &mut work.scaled_row);
    if !work.inverse_pivots.iter().all(|p| p.is_finite()) {
        b.fill(0.0);
        return false;
    }
    tree_ldl::solve(tree, mass, &work.inverse_pivots, b);
    true
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::builtin;

    fn model(name: &str) -> Model {
        builtin::builtin(name, crate::model::BuildOptions::default())
            .unwrap()
            .unwrap()
    }

    #[test]
    fn the_solve_agrees_with_a_dense_solve_on_a_chain_and_a_tree() {
        // panda: a chain (M dense); solo12: four legs on a fixed base (M block diagonal).
        for name in ["panda", "solo12"] {
            let model = model(name);
            let n = model.dof();
            let mut data = Data::new(&model);
            let q: Vec<f64> = (0..n).map(|i| 0.3 * i as f64 - 0.7).collect();
            let mut m = DMatrix::zeros(n, n);
            crate::algorithm::mass_matrix(&model, &mut data, &q, &mut m).unwrap();
            let b = DVector::from_fn(n, |i, _| i as f64 - 1.5);
            let expected = m.clone().lu().solve(&b).unwrap();
            let (mut factor, mut x) = (m.clone(), b.clone());
            assert!(solve_mass_matrix(&model, &mut data, &mut factor, &mut x).unwrap());
            for (got, want) in x.iter().zip(expected.iter()) {
                assert!((got - want).abs() <= 1e-10 * want.abs().max(1.0), "{name}");
            }
        }
    }

    #[test]
    fn a_matrix_that_is_not_positive_definite_is_reported_and_zeroes_the_solution() {
        let model = model("solo12");
        let n = model.dof();
        let mut data = Data::new(&model);
        let mut m = DMatrix::identity(n, n);
        m[(4, 4)] = -1.0;
        let mut x = DVector::from_element(n, 1.0);
        assert!(!solve_mass_matrix(&model, &mut data, &mut m, &mut x).unwrap());
        assert!(x.iter().all(|v| *v == 0.0));
    }

    #[test]
    fn shapes_are_checked() {
        let model = model("panda");
        let mut data = Data::new(&model);
        let mut m = DMatrix::identity(6, 6);
        let mut x = DVector::from_element(7, 1.0);
        assert!(solve_mass_matrix(&model, &mut data, &mut m, &mut x).is_err());
        let mut m = DMatrix::identity(7, 7);
        let mut x = DVector::from_element(6, 1.0);
        assert!(solve_mass_matrix(&model, &mut data, &mut m, &mut x).is_err());
    }
}
