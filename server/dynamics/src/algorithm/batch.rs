//! Batches in the wire layout: configuration k occupies `input[k*stride..(k+1)*stride]` as
//! `[q | q̇ | q̈]` (inverse dynamics, stride 3·dof) or `[q]` (gravity, stride dof); τ for
//! configuration k goes to `output[k*dof..(k+1)*dof]`.

use std::mem::MaybeUninit;

use super::data::Data;
use super::gravity::gravity_unchecked;
use super::rnea::rnea_unchecked;
use crate::model::Model;
use crate::operation::Operation;
use crate::output::{as_output, write_values};

/// The first non-finite input value: configuration, field (0 q, 1 q̇, 2 q̈, as in the
/// protocol's `FIELD_NAMES`) and dof index.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct NonFiniteInput {
    /// The configuration.
    pub config: usize,
    /// The field: 0 q, 1 q̇, 2 q̈.
    pub field: usize,
    /// The dof.
    pub index: usize,
}

/// Finds the first non-finite value of a wire-layout batch.
pub fn find_non_finite(input: &[f64], op: Operation, dof: usize) -> Option<NonFiniteInput> {
    let stride = op.input_stride(dof).max(1);
    let at = input.iter().position(|v| !v.is_finite())?;
    let within = at % stride;
    Some(NonFiniteInput {
        config: at / stride,
        field: within / dof.max(1),
        index: within % dof.max(1),
    })
}

/// The first non-finite value of a batch's output (τ), as (configuration, dof).
pub fn find_non_finite_output(output: &[f64], dof: usize) -> Option<(usize, usize)> {
    let at = output.iter().position(|v| !v.is_finite())?;
    Some((at / dof.max(1), at % dof.max(1)))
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
/// `input.len()` must be `count * input_stride` and `output.len()` `count * dof`.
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
/// every one of the `count · dof` output values and reads none. Panics if the lengths do not
/// match, so that no output value can be left unwritten. Returns whether every output value is
/// finite (finite inputs can overflow).
pub fn evaluate_scalar_into(
    model: &Model,
    data: &mut Data,
    op: Operation,
    input: &[f64],
    output: &mut [MaybeUninit<f64>],
) -> bool {
    let n = model.dof();
    let stride = op.input_stride(n);
    if n == 0 {
        assert!(input.is_empty() && output.is_empty(), "batch lengths");
        return true;
    }
    assert!(
        input.len().is_multiple_of(stride) && output.len() == input.len() / stride * n,
        "batch lengths"
    );
    let mut tau = std::mem::take(&mut data.tau);
    tau.resize(n, 0.0);
    let mut finite = true;
    for (config, out) in input.chunks_exact(stride).zip(output.chunks_exact_mut(n)) {
        match op {
            Operation::InverseDynamics => {
                let (q, rest) = config.split_at(n);
                let (qd, qdd) = rest.split_at(n);
                rnea_unchecked(model, data, q, qd, qdd, &mut tau);
            }
            Operation::Gravity => gravity_unchecked(model, data, config, &mut tau),
        }
        finite &= all_finite(&tau);
        write_values(out, &tau);
    }
    data.tau = tau;
    finite
}
