//! [`ClientError`]: everything that can go wrong talking to torqued, and the server's
//! rejections described with the configuration, field and index at fault.

use torqued_shared::protocol::{PayloadRefusal, ResponseHeader, Status, FIELD_NAMES};

/// Everything that can go wrong talking to torqued. Never a panic.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ClientError {
    /// No server serves the instance (none ever ran, or it stopped and removed its services).
    #[error("no torqued server on instance '{instance}' ({reason})")]
    ServerUnavailable {
        /// The instance asked for.
        instance: String,
        /// Why it is taken to be absent.
        reason: String,
    },
    /// The instance has no room for one more client: its shared services' ports or the
    /// server's handles (`torqued serve --max-clients`) are all taken.
    #[error("instance '{instance}' full: {reason}")]
    InstanceFull {
        /// The instance.
        instance: String,
        /// What is full (the server's words when it refused a handle).
        reason: String,
    },
    /// The server died (or was killed) while a request was waiting for its answer.
    #[error("the server of instance '{instance}' went away")]
    ServerGone {
        /// The instance.
        instance: String,
    },
    /// No answer within the connection's timeout ([`crate::ClientOptions::timeout`]).
    #[error("the server did not answer within {timeout_ms} ms (stopped or overloaded? --timeout sets the wait)")]
    Timeout {
        /// The timeout, in milliseconds.
        timeout_ms: u128,
    },
    /// The instance has a server (its services exist) but its catalog did not answer in time:
    /// stopped (SIGSTOP) or overloaded, not absent.
    #[error("a torqued server exists on instance '{instance}' but did not answer within {timeout_ms} ms (stopped or overloaded?)")]
    ServerNotAnswering {
        /// The instance.
        instance: String,
        /// The timeout, in milliseconds.
        timeout_ms: u128,
    },
    /// The server does not serve a model of that name.
    #[error("model '{name}' is not served (served: {served})")]
    ModelNotFound {
        /// The name asked for.
        name: String,
        /// The names it serves, comma-separated.
        served: String,
    },
    /// A vector of a single-configuration call has the wrong length (dof, or dof² for M).
    #[error("{field} has {got} values, model '{model}' needs {expected}")]
    WrongLength {
        /// The model.
        model: String,
        /// `q`, `qd`, `qdd`, `tau` or `M`.
        field: &'static str,
        /// The length due: the model's dof (dof² for M).
        expected: usize,
        /// The length given.
        got: usize,
    },
    /// A floating model's q has the wrong length: the message spells its layout.
    #[error(
        "q has {got} values, model '{model}' needs nq = {nq}: it floats (free-flyer), so q is \
         the base's [x, y, z, qx, qy, qz, qw] (position in the world, unit quaternion \
         world_from_base, scalar last) then the {joints} joint values; q̇, q̈ and τ have \
         nv = {nv}, the base's linear and angular part (base frame) first"
    )]
    WrongConfigurationLength {
        /// The model.
        model: String,
        /// The length given.
        got: usize,
        /// The length due.
        nq: usize,
        /// The model's dof.
        nv: usize,
        /// Its joints, the base's excluded.
        joints: usize,
    },
    /// A batch of no configuration, or of more than the server accepts.
    #[error("a batch needs at least one configuration and at most {max} (got {got})")]
    BatchSize {
        /// The configurations asked for.
        got: usize,
        /// The server's limit.
        max: usize,
    },
    /// The server answered with an error status; `header` says where (configuration, field,
    /// index) for the statuses that have a place.
    #[error("server refused the request: {}", describe(*.status, .header))]
    Rejected {
        /// The status.
        status: Status,
        /// The whole response header.
        header: Box<ResponseHeader>,
    },
    /// Client and server speak different protocol versions.
    #[error("the server speaks protocol {server}, this client {client}")]
    ProtocolMismatch {
        /// The server's version.
        server: u32,
        /// This client's version.
        client: u32,
    },
    /// The server refused to serve a handle's own service (the reason says why: a model it no
    /// longer serves, another dof after a restart, too many handles).
    #[error("the server did not attach the handle on model '{model}': {reason}")]
    AttachRefused {
        /// The model.
        model: String,
        /// The server's reason.
        reason: String,
    },
    /// iceoryx2 failed (the operation and its error).
    #[error("transport: {0}")]
    Transport(String),
    /// A configuration or whole batch written into a batch request has the wrong length.
    #[error("{what} has {got} values, {expected} expected")]
    WrongBatchLength {
        /// What was written.
        what: &'static str,
        /// The length due.
        expected: usize,
        /// The length given.
        got: usize,
    },
    /// More configurations pushed than the batch holds.
    #[error("the batch already holds its {count} configurations")]
    BatchFull {
        /// The batch's size.
        count: usize,
    },
    /// A wrench or payload names a link the model does not have.
    #[error("model '{model}' has no link '{link}' (its links: {links})")]
    UnknownLink {
        /// The model.
        model: String,
        /// The link asked for.
        link: String,
        /// The model's links, comma-separated.
        links: String,
    },
    /// /dev/shm has too little free space for a request about to be written into shared
    /// memory (a write into a page it cannot back would kill this process with SIGBUS), so it
    /// was not loaned.
    #[error("/dev/shm has {free_mib} MiB free, too little for this request's {needed_mib} MiB and a margin: not written (free shared memory, or send smaller batches)")]
    SharedMemoryFull {
        /// The request's size, in MiB (rounded up).
        needed_mib: u64,
        /// What /dev/shm had free, in MiB.
        free_mib: u64,
    },
    /// A batch sent before every value was written (never sent: no request carries memory it
    /// did not write).
    #[error("only {written} of the batch's {count} configurations were written; a batch is sent only when every value was written")]
    Unwritten {
        /// Configurations written.
        written: usize,
        /// The batch's size.
        count: usize,
    },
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
        Status::NonFiniteInput if header.detail_field >= 4 => format!(
            "{}: value {} of {} {} is not finite",
            status.name(),
            header.detail_index,
            FIELD_NAMES
                .get(header.detail_field as usize)
                .copied()
                .unwrap_or("?"),
            header.detail_config
        ),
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
            "{} at configuration {}: result[{}] is not finite although every input is (an overflow, or in forward dynamics a mass matrix that is not positive definite)",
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
        Status::UnknownLink => format!(
            "{} (wrench {}; the model has {} links)",
            status.name(),
            header.detail_config,
            header.detail_expected
        ),
        Status::OutOfMemory => format!(
            "{} ({} MiB available; retry later or with a smaller batch)",
            status.name(),
            header.detail_expected
        ),
        Status::NotUnitQuaternion => format!(
            "{} at configuration {}: q[3..7], the base's quaternion (qx, qy, qz, qw), must be a \
             unit one (norm within 1e-6 of 1; a free-flyer's q is [x, y, z, qx, qy, qz, qw | \
             joints])",
            status.name(),
            header.detail_config
        ),
        Status::InvalidPayload => format!(
            "{}: {}",
            status.name(),
            describe_payload_refusal(header)
        ),
        _ => status.name().to_string(),
    }
}

