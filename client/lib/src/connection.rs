//! The connection to one torqued instance: its node, the catalog it was given, the attach
//! service's port and the options.

use std::cell::Cell;
use std::time::{Duration, Instant};

use iceoryx2::prelude::*;
use torqued_shared::attach::{AttachAnswer, AttachRequest, MAX_ATTACH_REQUEST};
use torqued_shared::catalog::Catalog;
use torqued_shared::root_path::{check_for_client, Problem};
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

/// What every handle of one client shares. It holds no port of the instance's shared services:
/// the catalog and attach ports and the attacher's notifier are made for each round trip
/// ([`FirstContact`]) and a handle holds its own wake notifier, so that the slots a process
/// keeps are one per handle it is served, never one per node it makes.
pub(crate) struct Connection {
    pub(crate) instance: String,
    pub(crate) node: Node<ipc::Service>,
    pub(crate) catalog: Catalog,
    pub(crate) options: ClientOptions,
    /// How long a call waits for its answer: the options' timeout until set again.
    pub(crate) timeout: Cell<Duration>,
    /// Unique to this connection among all on the machine: it names the handles' services.
    pub(crate) client_id: String,
    next_handle: Cell<u64>,
}

/// Opens the catalog or the attach service (as a client: `None`).
type OpenByteService = fn(
    &Node<ipc::Service>,
    Option<&torqued_shared::services::Capacity>,
) -> Result<AttachServiceFactory<ipc::Service>, String>;

/// The ports of one round trip with the attacher: its wake event's notifier and a client port
/// on the catalog or attach service.
struct FirstContact {
    port: BytePort,
    attacher_wake: Notifier,
    _service: AttachServiceFactory<ipc::Service>,
    _attacher_wake_service: EventService,
}

impl FirstContact {
    /// Opens the service `open` returns and the attacher's wake event, for requests of at most
    /// `capacity` bytes. Ports the instance has no room for are asked for again (dead
    /// processes' are cleaned up meanwhile) until `deadline`, then reported as a full instance.
    fn open(
        connection_node: &Node<ipc::Service>,
        instance: &str,
        service: &str,
        open: OpenByteService,
        capacity: usize,
        deadline: Instant,
    ) -> Result<FirstContact, ClientError> {
        let unavailable = |reason: String| ClientError::ServerUnavailable {
            instance: instance.to_string(),
            reason,
        };
        loop {
            let attempt = (|| {
                let attacher_wake_service = attacher_wake_event_service(connection_node, None)
                    .map_err(|e| {
                        full_or(
                            e,
                            "its services are gone: no server is running on it (stopped, or \
                             killed: `torqued cleanup` removes what a killed one left); start one",
                        )
                    })?;
                let attacher_wake = attacher_wake_service
                    .notifier_builder()
                    .create()
                    .map_err(|e| full_or(format!("{e:?}"), "attacher notifier"))?;
                let service = open(connection_node, None)
                    .map_err(|e| full_or(e, &format!("its {service} service does not exist")))?;
                let port = service
                    .client_builder()
                    .initial_max_slice_len(capacity)
                    .allocation_strategy(AllocationStrategy::Static)
                    .create()
                    .map_err(|e| full_or(format!("{e:?}"), "client port"))?;
                Ok::<_, Attempt>(FirstContact {
                    port,
                    attacher_wake,
                    _service: service,
                    _attacher_wake_service: attacher_wake_service,
                })
            })();
            match attempt {
                Ok(contact) => return Ok(contact),
                Err(Attempt::Missing(reason)) => return Err(unavailable(reason)),
                Err(Attempt::Full(what)) if Instant::now() >= deadline => {
                    return Err(ClientError::InstanceFull {
                        instance: instance.to_string(),
                        reason: format!(
                            "no room for another client on its {what} (every slot is taken by \
                             other processes)"
                        ),
                    })
                }
                Err(Attempt::Full(_)) => {
                    connection_node.try_cleanup_dead_nodes();
                    std::thread::sleep(Duration::from_millis(2));
                }
            }
        }
    }
}

/// Why opening a first contact's ports failed.
enum Attempt {
    /// The service is not there: no server.
    Missing(String),
    /// The service has no room for one more port or node (its name in the message).
    Full(String),
}

