//! Waiting for an answer: spin first (lowest latency), then poll between yields of the core,
//! then sleep between polls; check that the server is alive on the way; give up after the
//! timeout.

use std::time::{Duration, Instant};

use torqued_shared::protocol::Status;

use crate::connection::Connection;
use crate::error::{transport, ClientError};
use crate::options::Polling;
use crate::ports::{Pending, Response};

/// After this long a client waiting for a single configuration stops busy-polling and sleeps
/// between polls.
pub(crate) const SPIN_BEFORE_YIELD: Duration = Duration::from_micros(200);
/// The same for a batch of more than one lane block: the server computes on every core it has,
/// and a client spinning on one of them would slow it down.
pub(crate) const BATCH_SPIN_BEFORE_YIELD: Duration = Duration::from_micros(10);
/// After spinning, a waiting client polls between yields of its core this long, then sleeps
/// between polls: a yielding thread still competes for the cores the server computes on.
const YIELD_PHASE: Duration = Duration::from_micros(300);
/// How often a waiting client checks that the server is still alive.
const LIVENESS_PERIOD: Duration = Duration::from_millis(50);

/// Polls for the response: spins first (lowest latency), then yields the core, checks the
/// server is alive, and gives up after the timeout.
pub(crate) fn wait_for(
    connection: &Connection,
    pending: &Pending,
    spin: Duration,
) -> Result<Response, ClientError> {
    let start = Instant::now();
    let timeout = connection.timeout.get();
    let mut last_liveness = start;
    let mut polls = 0u32;
    loop {
        match pending.receive() {
            Ok(Some(response)) => return check_answer(pending, response),
            Ok(None) => {}
            Err(e) => return Err(transport("receive", e)),
        }
        polls = polls.wrapping_add(1);
        if !polls.is_multiple_of(64) {
            std::hint::spin_loop();
            continue;
        }
        let now = Instant::now();
        let waited = now - start;
        if waited > timeout {
            return Err(ClientError::Timeout {
                timeout_ms: timeout.as_millis(),
            });
        }
        if now - last_liveness > LIVENESS_PERIOD {
            last_liveness = now;
            // A killed server never answers; once its node is cleaned up the request is
            // no longer connected to any server.
            connection.node.try_cleanup_dead_nodes();
            if !pending.is_connected() {
                // Answered just before the server let go of the request?
                if let Ok(Some(response)) = pending.receive() {
                    return check_answer(pending, response);
                }
                return Err(ClientError::ServerGone {
                    instance: connection.instance.clone(),
                });
            }
        }
        if connection.options.polling == Polling::Busy {
            continue;
        }
        if connection.options.polling == Polling::Sleep || waited > spin + YIELD_PHASE {
            std::thread::sleep(Duration::from_micros(20));
        } else if waited > spin {
            // Give the core to any thread that wants it (the server's, on a small
            // machine) but keep polling: a sleep lasts 50–100 µs on Linux whatever it
            // asks for (timer slack), too long for a batch of a few thousand.
            std::thread::yield_now();
        }
    }
}

/// An answer must be to this request (its id) and, to count as one, have an ok status.
fn check_answer(pending: &Pending, response: Response) -> Result<Response, ClientError> {
    let header = *response.user_header();
    let asked = pending.user_header().request_id;
    if header.request_id != asked {
        return Err(ClientError::Transport(format!(
            "an answer to request {} arrived for request {asked}",
            header.request_id
        )));
    }
    match Status::from_u32(header.status) {
        Status::Ok => Ok(response),
        status => Err(ClientError::Rejected {
            status,
            header: Box::new(header),
        }),
    }
}
