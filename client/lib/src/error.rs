//! [`ClientError`]: everything that can go wrong talking to torqued, and the server's
//! rejections described with the configuration, field and index at fault.

use torqued_shared::protocol::{ResponseHeader, Status, FIELD_NAMES};

/// Everything that can go wrong talking to torqued. Never a panic.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ClientError {
    #[error("no torqued server on instance '{instance}' ({reason})")]
    ServerUnavailable { instance: String, reason: String },
    #[error("the server of instance '{instance}' went away")]
    ServerGone { instance: String },
    #[error("the server did not answer within {timeout_ms} ms (stopped or overloaded? --timeout sets the wait)")]
    Timeout { timeout_ms: u128 },
    #[error("a torqued server exists on instance '{instance}' but did not answer within {timeout_ms} ms (stopped or overloaded?)")]
    ServerNotAnswering { instance: String, timeout_ms: u128 },
    #[error("model '{name}' is not served (served: {served})")]
    ModelNotFound { name: String, served: String },
    #[error("{field} has {got} values, model '{model}' has {expected} degrees of freedom")]
    WrongLength {
        model: String,
        field: &'static str,
        expected: usize,
        got: usize,
    },
    #[error("a batch needs at least one configuration and at most {max} (got {got})")]
    BatchSize { got: usize, max: usize },
    #[error("server refused the request: {}", describe(*.status, .header))]
    Rejected {
        status: Status,
        header: Box<ResponseHeader>,
    },
    #[error("the server speaks protocol {server}, this client {client}")]
    ProtocolMismatch { server: u32, client: u32 },
    #[error("transport: {0}")]
    Transport(String),
    #[error("{what} has {got} values, {expected} expected")]
    WrongBatchLength {
        what: &'static str,
        expected: usize,
        got: usize,
    },
    #[error("the batch already holds its {count} configurations")]
    BatchFull { count: usize },
    #[error("only {written} of the batch's {count} configurations were written; a batch is sent only when every value was written")]
    Unwritten { written: usize, count: usize },
}

impl ClientError {
    /// The server's status, for a rejected request.
    pub fn status(&self) -> Option<Status> {
        match self {
            ClientError::Rejected { status, .. } => Some(*status),
            _ => None,
        }
    }
}

fn describe(status: Status, header: &ResponseHeader) -> String {
    match status {
        Status::NonFiniteInput => format!(
            "{} at configuration {}: {}[{}] is not finite",
            status.name(),
            header.detail_config,
            FIELD_NAMES
                .get(header.detail_field as usize)
                .copied()
                .unwrap_or("?"),
            header.detail_index
        ),
        Status::NonFiniteResult => format!(
            "{} at configuration {}: τ[{}] is not finite although every input is (overflow?)",
            status.name(),
            header.detail_config,
            header.detail_index
        ),
        Status::DofMismatch => format!(
            "{} (the model has {} dof)",
            status.name(),
            header.detail_expected
        ),
        Status::BatchTooLarge => format!("{} (limit {})", status.name(), header.detail_expected),
        Status::PayloadSizeMismatch => {
            format!(
                "{} (expected {} values)",
                status.name(),
                header.detail_expected
            )
        }
        _ => status.name().to_string(),
    }
}

pub(crate) fn transport(what: &str, e: impl std::fmt::Debug) -> ClientError {
    ClientError::Transport(format!("{what}: {e:?}"))
}
