//! The connection to one torqued instance: its node, the catalog it was given, the attach
//! service's port and the options.

use std::cell::Cell;
use std::time::{Duration, Instant};

use iceoryx2::prelude::*;
use torqued_shared::attach::{AttachAnswer, AttachRequest, MAX_ATTACH_REQUEST};
use torqued_shared::catalog::Catalog;
use torqued_shared::services::{
    attach_service, attacher_wake_event_service, catalog_service, iceoryx_config, root_dir,
    wake_event_service, AttachServiceFactory,
};
use torqued_shared::PROTOCOL_VERSION;

use crate::error::{transport, ClientError};
use crate::options::ClientOptions;

/// A client port of a bytes-both-ways service (the catalog, attach).
type BytePort = iceoryx2::port::client::Client<ipc::Service, [u8], (), [u8], ()>;
type Notifier = iceoryx2::port::notifier::Notifier<ipc::Service>;
type EventService = iceoryx2::service::port_factory::event::PortFactory<ipc::Service>;

/// What every handle of one client shares.
pub(crate) struct Connection {
    pub(crate) instance: String,
    pub(crate) node: Node<ipc::Service>,
    pub(crate) catalog: Catalog,
    pub(crate) options: ClientOptions,
    pub(crate) wake: Option<Notifier>,
    /// Wakes the server's attacher thread after a catalog or attach request.
    attacher_wake: Notifier,
    /// Unique to this connection among all on the machine: it names the handles' services.
    pub(crate) client_id: String,
    next_handle: Cell<u64>,
    attach_port: BytePort,
    _attach_service: AttachServiceFactory<ipc::Service>,
    _attacher_wake_service: EventService,
    _wake_service: Option<EventService>,
}

/// Why a round trip on a bytes service brought no answer.
enum NoAnswer {
    /// No server holds the service, or it went away before answering.
    NoServer,
    /// Past the deadline.
    Late,
    Failed(ClientError),
}

impl Connection {
    /// Opens the instance's node, fetches its catalog and, for a wait-mode server, its wake-up
    /// event.
    pub(crate) fn open(instance: &str, options: ClientOptions) -> Result<Connection, ClientError> {
        // iceoryx2 would log a failed open on stderr; the error returned here says it all.
        set_log_level(LogLevel::Fatal);
        let unavailable = |reason: String| ClientError::ServerUnavailable {
            instance: instance.to_string(),
            reason,
        };
        let config = iceoryx_config(instance).map_err(unavailable)?;
        // No server has set this instance up: say so, and create nothing (the server makes the
        // root directory, private, when it starts).
        if !std::path::Path::new(&root_dir(instance)).is_dir() {
            return Err(unavailable("no server has run on this instance".into()));
        }
        let node = NodeBuilder::new()
            .config(&config)
            .signal_handling_mode(SignalHandlingMode::Disabled)
            .create::<ipc::Service>()
            .map_err(|e| transport("node", e))?;
        let attacher_wake_service = attacher_wake_event_service(&node, false)
            .map_err(|_| unavailable("its attacher's wake event does not exist".into()))?;
        let attacher_wake = attacher_wake_service
            .notifier_builder()
            .create()
            .map_err(|e| transport("attacher notifier", e))?;
        let catalog = fetch_catalog(instance, &node, &attacher_wake, options.timeout)?;
        if catalog.protocol_version != PROTOCOL_VERSION {
            return Err(ClientError::ProtocolMismatch {
                server: catalog.protocol_version,
                client: PROTOCOL_VERSION,
            });
        }
        let attach_service = attach_service(&node, false)
            .map_err(|_| unavailable("its attach service does not exist".into()))?;
        let attach_port = byte_port(&attach_service, MAX_ATTACH_REQUEST)?;
        let (wake_service, wake) = if catalog.mode == "wait" {
            let service =
                wake_event_service(&node, false).map_err(|e| transport("wake event", e))?;
            let notifier = service
                .notifier_builder()
                .create()
                .map_err(|e| transport("wake notifier", e))?;
            (Some(service), Some(notifier))
        } else {
            (None, None)
        };
        let started = std::time::SystemTime::now()
            .duration_since(std::time::UNIX_EPOCH)
            .unwrap_or_default();
        Ok(Connection {
            instance: instance.to_string(),
            node,
            catalog,
            options,
            wake,
            attacher_wake,
            client_id: format!("{}-{}", std::process::id(), started.as_nanos()),
            next_handle: Cell::new(0),
            attach_port,
            _attach_service: attach_service,
            _attacher_wake_service: attacher_wake_service,
            _wake_service: wake_service,
        })
    }

