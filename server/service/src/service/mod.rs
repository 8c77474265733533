//! The iceoryx2 service: every client handle has a request-response service of its own, which
//! the attacher thread attaches on request and hands to the service thread; the service thread
//! answers every request; batches are evaluated on the worker pool, reading the request's
//! shared memory and writing the loaned response's shared memory in place.
//!
//! - `ports`: the port and sample types; `serve_loop`: the loop; `answer`: one request;
//! - `attacher`: clients coming and going (catalog, attach requests);
//! - `handles`: the client ports as the service thread holds them;
//! - `batches`: large batches in progress; [`request`]: checks; `catalog`: the catalog;
//! - `memory`: the shared-memory limit checked before a large response is written.

mod answer;
mod attacher;
mod batches;
mod catalog;
mod exchange;
mod handle_services;
mod memory;
mod payload;
pub(crate) mod ports;
pub mod request;
mod serve_loop;

use std::sync::atomic::AtomicBool;
use std::sync::{mpsc, Arc, Mutex};
use std::thread::JoinHandle;

use anyhow::{anyhow, Context};
use iceoryx2::prelude::*;
use torqued_dynamics::model::source::load_model;
use torqued_dynamics::model::{Model, RootJoint};
use torqued_dynamics::pool::{KernelChoice, Pool};
use torqued_shared::attach::MAX_ATTACH_ANSWER;
use torqued_shared::catalog::Catalog;
use torqued_shared::services::{
    attach_service, attacher_wake_event_service, catalog_service, iceoryx_config,
    wake_event_service, ATTACH_SERVICE_NAME,
};
use tracing::{info, warn};

use crate::config::{Mode, Settings};
use attacher::{Attacher, ServedModel};
use batches::InFlight;
use catalog::catalog_entry;
use handle_services::{HandleChannels, HandleService};
use ports::{ByteServer, Ipc};

/// Room in the catalog's slots beyond its JSON at start-up, for the payloads attached later
/// (each adds its link, mass and inertia: a few hundred bytes).
const CATALOG_HEADROOM: usize = 16 * 1024;

/// How long start-up waits for the first clean-up of dead processes' nodes.
const FIRST_CLEANUP_WAIT: std::time::Duration = std::time::Duration::from_secs(3);

/// How long stopping waits for the attacher and the housekeeping threads together: with the
/// exit's clean-up ([`EXIT_CLEANUP_WAIT`]) a stop request (SIGTERM, SIGINT, SIGHUP) is carried
/// out within a second whatever they are doing.
pub(crate) const STOP_WAIT: std::time::Duration = std::time::Duration::from_millis(250);

/// How long a clean exit waits for the clean-up of dead clients' nodes.
const EXIT_CLEANUP_WAIT: std::time::Duration = std::time::Duration::from_millis(250);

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

/// A listener that cannot be created. Its socket's path holds the instance's name twice, under
/// the root directory, and must fit the 107 bytes of a Unix socket address: with a long root
/// (`$XDG_RUNTIME_DIR`) or instance name it does not, and iceoryx2 only says "failed".
fn listener_error(
    what: &str,
    instance: &str,
    error: iceoryx2::port::listener::ListenerCreateError,
) -> anyhow::Error {
    let root = torqued_shared::services::root_dir(instance);
    anyhow!(
        "cannot create {what}: {error:?} (its socket lives under {root}: if the instance name \
         ({} characters) or that directory is long, the socket's path may exceed the 107 bytes \
         Unix allows; try a shorter --instance)",
        instance.len()
    )
}

/// A server port that cannot be created: a live server already has one (each service takes
/// one server), or something else.
fn server_port_error(
    instance: &str,
    service: &str,
    error: iceoryx2::service::port_factory::server::ServerCreateError,
) -> anyhow::Error {
    match error {
        iceoryx2::service::port_factory::server::ServerCreateError::ExceedsMaxSupportedServers => {
            anyhow!(
                "another torqued is serving instance '{instance}' (its '{service}' service has a \
             live server): stop it, or choose another --instance"
            )
        }
        e => anyhow!("cannot create the server port of '{service}': {e:?}"),
    }
}

