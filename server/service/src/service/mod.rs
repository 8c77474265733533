//! The iceoryx2 service: one request-response service per model plus a catalog, served from
//! one thread that owns every port; batches are evaluated on the worker pool, reading the
//! request's shared memory and writing the loaned response's shared memory in place.
//!
//! - `ports`: the port and sample types; `serve_loop`: the loop; `answer`: one request;
//! - `batches`: large batches in progress; [`request`]: checks; `catalog`: the catalog.

mod answer;
mod batches;
mod catalog;
mod ports;
pub mod request;
mod serve_loop;

use std::sync::atomic::AtomicBool;
use std::sync::Arc;
use std::time::Duration;

use anyhow::{anyhow, Context};
use iceoryx2::prelude::*;
use torqued_dynamics::model::source::load_model;
use torqued_dynamics::model::Model;
use torqued_dynamics::pool::{KernelChoice, Pool, MAX_RUNNING};
use torqued_shared::catalog::Catalog;
use torqued_shared::services::{
    catalog_service, iceoryx_config, model_service, model_service_name, wake_event_service,
};
use tracing::{debug, info, warn};

use crate::config::{Mode, Settings};
use batches::InFlight;
use catalog::catalog_entry;
use ports::{CatalogServer, ModelServer};

/// Longest model name (bytes): it becomes part of a service name and of file names.
pub const MAX_MODEL_NAME: usize = 64;

/// Served names must be unique, short enough for the service and file names they become, and
/// free of `/` and white space.
fn check_model_names(models: &[Arc<Model>]) -> anyhow::Result<()> {
    let mut seen = std::collections::HashSet::new();
    for model in models {
        let name = model.name();
        anyhow::ensure!(
            !name.is_empty(),
            "a model has an empty name (give one: NAME=PATH)"
        );
        anyhow::ensure!(
            name.len() <= MAX_MODEL_NAME,
            "model name '{name}' is too long ({} bytes; at most {MAX_MODEL_NAME}): serve it \
             under a shorter name with NAME=PATH",
            name.len()
        );
        anyhow::ensure!(
            !name.contains('/') && !name.chars().any(char::is_whitespace),
            "model name '{name}' contains '/' or white space: serve it under another name with \
             NAME=PATH"
        );
        anyhow::ensure!(
            seen.insert(name),
            "model name '{name}' is served twice: give one of them another name with NAME=PATH"
        );
    }
    Ok(())
}

/// `torqued serve`: loads the models, then serves until SIGINT/SIGTERM.
pub fn run(instance: &str, settings: &Settings) -> anyhow::Result<()> {
    crate::logging::init_logging();
    let models: Vec<Arc<Model>> = settings
        .models
        .iter()
        .map(|spec| {
            load_model(spec, settings.load)
                .map(Arc::new)
                .with_context(|| format!("model '{spec}'"))
        })
        .collect::<anyhow::Result<_>>()?;
    for model in &models {
        for warning in model.warnings() {
            warn!(model = %model.name(), "{warning}");
        }
    }
    let shutdown = Arc::new(AtomicBool::new(false));
    for signal in [signal_hook::consts::SIGINT, signal_hook::consts::SIGTERM] {
        signal_hook::flag::register(signal, shutdown.clone())?;
    }
    let server = Server::new(instance, models, settings)?;
    server.serve(&shutdown)?;
    // The server's node is gone: leave nothing behind unless clients still hold handles.
    let removal = crate::leftovers::remove_if_unused(instance);
    if removal.live_nodes > 0 {
        info!(
            live_nodes = removal.live_nodes,
            "clients still hold the instance; its files stay for them"
        );
    }
    Ok(())
}

/// A running server: its node, ports and worker pool.
pub struct Server {
    node: Node<ipc::Service>,
    model_servers: Vec<ModelServer>,
    catalog_server: CatalogServer,
    catalog_json: Vec<u8>,
    wake_listener: Option<iceoryx2::port::listener::Listener<ipc::Service>>,
    pool: Pool,
    in_flight: Vec<InFlight>,
    mode: Mode,
    max_batch: usize,
    housekeeping_period: Duration,
    // Keep the service factories alive as long as the ports.
    _services: Vec<torqued_shared::services::ModelServiceFactory<ipc::Service>>,
    _catalog: torqued_shared::services::CatalogServiceFactory<ipc::Service>,
    _wake: Option<iceoryx2::service::port_factory::event::PortFactory<ipc::Service>>,
}

