//! Serving over Zenoh, for clients on other hosts: a Zenoh session, the server's liveliness
//! token, a catalog queryable and one queryable per served model (keys in
//! [`torqued_shared::zenoh_wire`]). Zenoh's own threads receive the queries; each request is
//! handed over a channel to the service thread, woken in wait mode, which checks, evaluates and
//! answers it exactly as a request over iceoryx2 (`service::answer`), on the same pool.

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

/// A request that came over Zenoh: the query to answer, its header and its values (copied out
/// of the query's bytes, aligned).
pub(crate) struct ZenohRequest {
    query: zenoh::query::Query,
    pub(crate) header: RequestHeader,
    pub(crate) values: Vec<f64>,
}

impl ZenohRequest {
    /// Replies under `header` with `values` (little-endian bytes; none for a rejection).
    pub(crate) fn reply(&self, header: ResponseHeader, values: &[f64]) {
        let sent = self
            .query
            .reply(self.query.key_expr().clone(), values_to_le_bytes(values))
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
/// (nothing is sent beyond the endpoints given); then the endpoints of the flags.
fn zenoh_config(settings: &ZenohSettings) -> anyhow::Result<zenoh::Config> {
    let mut config = match &settings.config {
        Some(path) => zenoh::Config::from_file(path)
            .map_err(|e| anyhow!("--zenoh-config {}: {e}", path.display()))?,
        None => {
            let mut config = zenoh::Config::default();
            config
                .insert_json5("scouting/multicast/enabled", "false")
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
    pub(crate) fn open(
        settings: &ZenohSettings,
        models: &[String],
        catalog_json: Arc<Mutex<Vec<u8>>>,
        wake: Option<iceoryx2::port::notifier::Notifier<Ipc>>,
    ) -> anyhow::Result<ZenohFront> {
        let session = zenoh::open(zenoh_config(settings)?)
            .wait()
            .map_err(|e| anyhow!("cannot open the Zenoh session: {e}"))?;
        let server_id = session.zid().to_string();
        let fleet = &settings.fleet;
        let (sender, arrivals) = mpsc::channel();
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
            let sender: mpsc::Sender<Arrival> = sender.clone();
            let wake = wake.clone();
            let queryable = session
                .declare_queryable(model_key(fleet, &server_id, name))
                .callback(move |query| {
                    let Some(request) = decode(query) else {
                        return;
                    };
                    if sender.send(Arrival { model, request }).is_ok() {
                        if let Ok(wake) = wake.lock() {
                            if let Some(notifier) = wake.as_ref() {
                                let _ = notifier.notify();
                            }
                        }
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

/// A query's header and values; a query whose header or values are not even bytes of the
/// right length is answered at once (payload size mismatch, or an unknown protocol version
/// when there is no header) and not handed over.
fn decode(query: zenoh::query::Query) -> Option<ZenohRequest> {
    let header = query
        .attachment()
        .and_then(|bytes| RequestHeader::from_le_bytes(&bytes.to_bytes()));
    let values = match query.payload() {
        Some(bytes) => read_values(bytes.len(), &mut bytes.reader()),
        None => Some(Vec::new()),
    };
    match (header, values) {
        (Some(header), Some(values)) => Some(ZenohRequest {
            query,
            header,
            values,
        }),
        (header, _) => {
            let status = if header.is_some() {
                Status::PayloadSizeMismatch
            } else {
                Status::VersionMismatch
            };
            let request = ZenohRequest {
                query,
                header: header.unwrap_or_default(),
                values: Vec::new(),
            };
            request.reply(
                ResponseHeader {
                    status: status as u32,
                    request_id: request.header.request_id,
                    detail_expected: torqued_shared::PROTOCOL_VERSION,
                    ..ResponseHeader::default()
                },
                &[],
            );
            None
        }
    }
}
