//! The connection to one torqued instance: the node, the catalog and the options.

use std::rc::Rc;
use std::time::{Duration, Instant};

use iceoryx2::prelude::*;
use torqued_shared::catalog::{Catalog, CatalogModel};
use torqued_shared::services::{catalog_service, iceoryx_config, wake_event_service};
use torqued_shared::PROTOCOL_VERSION;

use crate::error::{transport, ClientError};
use crate::model::ModelHandle;

/// How a client waits for its answer.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Polling {
    /// Busy-poll for up to 200 µs (10 µs for batches), then poll between yields of the core
    /// for 300 µs, then sleep between polls: lowest latency.
    #[default]
    Spin,
    /// Sleep between polls from the start: frees the core, costs latency.
    Sleep,
}

/// Options of a connection.
#[derive(Debug, Clone, Copy)]
pub struct ClientOptions {
    pub polling: Polling,
    /// How long to wait for any answer.
    pub timeout: Duration,
    /// Round trips made when a model handle is opened, so that the first real request does
    /// not pay for setting up the connection.
    pub warmup_round_trips: usize,
}

impl Default for ClientOptions {
    fn default() -> Self {
        ClientOptions {
            polling: Polling::Spin,
            timeout: Duration::from_secs(5),
            warmup_round_trips: 8,
        }
    }
}

pub(crate) struct Connection {
    pub(crate) instance: String,
    pub(crate) node: Node<ipc::Service>,
    pub(crate) catalog: Catalog,
    pub(crate) options: ClientOptions,
    pub(crate) wake: Option<iceoryx2::port::notifier::Notifier<ipc::Service>>,
    _wake_service: Option<iceoryx2::service::port_factory::event::PortFactory<ipc::Service>>,
}

/// A connection to a torqued server.
pub struct Client {
    pub(crate) connection: Rc<Connection>,
}

impl std::fmt::Debug for Client {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Client")
            .field("instance", &self.connection.instance)
            .field("models", &self.connection.catalog.models.len())
            .finish()
    }
}

impl Client {
    /// Connects to the server of `instance` with default options.
    pub fn connect(instance: &str) -> Result<Client, ClientError> {
        Client::connect_with(instance, ClientOptions::default())
    }

    pub fn connect_with(instance: &str, options: ClientOptions) -> Result<Client, ClientError> {
        // iceoryx2 would log a failed open on stderr; the error returned here says it all.
        set_log_level(LogLevel::Fatal);
        let unavailable = |reason: String| ClientError::ServerUnavailable {
            instance: instance.to_string(),
            reason,
        };
        let config = iceoryx_config(instance).map_err(unavailable)?;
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
        Ok(Client {
            connection: Rc::new(Connection {
                instance: instance.to_string(),
                node,
                catalog,
                options,
                wake,
                _wake_service: wake_service,
            }),
        })
    }

    pub fn instance(&self) -> &str {
        &self.connection.instance
    }

    /// What the server holds and how it runs.
    pub fn catalog(&self) -> &Catalog {
        &self.connection.catalog
    }

    pub fn models(&self) -> &[CatalogModel] {
        &self.connection.catalog.models
    }

    /// Opens a handle for one served model (warms the connection up).
    pub fn model(&self, name: &str) -> Result<ModelHandle, ClientError> {
        let info = self
            .models()
            .iter()
            .find(|m| m.name == name)
            .cloned()
            .ok_or_else(|| ClientError::ModelNotFound {
                name: name.to_string(),
                served: self
                    .models()
                    .iter()
                    .map(|m| m.name.as_str())
                    .collect::<Vec<_>>()
                    .join(", "),
            })?;
        ModelHandle::open(self.connection.clone(), info)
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
        .allocation_strategy(AllocationStrategy::PowerOfTwo)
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
