//! Checks of caller-supplied vectors, shared by every entry point.

/// A bad argument to a dynamics call. Never a panic.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
pub enum InputError {
    #[error("{field} has {got} entries, the model has {expected} degrees of freedom")]
    WrongLength {
        field: &'static str,
        expected: usize,
        got: usize,
    },
    #[error("{field}[{index}] is not a finite number")]
    NonFinite { field: &'static str, index: usize },
    #[error("the workspace (Data) was made for another model")]
    DataMismatch,
    #[error("finite inputs gave a non-finite tau[{index}] (an overflow: are the inputs sane?)")]
    NonFiniteResult { index: usize },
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