impl std::fmt::Debug for Server {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Server")
            .field("models", &self.model_servers.len())
            .field("mode", &self.mode)
            .finish()
    }
}

impl Server {
    /// Sets the instance up (its private root directory, iceoryx2 node, one service per model,
    /// the catalog and, in wait mode, the wake-up event) and starts the worker pool.
    pub fn new(
        instance: &str,
        models: Vec<Arc<Model>>,
        settings: &Settings,
    ) -> anyhow::Result<Server> {
        check_model_names(&models)?;
        let config = iceoryx_config(instance).map_err(|e| anyhow!(e))?;
        crate::root_dir::prepare(instance, settings.group)?;
        let node = NodeBuilder::new()
            .config(&config)
            .signal_handling_mode(SignalHandlingMode::Disabled)
            .create::<ipc::Service>()
            .map_err(|e| anyhow!("cannot create the iceoryx2 node: {e:?}"))?;
        // Leftovers of a server or clients that crashed on this instance.
        node.try_cleanup_dead_nodes();

        let mut services = Vec::new();
        let mut model_servers = Vec::new();
        for model in &models {
            let service = model_service(&node, model.name(), true).map_err(|e| {
                anyhow!("cannot create service for '{}' ({e}); is another torqued serving instance '{instance}'?", model.name())
            })?;
            let server = service
                .server_builder()
                .initial_max_slice_len(model.dof().max(1) * 1024)
                .allocation_strategy(AllocationStrategy::PowerOfTwo)
                .create()
                .map_err(|e| anyhow!("cannot create server port for '{}': {e:?}", model.name()))?;
            debug!(model = %model.name(), "server port ready");
            services.push(service);
            model_servers.push(server);
        }
        let catalog = catalog_service(&node, true)
            .map_err(|e| anyhow!("cannot create the catalog ({e}); is another torqued serving instance '{instance}'?"))?;
        let catalog_server = catalog
            .server_builder()
            .initial_max_slice_len(4096)
            .allocation_strategy(AllocationStrategy::PowerOfTwo)
            .create()
            .map_err(|e| anyhow!("cannot create the catalog port: {e:?}"))?;
        let (wake, wake_listener) = match settings.mode {
            Mode::Spin => (None, None),
            Mode::Wait => {
                let wake = wake_event_service(&node, true).map_err(|e| anyhow!(e))?;
                let listener = wake
                    .listener_builder()
                    .create()
                    .map_err(|e| anyhow!("cannot create the wake listener: {e:?}"))?;
                (Some(wake), Some(listener))
            }
        };
        let pool = Pool::with_pinning(
            models.clone(),
            settings.workers,
            KernelChoice::Auto,
            settings.pin_cores,
        );
        if settings.pin_cores && !torqued_dynamics::pool::pin_current_thread(0) {
            warn!("could not pin the service thread to core 0");
        }
        let catalog_json = serde_json::to_vec(&Catalog {
            protocol_version: torqued_shared::PROTOCOL_VERSION,
            mode: settings.mode.name().to_string(),
            max_batch: settings.max_batch,
            workers: settings.workers,
            models: models.iter().map(|m| catalog_entry(m)).collect(),
        })?;
        info!(
            instance,
            mode = settings.mode.name(),
            workers = settings.workers,
            max_batch = settings.max_batch,
            "torqued serving"
        );
        for model in &models {
            info!(
                model = %model.name(),
                dof = model.dof(),
                service = %model_service_name(model.name()),
                "model"
            );
        }
        Ok(Server {
            node,
            model_servers,
            catalog_server,
            catalog_json,
            wake_listener,
            pool,
            in_flight: Vec::with_capacity(MAX_RUNNING),
            mode: settings.mode,
            max_batch: settings.max_batch,
            housekeeping_period: settings.housekeeping_period,
            _services: services,
            _catalog: catalog,
            _wake: wake,
        })
    }
}
