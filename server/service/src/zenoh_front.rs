//! Serving over Zenoh, for clients on other hosts: a Zenoh session, the server's liveliness
//! token, a catalog queryable and one queryable per served model (keys in
//! [`torqued_shared::zenoh_wire`]). Zenoh's own threads receive the queries; each request is
//! handed over a bounded channel to the service thread, woken in wait mode, which checks,
//! evaluates and answers it exactly as a request over iceoryx2 (`service::answer`), on the same
//! pool; the reply thread sends the answers.

use std::sync::mpsc;
use std::sync::{Arc, Mutex};

use anyhow::{anyhow, Context};
use torqued_shared::protocol::{RequestHeader, ResponseHeader, Status};
use torqued_shared::zenoh_wire::{
    catalog_key, model_key, read_values, server_key, values_to_le_bytes,
};
use tracing::{debug, info};
use zenoh::Wait;

use crate::config::ZenohSettings;
use crate::service::ports::Ipc;

/// Requests waiting for the service thread, at most: beyond them a query is answered at once
/// with status 10 (out of memory: retry later).
const ARRIVALS: usize = 1024;
/// Replies waiting for the reply thread, at most: beyond them a reply is dropped (its client,
/// which is not reading its answers, times out).
const REPLIES: usize = 256;

/// A reply to send: the query, the header and the values' bytes.
type Outgoing = (zenoh::query::Query, ResponseHeader, Vec<u8>);

/// A request that came over Zenoh: the query to answer, its header and its values (copied out
/// of the query's bytes, aligned).
pub(crate) struct ZenohRequest {
    query: zenoh::query::Query,
    pub(crate) header: RequestHeader,
    pub(crate) values: Vec<f64>,
    replies: mpsc::SyncSender<Outgoing>,
}

impl ZenohRequest {
    /// Replies under `header` with `values` (little-endian bytes; none for a rejection). The
    /// reply thread sends it: a reply takes the congestion control its query asked for, and
    /// one whose client does not read would block the sender, which must never be the service
    /// thread.
    pub(crate) fn reply(&self, header: ResponseHeader, values: &[f64]) {
        let outgoing = (self.query.clone(), header, values_to_le_bytes(values));
        if self.replies.try_send(outgoing).is_err() {
            debug!("Zenoh reply dropped: the reply thread is behind");
        }
    }
}

/// Sends the replies the service thread hands over, one after another, until every sender
/// is gone.
fn send_replies(replies: mpsc::Receiver<Outgoing>) {
    for (query, header, bytes) in replies {
        let sent = query
            .reply(query.key_expr().clone(), bytes)
            .attachment(header.to_le_bytes().to_vec())
            .wait();
        if let Err(e) = sent {
            debug!("Zenoh reply not sent (client gone?): {e}");
        }
    }
}

/// A query for model `model` (an index into the served models), as the service thread gets it.
pub(crate) struct Arrival {
    pub(crate) model: usize,
    pub(crate) request: ZenohRequest,
}

/// The Zenoh side of a server; dropping it undeclares everything and closes the session.
pub(crate) struct ZenohFront {
    /// The queries, in arrival order.
    pub(crate) arrivals: mpsc::Receiver<Arrival>,
    /// The server's id in the fleet (its Zenoh session id).
    pub(crate) server_id: String,
    _token: zenoh::liveliness::LivelinessToken,
    _queryables: Vec<zenoh::query::Queryable<()>>,
    session: zenoh::Session,
}

impl std::fmt::Debug for ZenohFront {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("ZenohFront")
            .field("server_id", &self.server_id)
            .finish()
    }
}

impl Drop for ZenohFront {
    fn drop(&mut self) {
        let _ = self.session.close().wait();
    }
}

/// The session's configuration: the file's, or Zenoh's defaults with multicast scouting off
/// (nothing is sent beyond the endpoints given) and no message reassembled beyond
/// `max_request_bytes`; then the endpoints of the flags.
fn zenoh_config(
    settings: &ZenohSettings,
    max_request_bytes: usize,
) -> anyhow::Result<zenoh::Config> {
    let mut config = match &settings.config {
        Some(path) => zenoh::Config::from_file(path)
            .map_err(|e| anyhow!("--zenoh-config {}: {e}", path.display()))?,
        None => {
            let mut config = zenoh::Config::default();
            config
                .insert_json5("scouting/multicast/enabled", "false")
                .map_err(|e| anyhow!("{e}"))?;
            // No message larger than the largest legal request is reassembled (Zenoh's own
            // limit is 1 GiB).
            let limit = max_request_bytes.saturating_add(64 * 1024).min(1 << 30);
            config
                .insert_json5("transport/link/rx/max_message_size", &limit.to_string())
                .map_err(|e| anyhow!("{e}"))?;
            config
        }
    };
    let endpoints = |list: &[String]| serde_json::to_string(list).expect("strings");
    if !settings.listen.is_empty() {
        config
            .insert_json5("listen/endpoints", &endpoints(&settings.listen))
            .map_err(|e| anyhow!("--zenoh-listen: {e}"))?;
    }
    if !settings.connect.is_empty() {
        config
            .insert_json5("connect/endpoints", &endpoints(&settings.connect))
            .map_err(|e| anyhow!("--zenoh-connect: {e}"))?;
    }
    Ok(config)
}

