//! Service names, the per-instance iceoryx2 configuration, and the one place that sets the
//! services' quality of service, so server and clients never disagree.

use iceoryx2::config::Config;
use iceoryx2::node::Node;
use iceoryx2::prelude::*;
use iceoryx2::service::port_factory::{event, request_response};

use crate::protocol::{RequestHeader, ResponseHeader};

/// The instance both binaries use by default.
pub const DEFAULT_INSTANCE: &str = "torqued";
/// The environment variable that sets the instance (`--instance` wins).
pub const INSTANCE_ENV: &str = "TORQUED_INSTANCE";
/// The catalog's service.
pub const CATALOG_SERVICE_NAME: &str = "torqued/catalog";
/// Event a client notifies after sending a request to a server in wait mode.
pub const WAKE_EVENT_NAME: &str = "torqued/wake";
/// The service over which clients ask the server to serve their own services
/// ([`crate::attach`]).
pub const ATTACH_SERVICE_NAME: &str = "torqued/attach";
/// Event a client notifies after sending a request to the catalog or attach service: the
/// attacher thread sleeps on it.
pub const ATTACHER_WAKE_EVENT_NAME: &str = "torqued/attacher-wake";
/// Every client's own service starts with this.
pub const CLIENT_SERVICE_PREFIX: &str = "torqued/client/";

/// Client handles a server serves at once unless `--max-clients` says otherwise.
pub const DEFAULT_MAX_CLIENTS: usize = 64;
/// Model handles one client (one iceoryx2 node: a `Client` of the client library) may hold on
/// a server of [`DEFAULT_MAX_CLIENTS`] at once (see [`Capacity::handles_per_process`]).
pub const MAX_HANDLES_PER_CLIENT: usize = DEFAULT_MAX_CLIENTS / 4;
/// Room on the catalog, attach and attacher-wake services for clients making first contact
/// (fetching the catalog, attaching a handle) beyond one per served handle: those ports are
/// held only for the round trip, so a full instance still answers "full" instead of nothing.
pub const FIRST_CONTACT_SLOTS: usize = 16;

/// What an instance is set up for (`torqued serve --max-clients`), and the sizes of its shared
/// services that follow from it. Only the server uses it (it creates the services); clients
/// open them without asking for sizes.
///
/// Every slot a client holds for long is one per served handle: its handle's own service, and
/// (wait mode) a notifier on the wake event. The catalog and attach ports and the attacher
/// notifier are held for one round trip only. So a process can hold at most
/// [`Capacity::handles_per_process`] long-lived slots, whatever number of nodes it makes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Capacity {
    /// Client handles served at once.
    pub max_clients: usize,
}

impl Default for Capacity {
    fn default() -> Self {
        Capacity {
            max_clients: DEFAULT_MAX_CLIENTS,
        }
    }
}

impl Capacity {
    /// Handles one process may hold at once: a quarter of [`Capacity::max_clients`], at least
    /// one, so that one process opening handles in a loop leaves three quarters to the others.
    pub fn handles_per_process(&self) -> usize {
        (self.max_clients / 4).max(1)
    }
    /// Client ports of the catalog and attach services.
    pub fn byte_clients(&self) -> usize {
        self.max_clients + FIRST_CONTACT_SLOTS
    }
    /// Nodes that may open one of the instance's shared services at once.
    pub fn nodes(&self) -> usize {
        2 * self.max_clients + FIRST_CONTACT_SLOTS
    }
    /// Notifiers of the wake event (one per served handle, the server's own) and of the
    /// attacher's wake event (first contacts, the server's own).
    pub fn notifiers(&self) -> usize {
        self.max_clients + FIRST_CONTACT_SLOTS + 1
    }
}

/// Requests one client may have in flight.
pub const MAX_ACTIVE_REQUESTS_PER_CLIENT: usize = 16;
/// Requests one client may have in flight on the catalog and attach services.
pub const BYTE_REQUESTS_PER_CLIENT: usize = 2;

/// The service of one client handle: `torqued/client/<client>/<handle>`, where `client` is
/// unique to the client's process and `handle` counts its handles.
pub fn client_model_service_name(client: &str, handle: u64) -> String {
    format!("{CLIENT_SERVICE_PREFIX}{client}/{handle}")
}

