//! Batches in the wire layout: configuration k occupies `input[k*stride..(k+1)*stride]`, its
//! fields (`Operation::input_fields`) one after another, dof values each; its result goes to
//! `output[k*out..(k+1)*out]` with `out = Operation::output_stride(dof)` (τ or q̈: dof values;
//! M: dof·dof, row-major).

use std::mem::MaybeUninit;

use super::crba::mass_matrix_unchecked;
use super::data::Data;
use super::forward::forward_dynamics_loaded_unchecked;
use super::gravity::gravity_unchecked;
pub use super::input::QUATERNION_TOLERANCE;
use super::nle::nonlinear_effects_loaded_unchecked;
use super::rnea::rnea_loaded_unchecked;
use crate::loads::Loads;
use crate::model::Model;
use crate::operation::Operation;
use crate::output::{as_output, write_values};

/// The first non-finite input value: configuration, field (its position in the operation's
/// `input_fields`) and dof index.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct NonFiniteInput {
    /// The configuration.
    pub config: usize,
    /// The field: its position in `Operation::input_fields` (for inverse dynamics 0 q, 1 q̇,
    /// 2 q̈; for forward dynamics 2 is τ).
    pub field: usize,
    /// The dof.
    pub index: usize,
}

/// Finds the first non-finite value of a wire-layout batch.
pub fn find_non_finite(
    input: &[f64],
    op: Operation,
    nq: usize,
    nv: usize,
) -> Option<NonFiniteInput> {
    let stride = op.input_stride(nq, nv).max(1);
    let at = input.iter().position(|v| !v.is_finite())?;
    let within = at % stride;
    let field = (0..op.input_fields().len())
        .find(|&k| op.input_field(k, nq, nv).contains(&within))
        .unwrap_or(0);
    Some(NonFiniteInput {
        config: at / stride,
        field,
        index: within - op.input_field(field, nq, nv).start,
    })
}

/// A configuration whose free-flyer quaternion (q[3..7]) is not a unit one.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BadQuaternion {
    /// The configuration's index in the batch.
    pub config: usize,
    /// The quaternion's norm.
    pub norm: f64,
}

/// The first configuration of a free-flyer model's batch (`stride` values per configuration,
/// q first) whose base quaternion's norm is off 1 by more than [`QUATERNION_TOLERANCE`].
pub fn find_bad_quaternion(input: &[f64], stride: usize) -> Option<BadQuaternion> {
    input
        .chunks_exact(stride.max(7))
        .enumerate()
        .find_map(|(config, values)| {
            super::input::quaternion_norm_error(values).map(|norm| BadQuaternion { config, norm })
        })
}

/// The first non-finite value of a batch's output, as (configuration, index within the
/// configuration's result); `stride` is `Operation::output_stride(dof)`.
pub fn find_non_finite_output(output: &[f64], stride: usize) -> Option<(usize, usize)> {
    let at = output.iter().position(|v| !v.is_finite())?;
    Some((at / stride.max(1), at % stride.max(1)))
}

/// Whether no value is NaN or infinite. Written as a branch-free test over blocks of 16 values
/// so that it vectorises.
pub fn all_finite(values: &[f64]) -> bool {
    const EXPONENT: u64 = 0x7ff0_0000_0000_0000;
    let mut blocks = values.chunks_exact(16);
    for block in &mut blocks {
        let mut bad = false;
        for v in block {
            bad |= v.to_bits() & EXPONENT == EXPONENT;
        }
        if bad {
            return false;
        }
    }
    blocks.remainder().iter().all(|v| v.is_finite())
}

/// Evaluates every configuration of a checked wire-layout batch with the scalar kernel.
/// `input.len()` must be `count * input_stride` and `output.len()` `count * output_stride`.
pub fn evaluate_scalar(
    model: &Model,
    data: &mut Data,
    op: Operation,
    input: &[f64],
    output: &mut [f64],
) -> bool {
    evaluate_scalar_into(model, data, op, input, as_output(output))
}

/// [`evaluate_scalar`] into memory that need not be initialised (a loaned response): writes
/// every one of the `count · output_stride` output values and reads none. Panics if the lengths
/// do not match, so that no output value can be left unwritten. Returns whether every output
/// value is finite (finite inputs can overflow; a forward-dynamics configuration whose mass
/// matrix is not positive definite is written as NaN).
pub fn evaluate_scalar_into(
    model: &Model,
    data: &mut Data,
    op: Operation,
    input: &[f64],
    output: &mut [MaybeUninit<f64>],
) -> bool {
    evaluate_scalar_loaded_into(model, data, op, &Loads::NONE, input, output)
}

/// [`evaluate_scalar_into`] with `loads` on every configuration (inverse dynamics, nonlinear
/// effects and forward dynamics; gravity and the mass matrix do not depend on them).
pub fn evaluate_scalar_loaded_into(
    model: &Model,
    data: &mut Data,
    op: Operation,
    loads: &Loads,
    input: &[f64],
    output: &mut [MaybeUninit<f64>],
) -> bool {
    let (n, nq) = (model.dof(), model.nq());
    let (stride, out_stride) = (op.input_stride(nq, n), op.output_stride(n));
    if n == 0 {
        assert!(input.is_empty() && output.is_empty(), "batch lengths");
        return true;
    }
    assert!(
        input.len().is_multiple_of(stride) && output.len() == input.len() / stride * out_stride,
        "batch lengths"
    );
    let mut result = std::mem::take(&mut data.result);
    result.resize(out_stride, 0.0);
    let mut finite = true;
    for (config, out) in input
        .chunks_exact(stride)
        .zip(output.chunks_exact_mut(out_stride))
    {
        let field = |k: usize| &config[op.input_field(k, nq, n)];
        match op {
            Operation::InverseDynamics => rnea_loaded_unchecked(
                model,
                data,
                field(0),
                field(1),
                field(2),
                loads,
                &mut result,
            ),
            Operation::Gravity => gravity_unchecked(model, data, config, &mut result),
            Operation::MassMatrix => mass_matrix_unchecked(model, data, config, &mut result),
            Operation::NonlinearEffects => nonlinear_effects_loaded_unchecked(
                model,
                data,
                field(0),
                field(1),
                loads,
                &mut result,
            ),
            Operation::ForwardDynamics => {
                if !forward_dynamics_loaded_unchecked(
                    model,
                    data,
                    field(0),
                    field(1),
                    field(2),
                    loads,
                    &mut result,
                ) {
                    result.fill(f64::NAN);
                }
            }
        }
        finite &= all_finite(&result);
        write_values(out, &result);
    }
    data.result = result;
    finite
}
