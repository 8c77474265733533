//! The connection to one torqued instance: its node, the catalog it was given and the options.

use std::time::{Duration, Instant};

use iceoryx2::prelude::*;
use torqued_shared::catalog::Catalog;
use torqued_shared::services::{catalog_service, iceoryx_config, root_dir, wake_event_service};
use torqued_shared::PROTOCOL_VERSION;

use crate::error::{transport, ClientError};
use crate::options::ClientOptions;

/// What every handle of one client shares.
pub(crate) struct Connection {
    pub(crate) instance: String,
    pub(crate) node: Node<ipc::Service>,
    pub(crate) catalog: Catalog,
    pub(crate) options: ClientOptions,
    pub(crate) wake: Option<iceoryx2::port::notifier::Notifier<ipc::Service>>,
    _wake_service: Option<iceoryx2::service::port_factory::event::PortFactory<ipc::Service>>,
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
        let service = catalog_service(&node, false)
            .map_err(|_| unavailable("its catalog service does not exist".into()))?;
        let catalog = fetch_catalog(instance, &node, &service, options.timeout)?;
        if catalog.protocol_version != PROTOCOL_VERSION {
            return Err(ClientError::ProtocolMismatch {
                server: catalog.protocol_version,
                client: PROTOCOL_VERSION,
            });
        }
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
        Ok(Connection {
            instance: instance.to_string(),
            node,
            catalog,
            options,
            wake,
            _wake_service: wake_service,
        })
    }
}

fn fetch_catalog(
    instance: &str,
    node: &Node<ipc::Service>,
    service: &torqued_shared::services::CatalogServiceFactory<ipc::Service>,
    timeout: Duration,
) -> Result<Catalog, ClientError> {
    let port = service
        .client_builder()
        .initial_max_slice_len(1)
        .allocation_strategy(AllocationStrategy::Static)
        .create()
        .map_err(|e| transport("catalog client", e))?;
    let request = port
        .loan_slice_uninit(1)
        .map_err(|e| transport("catalog request", e))?
        .write_from_fn(|_| 0u8);
    let pending = request.send().map_err(|e| transport("catalog send", e))?;
    let deadline = Instant::now() + timeout;
    loop {
        match pending.receive() {
            Ok(Some(response)) => {
                return serde_json::from_slice(response.payload())
                    .map_err(|e| transport("catalog JSON", e));
            }
            Ok(None) => {}
            Err(e) => return Err(transport("catalog receive", e)),
        }
        if Instant::now() > deadline {
            return Err(ClientError::ServerNotAnswering {
                instance: instance.to_string(),
                timeout_ms: timeout.as_millis(),
            });
        }
        // The request reached no server, or the server went away before answering (a killed
        // one is seen once its node is cleaned up).
        if !pending.is_connected() {
            node.try_cleanup_dead_nodes();
            if let Ok(Some(response)) = pending.receive() {
                return serde_json::from_slice(response.payload())
                    .map_err(|e| transport("catalog JSON", e));
            }
            if !pending.is_connected() {
                return Err(ClientError::ServerUnavailable {
                    instance: instance.to_string(),
                    reason: "no server is attached to its catalog".into(),
                });
            }
        }
        std::thread::sleep(Duration::from_micros(50));
    }
}
