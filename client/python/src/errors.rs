//! `ClientError` → the exception classes of `torqued.errors` (defined in Python, so that they
//! can also derive from the built-in exception a Python user would catch: `ValueError`,
//! `TimeoutError`, `KeyError`, `MemoryError`).

use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use torqued_client::{ClientError, Status, FIELD_NAMES};

/// An instance of `torqued.errors.<class>` with `message`.
fn raise(py: Python<'_>, class: &str, message: String) -> PyErr {
    let made = py
        .import("torqued.errors")
        .and_then(|errors| errors.getattr(class))
        .and_then(|class| class.call1((message,)));
    match made {
        Ok(exception) => PyErr::from_value(exception),
        Err(error) => error,
    }
}

/// The exception for a client error.
pub(crate) fn to_py(py: Python<'_>, error: ClientError) -> PyErr {
    let message = error.to_string();
    match &error {
        ClientError::ServerUnavailable { .. } | ClientError::ProtocolMismatch { .. } => {
            raise(py, "ServerUnavailable", message)
        }
        ClientError::ServerGone { .. } => raise(py, "ServerGone", message),
        ClientError::AttachRefused { .. } | ClientError::InstanceFull { .. } => {
            raise(py, "AttachRefused", message)
        }
        ClientError::Timeout { .. } | ClientError::ServerNotAnswering { .. } => {
            raise(py, "Timeout", message)
        }
        ClientError::ModelNotFound { .. } => raise(py, "ModelNotFound", message),
        ClientError::SharedMemoryFull { .. } => raise(py, "OutOfMemory", message),
        ClientError::WrongLength { .. }
        | ClientError::WrongConfigurationLength { .. }
        | ClientError::UnknownLink { .. }
        | ClientError::BatchSize { .. }
        | ClientError::WrongBatchLength { .. } => PyValueError::new_err(message),
        ClientError::Rejected { status, header } => {
            let class = match status {
                Status::NonFiniteInput => "NonFiniteInput",
                Status::NonFiniteResult => "NonFiniteResult",
                Status::BatchTooLarge => "BatchTooLarge",
                Status::OutOfMemory => "OutOfMemory",
                Status::NotUnitQuaternion => "NotUnitQuaternion",
                _ => "Rejected",
            };
            let located = matches!(
                status,
                Status::NonFiniteInput | Status::NonFiniteResult | Status::NotUnitQuaternion
            );
            let field = matches!(status, Status::NonFiniteInput | Status::NotUnitQuaternion)
                .then(|| FIELD_NAMES.get(header.detail_field as usize).copied())
                .flatten();
            let made = py
                .import("torqued.errors")
                .and_then(|errors| errors.getattr(class))
                .and_then(|class| {
                    class.call1((
                        message,
                        status.name(),
                        located.then_some(header.detail_config),
                        field,
                        located.then_some(header.detail_index),
                    ))
                });
            match made {
                Ok(exception) => PyErr::from_value(exception),
                Err(error) => error,
            }
        }
        ClientError::Transport(_)
        | ClientError::BatchFull { .. }
        | ClientError::Unwritten { .. } => PyRuntimeError::new_err(message),
    }
}