    /// A number for a new handle's service, never used before by this connection.
    pub(crate) fn next_handle(&self) -> u64 {
        let handle = self.next_handle.get();
        self.next_handle.set(handle + 1);
        handle
    }

    /// Asks the server to serve `service` (a handle's own, holding its client port) as model
    /// `model` of `dof` degrees of freedom. `Ok(false)`: no server answered before `deadline`
    /// (none is running, or it went away); a refusal is an error.
    pub(crate) fn attach(
        &self,
        model: &str,
        dof: usize,
        service: &str,
        deadline: Instant,
    ) -> Result<bool, ClientError> {
        let request = AttachRequest {
            model: model.to_string(),
            dof,
            service: service.to_string(),
        };
        let bytes = serde_json::to_vec(&request).map_err(|e| transport("attach request", e))?;
        let answer = match round_trip(
            &self.node,
            &self.attach_port,
            &self.attacher_wake,
            &bytes,
            deadline,
        ) {
            Ok(answer) => answer,
            Err(NoAnswer::NoServer | NoAnswer::Late) => return Ok(false),
            Err(NoAnswer::Failed(e)) => return Err(e),
        };
        let answer: AttachAnswer =
            serde_json::from_slice(&answer).map_err(|e| transport("attach answer", e))?;
        if answer.attached {
            Ok(true)
        } else {
            Err(ClientError::AttachRefused {
                model: model.to_string(),
                reason: answer.reason,
            })
        }
    }
}

/// A client port on a bytes service, for requests of at most `capacity` bytes.
fn byte_port(
    service: &AttachServiceFactory<ipc::Service>,
    capacity: usize,
) -> Result<BytePort, ClientError> {
    service
        .client_builder()
        .initial_max_slice_len(capacity)
        .allocation_strategy(AllocationStrategy::Static)
        .create()
        .map_err(|e| transport("client port", e))
}

fn fetch_catalog(
    instance: &str,
    node: &Node<ipc::Service>,
    attacher_wake: &Notifier,
    timeout: Duration,
) -> Result<Catalog, ClientError> {
    let service = catalog_service(node, false).map_err(|_| ClientError::ServerUnavailable {
        instance: instance.to_string(),
        reason: "its catalog service does not exist".into(),
    })?;
    let port = byte_port(&service, 1)?;
    match round_trip(node, &port, attacher_wake, &[0], Instant::now() + timeout) {
        Ok(json) => serde_json::from_slice(&json).map_err(|e| transport("catalog JSON", e)),
        Err(NoAnswer::Late) => Err(ClientError::ServerNotAnswering {
            instance: instance.to_string(),
            timeout_ms: timeout.as_millis(),
        }),
        Err(NoAnswer::NoServer) => Err(ClientError::ServerUnavailable {
            instance: instance.to_string(),
            reason: "no server is attached to its catalog".into(),
        }),
        Err(NoAnswer::Failed(e)) => Err(e),
    }
}

/// Sends `request` on `port`, wakes the attacher, and waits for the answer until `deadline`.
fn round_trip(
    node: &Node<ipc::Service>,
    port: &BytePort,
    attacher_wake: &Notifier,
    request: &[u8],
    deadline: Instant,
) -> Result<Vec<u8>, NoAnswer> {
    let failed = |what: &str, e: &dyn std::fmt::Debug| NoAnswer::Failed(transport(what, e));
    let loaned = port
        .loan_slice_uninit(request.len())
        .map_err(|e| failed("loan request", &e))?;
    let pending = loaned
        .write_from_slice(request)
        .send()
        .map_err(|e| failed("send request", &e))?;
    let _ = attacher_wake.notify();
    loop {
        match pending.receive() {
            Ok(Some(response)) => return Ok(response.payload().to_vec()),
            Ok(None) => {}
            Err(e) => return Err(failed("receive", &e)),
        }
        if Instant::now() > deadline {
            return Err(NoAnswer::Late);
        }
        // The request reached no server, or the server went away before answering (a killed
        // one is seen once its node is cleaned up).
        if !pending.is_connected() {
            node.try_cleanup_dead_nodes();
            if let Ok(Some(response)) = pending.receive() {
                return Ok(response.payload().to_vec());
            }
            if !pending.is_connected() {
                return Err(NoAnswer::NoServer);
            }
        }
        std::thread::sleep(Duration::from_micros(50));
    }
}
