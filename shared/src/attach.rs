//! Attaching a client to a model: every client handle has a request-response service of its
//! own (created by the client, [`crate::services::client_model_service_name`]), and asks the
//! server over the attach service ([`crate::services::ATTACH_SERVICE_NAME`]) to serve it.
//!
//! Why: iceoryx2 sets up and tears down a connection on the thread that owns the server port,
//! and that thread also answers requests. With one service per model shared by all its
//! clients, every client that came or went cost every other client of the model that set-up
//! (milliseconds with tens of clients at once). With a service per client, the server creates
//! each client's port on a thread of its own (after the client's port exists, so the connection
//! is made there) and hands it to the thread that answers requests; a client that leaves is
//! seen there by a counter and its port handed back to be dropped. No other client's port
//! changes.
//!
//! The request and the answer are JSON (`[u8]` payloads): attaching is rare and never on a
//! control loop's path.

use serde::{Deserialize, Serialize};

/// What a client asks for.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct AttachRequest {
    /// The model, as the catalog names it.
    pub model: String,
    /// The model's degrees of freedom as the client knows them (from the catalog it read): a
    /// server that serves another model under that name refuses, so that no client sends
    /// vectors of the wrong length to a model it does not know.
    pub dof: usize,
    /// The length of q as the client knows it (`dof`, or `dof + 1` for a free-flyer).
    pub nq: usize,
    /// The client's own service, which must exist with the protocol's QoS and hold the client's
    /// port.
    pub service: String,
}

/// The server's answer.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct AttachAnswer {
    /// The service now has a server port that answers requests.
    pub attached: bool,
    /// Why not, if not.
    pub reason: String,
}

/// Longest attach request (bytes of JSON) a server reads.
pub const MAX_ATTACH_REQUEST: usize = 1024;
/// Room for an answer (bytes of JSON).
pub const MAX_ATTACH_ANSWER: usize = 4096;