/// Nodes one client's service is set up for: the client, the server, and a new server that
/// takes over before a dead one's port is cleaned up.
const CLIENT_SERVICE_NODES: usize = 4;

/// Instance names become file-name prefixes: letters, digits, `-` and `_`, 1 to 48 characters.
pub fn validate_instance(instance: &str) -> Result<(), String> {
    let ok = !instance.is_empty()
        && instance.len() <= 48
        && instance
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || c == '-' || c == '_');
    if ok {
        Ok(())
    } else {
        Err(format!(
            "instance '{instance}' must be 1-48 characters of letters, digits, '-' or '_'"
        ))
    }
}

/// The root directory of an instance (its iceoryx2 root path), without a trailing `/`: in
/// `$XDG_RUNTIME_DIR/torqued` or `/tmp/torqued-<uid>` ([`crate::root_path`]).
pub use crate::root_path::root_dir;

/// Where iceoryx2 puts an instance's shared-memory files.
pub const SHM_DIR: &str = "/dev/shm";

/// The prefix of every file iceoryx2 creates for an instance (in [`SHM_DIR`] and the root
/// directory): `tqd_<instance>_`.
pub fn file_prefix(instance: &str) -> String {
    format!("tqd_{instance}_")
}

/// Whether `name` (a file name in [`SHM_DIR`]) is one of `instance`'s: its prefix, then the
/// 40-digit hex hash iceoryx2 puts after it, then `_` or `.` (the hash keeps instance `a` from
/// matching instance `a_b`'s files). Returns the part after the hash.
pub fn instance_file_tail<'n>(instance: &str, name: &'n str) -> Option<&'n str> {
    let rest = name.strip_prefix(&file_prefix(instance))?;
    if rest.len() <= 40 || !rest.is_char_boundary(40) {
        return None;
    }
    let (hash, tail) = rest.split_at(40);
    (hash.bytes().all(|b| b.is_ascii_hexdigit())
        && (tail.starts_with('_') || tail.starts_with('.')))
    .then_some(tail)
}

/// The iceoryx2 configuration of an instance: its own file prefix and root directory, so
/// instances never see each other. Always passed explicitly, so no config file is read.
pub fn iceoryx_config(instance: &str) -> Result<Config, String> {
    validate_instance(instance)?;
    let mut config = Config::default();
    config.global.prefix = FileName::new(file_prefix(instance).as_bytes())
        .map_err(|e| format!("instance '{instance}': {e:?}"))?;
    let root = format!("{}/", root_dir(instance));
    config
        .global
        .set_root_path(&Path::new(root.as_bytes()).map_err(|e| format!("{root}: {e:?}"))?);
    Ok(config)
}

/// A model's request-response service.
pub type ModelServiceFactory<S> =
    request_response::PortFactory<S, [f64], RequestHeader, [f64], ResponseHeader>;
/// A request-response service of bytes both ways (the catalog, attach).
pub type ByteServiceFactory<S> = request_response::PortFactory<S, [u8], (), [u8], ()>;
/// The catalog's request-response service.
pub type CatalogServiceFactory<S> = ByteServiceFactory<S>;

/// Opens one client's model service (`name`, see [`client_model_service_name`]) with the
/// protocol's QoS: the client creates it (`create`) or, after a restart of the server, finds
/// the one it holds; the server opens it, and fails if it does not exist or has other QoS.
/// One client and one server.
pub fn model_service<S: iceoryx2::service::Service>(
    node: &Node<S>,
    name: &str,
    create: bool,
) -> Result<ModelServiceFactory<S>, String> {
    let service_name: ServiceName = name.try_into().map_err(|e| format!("{name}: {e:?}"))?;
    let builder = node
        .service_builder(&service_name)
        .request_response::<[f64], [f64]>()
        .request_user_header::<RequestHeader>()
        .response_user_header::<ResponseHeader>()
        .max_clients(1)
        .max_servers(1)
        .max_nodes(CLIENT_SERVICE_NODES)
        .max_active_requests_per_client(MAX_ACTIVE_REQUESTS_PER_CLIENT)
        .max_loaned_requests(MAX_ACTIVE_REQUESTS_PER_CLIENT)
        // One response per request, read once: iceoryx2 sizes the server's data segment and
        // every connection by these (the defaults, 2 and 2, double both).
        .max_response_buffer_size(1)
        .max_borrowed_responses_per_pending_response(1)
        .enable_fire_and_forget_requests(false);
    if create {
        builder
            .open_or_create()
            .map_err(|e| format!("{name}: {e:?}"))
    } else {
        builder.open().map_err(|e| format!("{name}: {e:?}"))
    }
}

