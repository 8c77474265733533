//! Nonlinear effects C(q, q̇) q̇ + g(q): the Newton–Euler recursion with q̈ = 0 (as cheap as
//! inverse dynamics, one pass out and one in).

use super::data::Data;
use super::input::{check_call, InputError};
use super::rnea::rnea_loaded_unchecked;
use crate::loads::Loads;
use crate::model::Model;

/// τ = C(q, q̇) q̇ + g(q), the torques of Coriolis, centrifugal and gravity effects (N·m, N).
pub fn nonlinear_effects(
    model: &Model,
    data: &mut Data,
    q: &[f64],
    qd: &[f64],
    tau: &mut [f64],
) -> Result<(), InputError> {
    nonlinear_effects_with_loads(model, data, q, qd, &Loads::NONE, tau)
}

/// [`nonlinear_effects`] with the external wrenches and friction switch of `loads`.
pub fn nonlinear_effects_with_loads(
    model: &Model,
    data: &mut Data,
    q: &[f64],
    qd: &[f64],
    loads: &Loads,
    tau: &mut [f64],
) -> Result<(), InputError> {
    check_call(
        model,
        data,
        &[("q", q), ("qd", qd)],
        Some(("tau", tau.len())),
    )?;
    nonlinear_effects_loaded_unchecked(model, data, q, qd, loads, tau);
    super::input::check_result(tau)
}

/// The kernel behind [`nonlinear_effects`]; same contract as `rnea_unchecked`.
pub fn nonlinear_effects_unchecked(
    model: &Model,
    data: &mut Data,
    q: &[f64],
    qd: &[f64],
    tau: &mut [f64],
) {
    nonlinear_effects_loaded_unchecked(model, data, q, qd, &Loads::NONE, tau)
}

/// The kernel behind [`nonlinear_effects_with_loads`]; same contract as `rnea_unchecked`.
pub fn nonlinear_effects_loaded_unchecked(
    model: &Model,
    data: &mut Data,
    q: &[f64],
    qd: &[f64],
    loads: &Loads,
    tau: &mut [f64],
) {
    let zeros = std::mem::take(&mut data.zeros);
    rnea_loaded_unchecked(model, data, q, qd, &zeros, loads, tau);
    data.zeros = zeros;
}
