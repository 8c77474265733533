//! How a client connects and waits.

use std::time::Duration;

/// How a client waits for its answer.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Polling {
    /// Busy-poll for up to 200 µs (10 µs for batches), then poll between yields of the core
    /// for 300 µs, then sleep between polls: lowest latency.
    #[default]
    Spin,
    /// Sleep between polls from the start: frees the core, costs latency.
    Sleep,
    /// Busy-poll until the answer or the timeout, never yielding nor sleeping: for a real-time
    /// control loop under SCHED_FIFO on a core it may keep. A sleeping waiter's answer
    /// waits for the kernel to wake it again, which under load can take milliseconds (the
    /// kernel's own scheduling latency; see docs/faults.md); a busy one sees the answer as
    /// it lands. It takes its core for the whole wait: on a machine with few cores, and
    /// with a server computing a batch on every core, it slows the server down.
    Busy,
}

/// Options of a connection.
#[derive(Debug, Clone, Copy)]
pub struct ClientOptions {
    /// How to wait for an answer.
    pub polling: Polling,
    /// How long to wait for any answer.
    pub timeout: Duration,
    /// Round trips made when a model handle is opened, so that the first real request does
    /// not pay for setting up the connection.
    pub warmup_round_trips: usize,
    /// How long a call made while the handle's service has no server (it stopped, or was
    /// killed and is being restarted) keeps asking the instance's attach service for a new one
    /// before it fails with [`ClientError::ServerGone`](crate::ClientError::ServerGone). A
    /// server started again on the same instance attaches the existing handles when they ask,
    /// with no reconnecting; the call during which a server dies still fails.
    pub reattach_timeout: Duration,
    /// How long connecting waits for a server that is not there yet (one starting: no
    /// instance directory, no services, or services with no server yet) before it fails with
    /// [`ClientError::ServerUnavailable`](crate::ClientError::ServerUnavailable). Zero (the
    /// default): fail at once. `torquectl` waits 3 s (`--wait-for-server`).
    pub start_wait: Duration,
}

impl Default for ClientOptions {
    fn default() -> Self {
        ClientOptions {
            polling: Polling::Spin,
            timeout: Duration::from_secs(5),
            warmup_round_trips: 8,
            reattach_timeout: Duration::from_secs(2),
            start_wait: Duration::ZERO,
        }
    }
}
