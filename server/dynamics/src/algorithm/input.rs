//! Checks of caller-supplied vectors, shared by every entry point.

/// A bad argument to a dynamics call. Never a panic.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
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
    /// Finite inputs gave a non-finite τ (an overflow).
    #[error("finite inputs gave a non-finite tau[{index}] (an overflow: are the inputs sane?)")]
    NonFiniteResult {
        /// The dof.
        index: usize,
    },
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