/// iceoryx2's refusals for lack of room (`ExceedsMaxSupported…`) as [`Attempt::Full`], any
/// other as [`Attempt::Missing`] with `otherwise` as the reason.
fn full_or(error: String, otherwise: &str) -> Attempt {
    if error.contains("ExceedsMax") {
        Attempt::Full(otherwise.to_string())
    } else {
        Attempt::Missing(otherwise.to_string())
    }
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
    /// Opens the instance's node and fetches its catalog, waiting up to `options.start_wait`
    /// for a server that is not there yet.
    pub(crate) fn open(instance: &str, options: ClientOptions) -> Result<Connection, ClientError> {
        let deadline = Instant::now() + options.start_wait;
        loop {
            match Self::open_once(instance, options) {
                Err(ClientError::ServerUnavailable { .. }) if Instant::now() < deadline => {
                    std::thread::sleep(Duration::from_millis(20));
                }
                result => return result,
            }
        }
    }

    fn open_once(instance: &str, options: ClientOptions) -> Result<Connection, ClientError> {
        // iceoryx2 would log a failed open on stderr; the error returned here says it all.
        set_log_level(LogLevel::Fatal);
        let unavailable = |reason: String| ClientError::ServerUnavailable {
            instance: instance.to_string(),
            reason,
        };
        let config = iceoryx_config(instance).map_err(unavailable)?;
        // No server has set this instance up: say so, and create nothing (the server makes the
        // root directory, private, when it starts). A root directory on a path that another
        // user could have planted or could swap (see `torqued_shared::root_path`) is not used.
        match check_for_client(std::path::Path::new(&root_dir(instance))) {
            Ok(()) => {}
            Err(e) if e.problem == Problem::Missing => {
                return Err(unavailable("no server has run on this instance".into()))
            }
            Err(e) => return Err(unavailable(format!("{e}; not used"))),
        }
        let node = NodeBuilder::new()
            .config(&config)
            .signal_handling_mode(SignalHandlingMode::Disabled)
            .create::<ipc::Service>()
            .map_err(|e| transport("node", e))?;
        let catalog = fetch_catalog(instance, &node, options.timeout)?;
        if catalog.protocol_version != PROTOCOL_VERSION {
            return Err(ClientError::ProtocolMismatch {
                server: catalog.protocol_version,
                client: PROTOCOL_VERSION,
            });
        }
        let started = std::time::SystemTime::now()
            .duration_since(std::time::UNIX_EPOCH)
            .unwrap_or_default();
        Ok(Connection {
            instance: instance.to_string(),
            node,
            catalog,
            options,
            timeout: Cell::new(options.timeout),
            client_id: format!("{}-{}", std::process::id(), started.as_nanos()),
            next_handle: Cell::new(0),
        })
    }

    /// Whether the server sleeps between requests, so that each request must wake it.
    pub(crate) fn wait_mode(&self) -> bool {
        self.catalog.mode == "wait"
    }

    /// A notifier on the server's wake event (a handle's own, held while it lives).
    pub(crate) fn wake_notifier(&self) -> Result<(EventService, Notifier), ClientError> {
        let service =
            wake_event_service(&self.node, None).map_err(|e| transport("wake event", e))?;
        let notifier = service.notifier_builder().create().map_err(|e| {
            let text = format!("{e:?}");
            if text.contains("ExceedsMax") {
                ClientError::InstanceFull {
                    instance: self.instance.clone(),
                    reason: "no room for another notifier on its wake event".into(),
                }
            } else {
                transport("wake notifier", text)
            }
        })?;
        Ok((service, notifier))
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
        nq: usize,
        service: &str,
        deadline: Instant,
    ) -> Result<bool, ClientError> {
        let request = AttachRequest {
            model: model.to_string(),
            dof,
            nq,
            service: service.to_string(),
        };
        let bytes = serde_json::to_vec(&request).map_err(|e| transport("attach request", e))?;
        let contact = match FirstContact::open(
            &self.node,
            &self.instance,
            "attach",
            attach_service,
            MAX_ATTACH_REQUEST,
            deadline,
        ) {
            Ok(contact) => contact,
            // The server has gone (its services with it): as if it did not answer.
            Err(ClientError::ServerUnavailable { .. }) => return Ok(false),
            Err(e) => return Err(e),
        };
        let answer = match round_trip(&self.node, &contact, &bytes, deadline) {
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

fn fetch_catalog(
    instance: &str,
    node: &Node<ipc::Service>,
    timeout: Duration,
) -> Result<Catalog, ClientError> {
    let deadline = Instant::now() + timeout;
    let contact = FirstContact::open(node, instance, "catalog", catalog_service, 1, deadline)?;
    match round_trip(node, &contact, &[0], deadline) {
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

/// Sends `request` on the contact's port, wakes the attacher, and waits for the answer until
/// `deadline`.
fn round_trip(
    node: &Node<ipc::Service>,
    contact: &FirstContact,
    request: &[u8],
    deadline: Instant,
) -> Result<Vec<u8>, NoAnswer> {
    let (port, attacher_wake) = (&contact.port, &contact.attacher_wake);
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