/// Loads every model of `settings`, each with its root joint: `--root-joint NAME=KIND` for the
/// name it is served under, else the config file's `root_joint`, else fixed. A `--root-joint`
/// that names no served model is an error that lists them.
fn load_models(settings: &Settings) -> anyhow::Result<Vec<Arc<Model>>> {
    let mut models = Vec::with_capacity(settings.models.len());
    for choice in &settings.models {
        let spec = &choice.spec;
        let load = |root_joint: RootJoint| {
            let mut options = settings.load;
            options.build.root_joint = root_joint;
            load_model(spec, options).with_context(|| format!("model '{spec}'"))
        };
        let mut model = load(choice.root_joint.unwrap_or_default())?;
        // The served name is known once the model is loaded (a URDF names its robot).
        if let Some((_, root_joint)) = settings
            .root_joints
            .iter()
            .rev()
            .find(|(name, _)| name == model.name())
        {
            if *root_joint != model.root_joint() {
                model = load(*root_joint)?;
            }
        }
        models.push(Arc::new(model));
    }
    for (name, _) in &settings.root_joints {
        if !models.iter().any(|m| m.name() == name) {
            let served: Vec<&str> = models.iter().map(|m| m.name()).collect();
            anyhow::bail!(
                "--root-joint {name}=…: no model is served as '{name}' (served: {})",
                served.join(", ")
            );
        }
    }
    Ok(models)
}

/// `torqued serve`: loads the models, then serves until SIGINT/SIGTERM.
pub fn run(instance: &str, settings: &Settings) -> anyhow::Result<()> {
    crate::logging::init_logging();
    let models = load_models(settings)?;
    for model in &models {
        for warning in model.warnings() {
            warn!(model = %model.name(), "{warning}");
        }
    }
    let shutdown = Arc::new(AtomicBool::new(false));
    // A closed terminal (SIGHUP) stops the server as SIGTERM does: cleanly, files removed.
    for signal in [
        signal_hook::consts::SIGINT,
        signal_hook::consts::SIGTERM,
        signal_hook::consts::SIGHUP,
    ] {
        signal_hook::flag::register(signal, shutdown.clone())?;
    }
    let server = match Server::new(instance, models, settings) {
        Ok(server) => server,
        Err(refused) => {
            // What the attempt made goes, unless another process uses the instance.
            let _ = crate::leftovers::cleanup(instance, EXIT_CLEANUP_WAIT);
            return Err(refused);
        }
    };
    server.serve(&shutdown)?;
    // The server's node is gone: leave nothing behind unless clients still hold handles (the
    // nodes of clients that died are cleaned up first, within the second a stop is given).
    let removal = crate::leftovers::cleanup(instance, EXIT_CLEANUP_WAIT)?;
    if removal.live_nodes > 0 {
        info!(
            live_nodes = removal.live_nodes,
            "clients still hold the instance; its files stay for them"
        );
    }
    Ok(())
}

