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

/// Clients, nodes and in-flight requests a service is set up for.
pub const MAX_CLIENTS: usize = 64;
/// Nodes (processes) an instance is set up for.
pub const MAX_NODES: usize = 128;
/// Requests one client may have in flight.
pub const MAX_ACTIVE_REQUESTS_PER_CLIENT: usize = 16;

/// `torqued/model/<name>`.
pub fn model_service_name(model: &str) -> String {
    format!("torqued/model/{model}")
}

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

/// Where every instance's root directory lives.
pub const ROOT_PARENT: &str = "/tmp/torqued";

/// The root directory of an instance (its iceoryx2 root path), without a trailing `/`.
pub fn root_dir(instance: &str) -> String {
    format!("{ROOT_PARENT}/{instance}")
}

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
/// The catalog's request-response service.
pub type CatalogServiceFactory<S> = request_response::PortFactory<S, [u8], (), [u8], ()>;

/// Opens a model's service with the protocol's QoS: `serve` (the server) creates it, or takes
/// over the one that clients of an earlier server still hold open (a restart); otherwise (a
/// client) it must exist.
pub fn model_service<S: iceoryx2::service::Service>(
    node: &Node<S>,
    model: &str,
    serve: bool,
) -> Result<ModelServiceFactory<S>, String> {
    let name = model_service_name(model);
    let service_name: ServiceName = name
        .as_str()
        .try_into()
        .map_err(|e| format!("{name}: {e:?}"))?;
    let builder = node
        .service_builder(&service_name)
        .request_response::<[f64], [f64]>()
        .request_user_header::<RequestHeader>()
        .response_user_header::<ResponseHeader>()
        .max_clients(MAX_CLIENTS)
        .max_servers(1)
        .max_nodes(MAX_NODES)
        .max_active_requests_per_client(MAX_ACTIVE_REQUESTS_PER_CLIENT)
        .max_loaned_requests(MAX_ACTIVE_REQUESTS_PER_CLIENT)
        // One response per request, read once: iceoryx2 sizes the server's data segment and
        // every connection by these (the defaults, 2 and 2, double both).
        .max_response_buffer_size(1)
        .max_borrowed_responses_per_pending_response(1)
        .enable_fire_and_forget_requests(false);
    if serve {
        builder
            .open_or_create()
            .map_err(|e| format!("{name}: {e:?}"))
    } else {
        builder.open().map_err(|e| format!("{name}: {e:?}"))
    }
}

/// Opens the catalog service (`serve`: creating it if it does not exist).
pub fn catalog_service<S: iceoryx2::service::Service>(
    node: &Node<S>,
    serve: bool,
) -> Result<CatalogServiceFactory<S>, String> {
    let service_name: ServiceName = CATALOG_SERVICE_NAME
        .try_into()
        .map_err(|e| format!("{CATALOG_SERVICE_NAME}: {e:?}"))?;
    let builder = node
        .service_builder(&service_name)
        .request_response::<[u8], [u8]>()
        .max_clients(MAX_CLIENTS)
        .max_servers(1)
        .max_nodes(MAX_NODES)
        .max_active_requests_per_client(2)
        .max_loaned_requests(2)
        .max_response_buffer_size(1)
        .max_borrowed_responses_per_pending_response(1)
        .enable_fire_and_forget_requests(false);
    if serve {
        builder
            .open_or_create()
            .map_err(|e| format!("{CATALOG_SERVICE_NAME}: {e:?}"))
    } else {
        builder
            .open()
            .map_err(|e| format!("{CATALOG_SERVICE_NAME}: {e:?}"))
    }
}

/// Opens the wake event of an instance (`serve`: creating it if it does not exist).
pub fn wake_event_service<S: iceoryx2::service::Service>(
    node: &Node<S>,
    serve: bool,
) -> Result<event::PortFactory<S>, String> {
    let service_name: ServiceName = WAKE_EVENT_NAME
        .try_into()
        .map_err(|e| format!("{WAKE_EVENT_NAME}: {e:?}"))?;
    let builder = node
        .service_builder(&service_name)
        .event()
        .max_notifiers(MAX_CLIENTS)
        .max_listeners(2)
        .max_nodes(MAX_NODES);
    if serve {
        builder
            .open_or_create()
            .map_err(|e| format!("{WAKE_EVENT_NAME}: {e:?}"))
    } else {
        builder
            .open()
            .map_err(|e| format!("{WAKE_EVENT_NAME}: {e:?}"))
    }
}
