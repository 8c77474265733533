//! Checks of caller-supplied vectors, shared by every entry point.

/// A bad argument to a dynamics call. Never a panic.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
pub enum InputError {
    /// A vector's length is not the model's dof.
    #[error("{field} has {got} entries, the model has {expected} degrees of freedom")]
    WrongLength {
        /// `q`, `qd`, `qdd` or `tau`.
        field: &'static str,
        /// The model's dof.
        expected: usize,
        /// The length given.
        got: usize,
    },
    /// An input is NaN or infinite.
    #[error("{field}[{index}] is not a finite number")]
    NonFinite {
        /// `q`, `qd` or `qdd`.
        field: &'static str,
        /// The dof.
        index: usize,
    },
    /// The workspace was made for another model.
    #[error("the workspace (Data) was made for another model")]
    DataMismatch,
    /// A matrix argument has the wrong shape.
    #[error(
        "{field} is {rows}×{cols}, the model has {dof} degrees of freedom ({dof}×{dof} expected)"
    )]
    WrongShape {
        /// The argument (`M`).
        field: &'static str,
        /// Its rows.
        rows: usize,
        /// Its columns.
        cols: usize,
        /// The model's dof.
        dof: usize,
    },
    /// A free-flyer model's q does not have nq entries.
    #[error(
        "q has {got} entries; this model floats (free-flyer root joint), so q has nq = {nq}: \
         the base's [x, y, z, qx, qy, qz, qw] (position in the world, unit quaternion \
         world_from_base, scalar last), then the {joints} joint values; q̇, q̈ and τ have \
         nv = {nv} (the base's linear and angular velocity in the base frame first)"
    )]
    WrongConfigurationLength {
        /// The length given.
        got: usize,
        /// The model's nq.
        nq: usize,
        /// The model's nv.
        nv: usize,
        /// Its joints, the base's excluded.
        joints: usize,
    },
    /// A free-flyer's quaternion is not a unit one (within [`QUATERNION_TOLERANCE`]).
    #[error(
        "q[3..7], the base's quaternion (qx, qy, qz, qw), has norm {norm} (a free-flyer's q is \
         [x, y, z, qx, qy, qz, qw | joints]: its quaternion must be a unit one, within 1e-6)"
    )]
    NotUnitQuaternion {
        /// The quaternion's norm.
        norm: f64,
    },
    /// The mass matrix is not positive definite at this q (a model whose inertias cannot be
    /// physical), so forward dynamics has no solution.
    #[error("the mass matrix is not positive definite at this configuration")]
    NotPositiveDefinite,
    /// Finite inputs gave a non-finite result (an overflow).
    #[error("finite inputs gave a non-finite result at index {index} (an overflow: are the inputs sane?)")]
    NonFiniteResult {
        /// The index in the result (the dof; row · dof + column for M).
        index: usize,
    },
}

/// The checks every entry point makes before it computes: the workspace fits the model, every
/// input has dof finite values, and the output (if any) has dof entries.
pub(crate) fn check_call(
    model: &crate::model::Model,
    data: &super::data::Data,
    inputs: &[(&'static str, &[f64])],
    output: Option<(&'static str, usize)>,
) -> Result<(), InputError> {
    let n = model.dof();
    if !data.fits(model) {
        return Err(InputError::DataMismatch);
    }
    for &(field, values) in inputs {
        if field == "q" {
            check_configuration(model, values)?;
        } else {
            check_input(field, values, n)?;
        }
    }
    match output {
        Some((field, len)) => check_length(field, len, n),
        None => Ok(()),
    }
}

/// Checks length and finiteness of one input vector.
#[inline]
pub fn check_input(field: &'static str, values: &[f64], dof: usize) -> Result<(), InputError> {
    check_length(field, values.len(), dof)?;
    match values.iter().position(|v| !v.is_finite()) {
        Some(index) => Err(InputError::NonFinite { field, index }),
        None => Ok(()),
    }
}

/// How far a free-flyer's quaternion may be from a unit one (in its norm); within it, the
/// quaternion counts as normalised.
pub const QUATERNION_TOLERANCE: f64 = 1e-6;

/// Checks a configuration q: nq finite values and, for a free-flyer, a unit quaternion.
pub fn check_configuration(model: &crate::model::Model, q: &[f64]) -> Result<(), InputError> {
    if model.base().is_none() {
        return check_input("q", q, model.dof());
    }
    if q.len() != model.nq() {
        return Err(InputError::WrongConfigurationLength {
            got: q.len(),
            nq: model.nq(),
            nv: model.dof(),
            joints: model.joint_count(),
        });
    }
    check_input("q", q, model.nq())?;
    match quaternion_norm_error(q) {
        Some(norm) => Err(InputError::NotUnitQuaternion { norm }),
        None => Ok(()),
    }
}

/// The norm of q[3..7] where it is off 1 by more than [`QUATERNION_TOLERANCE`]. A non-finite
/// entry is not reported here: the finiteness checks name it.
pub(crate) fn quaternion_norm_error(q: &[f64]) -> Option<f64> {
    let norm = q[3..7].iter().map(|v| v * v).sum::<f64>().sqrt();
    if !norm.is_finite() || (norm - 1.0).abs() <= QUATERNION_TOLERANCE {
        None
    } else {
        Some(norm)
    }
}

/// Checks that a computed τ is finite (finite inputs can still overflow).
#[inline]
pub fn check_result(tau: &[f64]) -> Result<(), InputError> {
    match tau.iter().position(|v| !v.is_finite()) {
        Some(index) => Err(InputError::NonFiniteResult { index }),
        None => Ok(()),
    }
}

/// Checks that a vector has `dof` entries.
#[inline]
pub fn check_length(field: &'static str, got: usize, dof: usize) -> Result<(), InputError> {
    if got == dof {
        Ok(())
    } else {
        Err(InputError::WrongLength {
            field,
            expected: dof,
            got,
        })
    }
}