/// A running server: the service thread's state (client handles, worker pool, batches in
/// progress) and the attacher thread.
pub struct Server {
    /// One per attached client handle.
    handles: Vec<HandleService>,
    handle_channels: HandleChannels,
    /// What the catalog says (each model's version included: every answer carries it).
    catalog: Catalog,
    /// The catalog's JSON, which the attacher answers with.
    catalog_json: Arc<Mutex<Vec<u8>>>,
    /// The catalog port's slot size: the JSON at start-up plus room for payloads.
    catalog_capacity: usize,
    /// The current request's loads (reused: no allocation per request).
    loads: torqued_dynamics::loads::Loads,
    /// The kinematics query of the request being answered (reused: its link list keeps its
    /// allocation).
    query: torqued_dynamics::algorithm::kinematics::KinematicsQuery,
    wake_listener: Option<iceoryx2::port::listener::Listener<Ipc>>,
    pool: Pool,
    memory: memory::MemoryGuard,
    in_flight: Vec<InFlight>,
    /// Under `--realtime-priority` with workers: large batches are evaluated by the workers
    /// only, never by the service thread (see `start_batch`).
    batches_on_workers: bool,
    /// `--shared-payloads`: a payload change replaces the served model for every client
    /// (otherwise it is the handle's own: see `payload`).
    shared_payloads: bool,
    mode: Mode,
    max_batch: usize,
    /// Client handles served at once (`--max-clients`).
    max_clients: usize,
    attacher: Option<JoinHandle<()>>,
    stop_attacher: Arc<AtomicBool>,
    /// The sweeper and cleaner threads ([`crate::dead_processes`]).
    housekeeping: Option<crate::dead_processes::Housekeeping>,
    _wake: Option<iceoryx2::service::port_factory::event::PortFactory<Ipc>>,
    /// Serving over Zenoh too (`--zenoh-listen`, `--zenoh-connect`, `--zenoh-config`).
    zenoh: Option<crate::zenoh_front::ZenohFront>,
}

impl std::fmt::Debug for Server {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Server")
            .field("models", &self.pool.models().len())
            .field("handles", &self.handles.len())
            .field("mode", &self.mode)
            .finish()
    }
}