impl ZenohFront {
    /// Opens the session and declares the server's token and queryables. `wake`: the service
    /// thread's wake-up notifier in wait mode (`None` in spin mode, where it polls).
    /// `max_request_values`: the most values a legal request can carry (larger payloads are
    /// refused before their values are copied).
    pub(crate) fn open(
        settings: &ZenohSettings,
        models: &[String],
        max_request_values: usize,
        catalog_json: Arc<Mutex<Vec<u8>>>,
        wake: Option<iceoryx2::port::notifier::Notifier<Ipc>>,
    ) -> anyhow::Result<ZenohFront> {
        for name in models {
            anyhow::ensure!(
                !name.chars().any(|c| matches!(c, '*' | '$' | '?' | '#')),
                "model name '{name}' contains one of Zenoh's reserved characters (* $ ? #): \
                 serve it under another name with NAME=PATH to serve it over Zenoh"
            );
        }
        let max_request_bytes = max_request_values.saturating_mul(8);
        let session = zenoh::open(zenoh_config(settings, max_request_bytes)?)
            .wait()
            .map_err(|e| anyhow!("cannot open the Zenoh session: {e}"))?;
        let server_id = session.zid().to_string();
        let fleet = &settings.fleet;
        let (sender, arrivals) = mpsc::sync_channel(ARRIVALS);
        let (replies, outgoing) = mpsc::sync_channel(REPLIES);
        std::thread::Builder::new()
            .name("zenoh-replies".into())
            .spawn(move || send_replies(outgoing))
            .context("cannot start the Zenoh reply thread")?;
        let wake = Arc::new(Mutex::new(wake));
        let mut queryables = Vec::with_capacity(models.len() + 1);
        let catalog = session
            .declare_queryable(catalog_key(fleet, &server_id))
            .callback(move |query| {
                let json = catalog_json.lock().map(|j| j.clone()).unwrap_or_default();
                if let Err(e) = query.reply(query.key_expr().clone(), json).wait() {
                    debug!("Zenoh catalog reply not sent: {e}");
                }
            })
            .wait()
            .map_err(|e| anyhow!("cannot declare the Zenoh catalog: {e}"))?;
        queryables.push(catalog);
        for (model, name) in models.iter().enumerate() {
            let sender: mpsc::SyncSender<Arrival> = sender.clone();
            let replies = replies.clone();
            let wake = wake.clone();
            let queryable = session
                .declare_queryable(model_key(fleet, &server_id, name))
                .callback(move |query| {
                    let Some(request) = decode(query, max_request_bytes, &replies) else {
                        return;
                    };
                    match sender.try_send(Arrival { model, request }) {
                        Ok(()) => {
                            if let Ok(wake) = wake.lock() {
                                if let Some(notifier) = wake.as_ref() {
                                    let _ = notifier.notify();
                                }
                            }
                        }
                        Err(mpsc::TrySendError::Full(Arrival { request, .. })) => {
                            request.reply(refusal(&request.header, Status::OutOfMemory), &[]);
                        }
                        Err(mpsc::TrySendError::Disconnected(_)) => {}
                    }
                })
                .wait()
                .map_err(|e| anyhow!("cannot declare the Zenoh queryable of '{name}': {e}"))?;
            queryables.push(queryable);
        }
        let token = session
            .liveliness()
            .declare_token(server_key(fleet, &server_id))
            .wait()
            .map_err(|e| anyhow!("cannot declare the Zenoh liveliness token: {e}"))
            .context("Zenoh")?;
        info!(
            fleet = %fleet,
            server = %server_id,
            listen = ?settings.listen,
            connect = ?settings.connect,
            "serving over Zenoh too"
        );
        Ok(ZenohFront {
            arrivals,
            server_id,
            _token: token,
            _queryables: queryables,
            session,
        })
    }
}

/// A rejection of `header` with `status` (its request id echoed).
fn refusal(header: &RequestHeader, status: Status) -> ResponseHeader {
    ResponseHeader {
        status: status as u32,
        request_id: header.request_id,
        ..ResponseHeader::default()
    }
}

/// A query's header and values; a query that is not a request (no header of the right
/// length: protocol version mismatch; values that are not whole `f64`: payload size
/// mismatch; more values than any request may carry: batch too large) is answered at once
/// and not handed over.
fn decode(
    query: zenoh::query::Query,
    max_request_bytes: usize,
    replies: &mpsc::SyncSender<Outgoing>,
) -> Option<ZenohRequest> {
    let header = query
        .attachment()
        .and_then(|bytes| RequestHeader::from_le_bytes(&bytes.to_bytes()));
    let len = query.payload().map_or(0, |bytes| bytes.len());
    let (status, values) = match (header, query.payload()) {
        (None, _) => (Some(Status::VersionMismatch), None),
        (Some(_), _) if len > max_request_bytes => (Some(Status::BatchTooLarge), None),
        (Some(_), Some(bytes)) => match read_values(len, &mut bytes.reader()) {
            Some(values) => (None, Some(values)),
            None => (Some(Status::PayloadSizeMismatch), None),
        },
        (Some(_), None) => (None, Some(Vec::new())),
    };
    let request = ZenohRequest {
        query,
        header: header.unwrap_or_default(),
        values: values.unwrap_or_default(),
        replies: replies.clone(),
    };
    match status {
        None => Some(request),
        Some(status) => {
            let mut rejection = refusal(&request.header, status);
            if status == Status::VersionMismatch {
                rejection.detail_expected = torqued_shared::PROTOCOL_VERSION;
            }
            request.reply(rejection, &[]);
            None
        }
    }
}
