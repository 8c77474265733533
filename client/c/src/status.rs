//! [`torqued_status`]: what every call returns. The server's statuses keep the protocol's codes
//! (0–15); the client's own failures follow from 100.

use std::ffi::c_char;

use ::torqued_client::{ClientError, Status};

/// The outcome of a call: `TORQUED_OK`, one of the server's statuses (the protocol's codes), or
/// one of the client's own failures (from 100). `torqued_last_error` says more.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[allow(non_camel_case_types)]
pub enum torqued_status {
    /// Computed; the outputs are written.
    TORQUED_OK = 0,
    /// The request's dof is not the model's (the server was restarted with another model).
    TORQUED_DOF_MISMATCH = 1,
    /// An input value is NaN or infinite; the message names the configuration, field, index.
    TORQUED_NON_FINITE_INPUT = 2,
    /// The server does not know the operation (a newer client than server).
    TORQUED_UNKNOWN_OPERATION = 3,
    /// More configurations than the server accepts in one request (`torqued serve --max-batch`).
    TORQUED_BATCH_TOO_LARGE = 4,
    /// Client and server speak different protocol versions.
    TORQUED_VERSION_MISMATCH = 5,
    /// The request's size does not fit its configurations.
    TORQUED_PAYLOAD_SIZE_MISMATCH = 6,
    /// A call of zero configurations.
    TORQUED_EMPTY_BATCH = 7,
    /// The server could not produce an answer.
    TORQUED_INTERNAL = 8,
    /// Finite inputs gave a non-finite result (an overflow, or a mass matrix that is not
    /// positive definite in forward dynamics).
    TORQUED_NON_FINITE_RESULT = 9,
    /// The instance's shared memory is at its limit: retry later or with fewer configurations.
    TORQUED_OUT_OF_MEMORY = 10,
    /// A link name the model does not have; the message lists the model's links.
    TORQUED_UNKNOWN_LINK = 11,
    /// A payload the server refused as implausible.
    TORQUED_INVALID_PAYLOAD = 12,
    /// Loads on an operation that takes none.
    TORQUED_INVALID_LOADS = 13,
    /// A free-flyer's quaternion q[3..7] has a norm off 1 by more than 1e-6.
    TORQUED_NOT_UNIT_QUATERNION = 14,
    /// A kinematics query the server cannot answer.
    TORQUED_INVALID_QUERY = 15,
    /// The operation is not offered over the transport the request came by.
    TORQUED_UNSUPPORTED = 16,
    /// No torqued server serves the instance.
    TORQUED_NO_SERVER = 100,
    /// The server died or was killed while the call waited for its answer (a server started
    /// again on the instance is found by the next call).
    TORQUED_SERVER_GONE = 101,
    /// No answer within the client's timeout (`torqued_options.timeout_ms`).
    TORQUED_TIMEOUT = 102,
    /// The server serves no model of that name; the message lists those it serves.
    TORQUED_MODEL_NOT_FOUND = 103,
    /// The server did not attach the model handle (too many handles, or the model changed).
    TORQUED_ATTACH_REFUSED = 104,
    /// An argument of the call is wrong: a NULL pointer, a length, a string that is not UTF-8.
    TORQUED_BAD_ARGUMENT = 105,
    /// The instance has no room for one more client (`torqued serve --max-clients`).
    TORQUED_INSTANCE_FULL = 106,
    /// The instance has a server, but it did not answer (stopped or overloaded).
    TORQUED_SERVER_NOT_ANSWERING = 107,
    /// The shared-memory transport failed, or /dev/shm is full.
    TORQUED_TRANSPORT = 108,
    /// A defect of this library (a panic, caught at the boundary); please report it.
    TORQUED_CLIENT_BUG = 109,
}

impl torqued_status {
    /// The status of a client error.
    pub(crate) fn of(error: &ClientError) -> torqued_status {
        use torqued_status::*;
        match error {
            ClientError::ServerUnavailable { .. } => TORQUED_NO_SERVER,
            ClientError::InstanceFull { .. } => TORQUED_INSTANCE_FULL,
            ClientError::ServerGone { .. } => TORQUED_SERVER_GONE,
            ClientError::Timeout { .. } => TORQUED_TIMEOUT,
            ClientError::ServerNotAnswering { .. } => TORQUED_SERVER_NOT_ANSWERING,
            ClientError::ModelNotFound { .. } => TORQUED_MODEL_NOT_FOUND,
            ClientError::WrongLength { .. }
            | ClientError::WrongConfigurationLength { .. }
            | ClientError::WrongBatchLength { .. }
            | ClientError::BatchFull { .. }
            | ClientError::Unwritten { .. } => TORQUED_BAD_ARGUMENT,
            ClientError::BatchSize { got: 0, .. } => TORQUED_EMPTY_BATCH,
            ClientError::BatchSize { .. } => TORQUED_BATCH_TOO_LARGE,
            ClientError::Rejected { status, .. } => torqued_status::of_server(*status),
            ClientError::ProtocolMismatch { .. } => TORQUED_VERSION_MISMATCH,
            ClientError::AttachRefused { .. } => TORQUED_ATTACH_REFUSED,
            ClientError::Transport(_) | ClientError::SharedMemoryFull { .. } => TORQUED_TRANSPORT,
            ClientError::UnknownLink { .. } => TORQUED_UNKNOWN_LINK,
        }
    }