/// The attach service's request-response service.
pub type AttachServiceFactory<S> = ByteServiceFactory<S>;

/// Opens the attach service; `serve`: the server's sizes, creating it if it does not exist.
pub fn attach_service<S: iceoryx2::service::Service>(
    node: &Node<S>,
    serve: Option<&Capacity>,
) -> Result<AttachServiceFactory<S>, String> {
    byte_service(node, ATTACH_SERVICE_NAME, serve)
}

/// Opens the catalog service; `serve`: the server's sizes, creating it if it does not exist.
pub fn catalog_service<S: iceoryx2::service::Service>(
    node: &Node<S>,
    serve: Option<&Capacity>,
) -> Result<CatalogServiceFactory<S>, String> {
    byte_service(node, CATALOG_SERVICE_NAME, serve)
}

/// A request-response service of bytes both ways, with [`BYTE_REQUESTS_PER_CLIENT`] requests
/// per client in flight and one answer each (the catalog's and the attach service's QoS).
/// Clients ask for no sizes: a service of any size opens.
fn byte_service<S: iceoryx2::service::Service>(
    node: &Node<S>,
    name: &str,
    serve: Option<&Capacity>,
) -> Result<ByteServiceFactory<S>, String> {
    let service_name: ServiceName = name.try_into().map_err(|e| format!("{name}: {e:?}"))?;
    let builder = node
        .service_builder(&service_name)
        .request_response::<[u8], [u8]>()
        .max_active_requests_per_client(BYTE_REQUESTS_PER_CLIENT)
        .max_loaned_requests(BYTE_REQUESTS_PER_CLIENT)
        .max_response_buffer_size(1)
        .max_borrowed_responses_per_pending_response(1)
        .enable_fire_and_forget_requests(false);
    match serve {
        Some(capacity) => builder
            .max_clients(capacity.byte_clients())
            .max_servers(1)
            .max_nodes(capacity.nodes())
            .open_or_create()
            .map_err(|e| format!("{name}: {e:?}")),
        None => builder.open().map_err(|e| format!("{name}: {e:?}")),
    }
}

/// Opens the wake event of an instance; `serve`: the server's sizes, creating it if it does not
/// exist.
pub fn wake_event_service<S: iceoryx2::service::Service>(
    node: &Node<S>,
    serve: Option<&Capacity>,
) -> Result<event::PortFactory<S>, String> {
    event_service(node, WAKE_EVENT_NAME, serve)
}

/// Opens the attacher's wake event of an instance; `serve`: the server's sizes, creating it if
/// it does not exist.
pub fn attacher_wake_event_service<S: iceoryx2::service::Service>(
    node: &Node<S>,
    serve: Option<&Capacity>,
) -> Result<event::PortFactory<S>, String> {
    event_service(node, ATTACHER_WAKE_EVENT_NAME, serve)
}

fn event_service<S: iceoryx2::service::Service>(
    node: &Node<S>,
    name: &str,
    serve: Option<&Capacity>,
) -> Result<event::PortFactory<S>, String> {
    let service_name: ServiceName = name.try_into().map_err(|e| format!("{name}: {e:?}"))?;
    let builder = node.service_builder(&service_name).event();
    match serve {
        Some(capacity) => builder
            .max_notifiers(capacity.notifiers())
            .max_listeners(2)
            .max_nodes(capacity.nodes())
            .open_or_create()
            .map_err(|e| format!("{name}: {e:?}")),
        None => builder.open().map_err(|e| format!("{name}: {e:?}")),
    }
}
