//! One share of a batch in flight: a Zenoh query to one server, whose replies (and the end of
//! the query) arrive on a channel common to every share of the call.

use std::ops::Range;
use std::sync::mpsc;

use torqued_shared::protocol::{RequestHeader, ResponseHeader};
use torqued_shared::zenoh_wire::{model_key, read_values};
use zenoh::Wait;

use super::Fleet;

/// What a share's query produced.
pub(crate) enum Event {
    /// The server's answer: its header and its values.
    Answer(ResponseHeader, Vec<f64>),
    /// A reply that is not an answer (an error reply, bytes that do not decode): why.
    Broken(#[allow(dead_code)] String),
    /// The query ended (after its reply, or with none: the server went, or the query's own
    /// time ran out).
    Ended,
}

/// Sends `Ended` when the query's callback is dropped, which Zenoh does once the query is over.
struct EndGuard {
    share: usize,
    events: mpsc::Sender<(usize, Event)>,
}

impl Drop for EndGuard {
    fn drop(&mut self) {
        let _ = self.events.send((self.share, Event::Ended));
    }
}

/// A share: the configurations it carries and where it was sent.
#[derive(Debug, Clone)]
pub(crate) struct Share {
    pub(crate) range: Range<usize>,
    pub(crate) server: String,
    pub(crate) request_id: u64,
    pub(crate) sent: std::time::Instant,
}

impl Fleet {
    /// Sends a request to `server`'s queryable of `model`: `header` as the attachment, `bytes`
    /// (the values, little endian) as the payload. Its events come on `events` tagged `share`.
    pub(crate) fn send_share(
        &self,
        server: &str,
        model: &str,
        header: &RequestHeader,
        bytes: Vec<u8>,
        share: usize,
        events: &mpsc::Sender<(usize, Event)>,
    ) -> Result<(), String> {
        let guard = EndGuard {
            share,
            events: events.clone(),
        };
        self.session
            .get(model_key(&self.fleet, server, model))
            .payload(bytes)
            .attachment(header.to_le_bytes().to_vec())
            .timeout(self.timeout.get())
            .callback(move |reply| {
                let event = match reply.result() {
                    Ok(sample) => {
                        let header = sample
                            .attachment()
                            .and_then(|a| ResponseHeader::from_le_bytes(&a.to_bytes()));
                        let payload = sample.payload();
                        let values = read_values(payload.len(), &mut payload.reader());
                        match (header, values) {
                            (Some(header), Some(values)) => Event::Answer(header, values),
                            _ => Event::Broken("an answer that does not decode".to_string()),
                        }
                    }
                    Err(error) => Event::Broken(format!(
                        "an error reply: {}",
                        String::from_utf8_lossy(&error.payload().to_bytes())
                    )),
                };
                let _ = guard.events.send((guard.share, event));
            })
            .wait()
            .map_err(|e| format!("cannot send the query: {e}"))
    }
}