    /// The status of a server's answer.
    fn of_server(status: Status) -> torqued_status {
        use torqued_status::*;
        match status {
            Status::Ok => TORQUED_OK,
            Status::DofMismatch => TORQUED_DOF_MISMATCH,
            Status::NonFiniteInput => TORQUED_NON_FINITE_INPUT,
            Status::UnknownOperation => TORQUED_UNKNOWN_OPERATION,
            Status::BatchTooLarge => TORQUED_BATCH_TOO_LARGE,
            Status::VersionMismatch => TORQUED_VERSION_MISMATCH,
            Status::PayloadSizeMismatch => TORQUED_PAYLOAD_SIZE_MISMATCH,
            Status::EmptyBatch => TORQUED_EMPTY_BATCH,
            Status::Internal => TORQUED_INTERNAL,
            Status::NonFiniteResult => TORQUED_NON_FINITE_RESULT,
            Status::OutOfMemory => TORQUED_OUT_OF_MEMORY,
            Status::UnknownLink => TORQUED_UNKNOWN_LINK,
            Status::InvalidPayload => TORQUED_INVALID_PAYLOAD,
            Status::InvalidLoads => TORQUED_INVALID_LOADS,
            Status::NotUnitQuaternion => TORQUED_NOT_UNIT_QUATERNION,
            Status::InvalidQuery => TORQUED_INVALID_QUERY,
            Status::Unsupported => TORQUED_UNSUPPORTED,
        }
    }

    /// The status's name, as a NUL-terminated constant.
    fn name(self) -> &'static [u8] {
        use torqued_status::*;
        match self {
            TORQUED_OK => b"TORQUED_OK\0",
            TORQUED_DOF_MISMATCH => b"TORQUED_DOF_MISMATCH\0",
            TORQUED_NON_FINITE_INPUT => b"TORQUED_NON_FINITE_INPUT\0",
            TORQUED_UNKNOWN_OPERATION => b"TORQUED_UNKNOWN_OPERATION\0",
            TORQUED_BATCH_TOO_LARGE => b"TORQUED_BATCH_TOO_LARGE\0",
            TORQUED_VERSION_MISMATCH => b"TORQUED_VERSION_MISMATCH\0",
            TORQUED_PAYLOAD_SIZE_MISMATCH => b"TORQUED_PAYLOAD_SIZE_MISMATCH\0",
            TORQUED_EMPTY_BATCH => b"TORQUED_EMPTY_BATCH\0",
            TORQUED_INTERNAL => b"TORQUED_INTERNAL\0",
            TORQUED_NON_FINITE_RESULT => b"TORQUED_NON_FINITE_RESULT\0",
            TORQUED_OUT_OF_MEMORY => b"TORQUED_OUT_OF_MEMORY\0",
            TORQUED_UNKNOWN_LINK => b"TORQUED_UNKNOWN_LINK\0",
            TORQUED_INVALID_PAYLOAD => b"TORQUED_INVALID_PAYLOAD\0",
            TORQUED_INVALID_LOADS => b"TORQUED_INVALID_LOADS\0",
            TORQUED_NOT_UNIT_QUATERNION => b"TORQUED_NOT_UNIT_QUATERNION\0",
            TORQUED_INVALID_QUERY => b"TORQUED_INVALID_QUERY\0",
            TORQUED_UNSUPPORTED => b"TORQUED_UNSUPPORTED\0",
            TORQUED_NO_SERVER => b"TORQUED_NO_SERVER\0",
            TORQUED_SERVER_GONE => b"TORQUED_SERVER_GONE\0",
            TORQUED_TIMEOUT => b"TORQUED_TIMEOUT\0",
            TORQUED_MODEL_NOT_FOUND => b"TORQUED_MODEL_NOT_FOUND\0",
            TORQUED_ATTACH_REFUSED => b"TORQUED_ATTACH_REFUSED\0",
            TORQUED_BAD_ARGUMENT => b"TORQUED_BAD_ARGUMENT\0",
            TORQUED_INSTANCE_FULL => b"TORQUED_INSTANCE_FULL\0",
            TORQUED_SERVER_NOT_ANSWERING => b"TORQUED_SERVER_NOT_ANSWERING\0",
            TORQUED_TRANSPORT => b"TORQUED_TRANSPORT\0",
            TORQUED_CLIENT_BUG => b"TORQUED_CLIENT_BUG\0",
        }
    }
}

/// The status's name ("TORQUED_OK", "TORQUED_SERVER_GONE", …): a constant string, never
/// freed. Any thread.
#[no_mangle]
pub extern "C" fn torqued_status_name(status: torqued_status) -> *const c_char {
    status.name().as_ptr().cast()
}