/// Why the server refused a payload, with the bound it broke.
fn describe_payload_refusal(header: &ResponseHeader) -> String {
    match PayloadRefusal::from_u32(header.detail_config) {
        PayloadRefusal::MassNotPositive => {
            "its mass is not positive (clear the payload to remove it)".to_string()
        }
        PayloadRefusal::MassAboveBound => format!(
            "its mass is above the bound of {} kg (100 × the model's mass as loaded, at most \
             10000 kg)",
            f64::from(header.detail_expected) / 1e3
        ),
        PayloadRefusal::ComTooFar => format!(
            "its centre of mass is farther than the bound of {} m from the link's origin",
            f64::from(header.detail_expected) / 1e3
        ),
        PayloadRefusal::InertiaNotSymmetric => "its inertia is not symmetric".to_string(),
        PayloadRefusal::InertiaNotPositive => {
            "its inertia is not positive semi-definite (a principal moment is negative)".to_string()
        }
        PayloadRefusal::InertiaTriangle => "its inertia breaks the triangle inequality (the two \
             smaller principal moments add up to less than the largest)"
            .to_string(),
        PayloadRefusal::Other => "the model refused it (the server's log says why)".to_string(),
    }
}

pub(crate) fn transport(what: &str, e: impl std::fmt::Debug) -> ClientError {
    ClientError::Transport(format!("{what}: {e:?}"))
}