impl Server {
    /// Sets the instance up (its private root directory, iceoryx2 node, the catalog and attach
    /// services and, in wait mode, the wake-up event), starts the worker pool and the attacher
    /// thread.
    pub fn new(
        instance: &str,
        models: Vec<Arc<Model>>,
        settings: &Settings,
    ) -> anyhow::Result<Server> {
        check_model_names(&models)?;
        let config = iceoryx_config(instance).map_err(|e| anyhow!(e))?;
        crate::root_dir::prepare(instance, settings.group)?;
        // Files of this instance planted by another user are refused before any is opened.
        crate::shm_files::make_private(instance, settings.group)?;
        if let Err(e) = crate::dead_processes::make_instance_config_global(instance) {
            warn!("dead nodes without details will not be cleaned up: {e:#}");
        }
        let node = NodeBuilder::new()
            .config(&config)
            .signal_handling_mode(SignalHandlingMode::Disabled)
            .create::<Ipc>()
            .map_err(|e| anyhow!("cannot create the iceoryx2 node: {e:?}"))?;
        // Leftovers of a server or clients that crashed on this instance: a killed server's
        // ports are removed from the services, so that this server can take them over. The
        // clean-up runs on the cleaner thread from now on; the first is waited for here, but
        // never without a bound (see `crate::dead_processes`).
        crate::dead_processes::remove_half_made_files(instance);
        let housekeeping =
            crate::dead_processes::Housekeeping::start(instance, settings.housekeeping_period)
                .context("cannot start the housekeeping threads")?;
        if !housekeeping.wait_for_cleanup(FIRST_CLEANUP_WAIT) {
            warn!(
                "the clean-up of dead processes' nodes has not finished after \
                 {FIRST_CLEANUP_WAIT:?}; starting without it"
            );
        }

        let catalog_document = Catalog {
            protocol_version: torqued_shared::PROTOCOL_VERSION,
            mode: settings.mode.name().to_string(),
            max_batch: settings.max_batch,
            workers: settings.workers,
            shared_payloads: settings.shared_payloads,
            models: models.iter().map(|m| catalog_entry(m, 0)).collect(),
        };
        let catalog_json = serde_json::to_vec(&catalog_document)?;
        let catalog_capacity = catalog_json.len() + CATALOG_HEADROOM;
        let catalog = catalog_service(&node, Some(&settings.capacity))
            .map_err(|e| anyhow!("cannot open the catalog service: {e}"))?;
        // Every answer is the same JSON: one fixed-size segment (a growable one is 255
        // segments, and iceoryx2 walks every slot of every segment when a client leaves).
        let catalog_server = byte_server(&catalog, catalog_capacity, &settings.capacity)
            .map_err(|e| server_port_error(instance, "catalog", e))?;
        let attach = attach_service(&node, Some(&settings.capacity))
            .map_err(|e| anyhow!("cannot open the attach service: {e}"))?;
        let attach_server = byte_server(&attach, MAX_ATTACH_ANSWER, &settings.capacity)
            .map_err(|e| server_port_error(instance, ATTACH_SERVICE_NAME, e))?;
        let (wake, wake_listener) = match settings.mode {
            Mode::Spin => (None, None),
            Mode::Wait => {
                let wake =
                    wake_event_service(&node, Some(&settings.capacity)).map_err(|e| anyhow!(e))?;
                let listener = wake
                    .listener_builder()
                    .create()
                    .map_err(|e| listener_error("the wake listener", instance, e))?;
                (Some(wake), Some(listener))
            }
        };
        let wake_notifier = match &wake {
            Some(wake) => Some(
                wake.notifier_builder()
                    .create()
                    .map_err(|e| anyhow!("cannot create the wake notifier: {e:?}"))?,
            ),
            None => None,
        };
        let attacher_wake =
            attacher_wake_event_service(&node, Some(&settings.capacity)).map_err(|e| anyhow!(e))?;
        let attacher_listener = attacher_wake
            .listener_builder()
            .create()
            .map_err(|e| listener_error("the attacher's listener", instance, e))?;
        let attacher_notifier = attacher_wake
            .notifier_builder()
            .create()
            .map_err(|e| anyhow!("cannot create the attacher's notifier: {e:?}"))?;
        // iceoryx2 makes its global management segment writable by every user.
        crate::shm_files::make_private(instance, settings.group)?;
        let catalog_json = Arc::new(Mutex::new(catalog_json));
        let (arriving_tx, arriving) = mpsc::channel();
        let (leaving, leaving_rx) = mpsc::channel();
        let stop_attacher = Arc::new(AtomicBool::new(false));
        // Started before the service thread is pinned or made real-time (threads inherit both):
        // the attacher's work (setting connections up and down) must never take a core the
        // service thread is waiting for.
        let attacher = Attacher {
            node,
            attach_server,
            catalog_server,
            catalog_json: catalog_json.clone(),
            models: models
                .iter()
                .map(|m| ServedModel {
                    name: m.name().to_string(),
                    dof: m.dof(),
                    nq: m.nq(),
                })
                .collect(),
            max_batch: settings.max_batch,
            capacity: settings.capacity,
            arriving: arriving_tx,
            leaving: leaving_rx,
            wake: wake_notifier,
            listener: attacher_listener,
            housekeeping_period: settings.housekeeping_period,
            realtime_priority: settings.realtime_priority,
            handles_per_client: std::collections::HashMap::new(),
            _attach: attach,
            _catalog: catalog,
            _attacher_wake: attacher_wake,
        }
        .start(stop_attacher.clone())
        .context("cannot start the attacher thread")?;
        let pool = Pool::with_pinning(
            models.clone(),
            settings.workers,
            KernelChoice::Auto,
            settings.pin_cores,
        );
        if settings.pin_cores && !torqued_dynamics::pool::pin_current_thread(0) {
            warn!("could not pin the service thread to core 0");
        }
        // After the workers are started: threads inherit their creator's policy.
        if let Some(priority) = settings.realtime_priority {
            let allowed = match settings.mode {
                Mode::Spin => crate::realtime::check_spin_allowed(crate::realtime::throttling()),
                Mode::Wait => Ok(()),
            };
            if let Err(refused) =
                allowed.and_then(|()| crate::realtime::make_current_thread_realtime(priority))
            {
                attacher::stop(attacher, &stop_attacher, &attacher_notifier, STOP_WAIT);
                housekeeping.stop(STOP_WAIT);
                return Err(refused);
            }
            if pool.threads() < 2 {
                warn!(
                    "no worker threads (--workers 1): the SCHED_FIFO service thread evaluates the large batches \
                     itself, and under a steady stream of them the kernel's real-time \
                     throttling stops it for part of every period"
                );
            }
            info!(priority, "service thread under SCHED_FIFO");
        }
        let batches_on_workers = settings.realtime_priority.is_some() && pool.threads() > 1;
        let zenoh = match &settings.zenoh {
            Some(zenoh_settings) => {
                let notifier = match &wake {
                    Some(wake) => Some(
                        wake.notifier_builder()
                            .create()
                            .map_err(|e| anyhow!("cannot create the wake notifier: {e:?}"))?,
                    ),
                    None => None,
                };
                let names: Vec<String> = models.iter().map(|m| m.name().to_string()).collect();
                // The largest request: a full batch of the widest operation (three fields), and
                // room for loads and links after it.
                let widest = models
                    .iter()
                    .map(|m| m.nq() + 2 * m.dof())
                    .max()
                    .unwrap_or(0);
                let max_request_values = settings.max_batch.saturating_mul(widest) + (1 << 20);
                match crate::zenoh_front::ZenohFront::open(
                    zenoh_settings,
                    &names,
                    max_request_values,
                    catalog_json.clone(),
                    notifier,
                ) {
                    Ok(front) => Some(front),
                    Err(refused) => {
                        attacher::stop(attacher, &stop_attacher, &attacher_notifier, STOP_WAIT);
                        housekeeping.stop(STOP_WAIT);
                        return Err(refused);
                    }
                }
            }
            None => None,
        };

        info!(
            instance,
            mode = settings.mode.name(),
            workers = settings.workers,
            max_batch = settings.max_batch,
            shared_payloads = settings.shared_payloads,
            "torqued serving"
        );
        for model in &models {
            info!(model = %model.name(), dof = model.dof(), "model");
        }
        Ok(Server {
            handles: Vec::with_capacity(settings.capacity.max_clients),
            handle_channels: HandleChannels {
                arriving,
                leaving,
                wake_attacher: attacher_notifier,
            },
            catalog: catalog_document,
            catalog_json,
            catalog_capacity,
            loads: torqued_dynamics::loads::Loads::default(),
            query: torqued_dynamics::algorithm::kinematics::KinematicsQuery::Frames(Vec::new()),
            wake_listener,
            pool,
            memory: memory::MemoryGuard::new(instance, settings.max_shared_memory),
            in_flight: Vec::with_capacity(settings.capacity.max_clients),
            batches_on_workers,
            shared_payloads: settings.shared_payloads,
            mode: settings.mode,
            max_batch: settings.max_batch,
            max_clients: settings.capacity.max_clients,
            attacher: Some(attacher),
            stop_attacher,
            housekeeping: Some(housekeeping),
            _wake: wake,
            zenoh,
        })
    }
}

/// A server port on a bytes-both-ways service (catalog, attach) whose answers are at most
/// `capacity` bytes: one fixed-size segment.
fn byte_server(
    service: &torqued_shared::services::ByteServiceFactory<Ipc>,
    slot_len: usize,
    capacity: &torqued_shared::services::Capacity,
) -> Result<ByteServer, iceoryx2::service::port_factory::server::ServerCreateError> {
    let byte_clients = capacity.byte_clients();
    service
        .server_builder()
        .initial_max_slice_len(slot_len)
        .allocation_strategy(AllocationStrategy::Static)
        .max_loaned_responses_per_request(1)
        .override_response_preallocation(move |_| {
            byte_clients * torqued_shared::services::BYTE_REQUESTS_PER_CLIENT
        })
        .create()
}
