//! The iceoryx2 service loop: one request-response service per model plus a catalog, served
//! from one thread that owns every port; batches are evaluated on the worker pool, reading the
//! request's shared memory and writing the loaned response's shared memory in place.

pub mod request;

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

use anyhow::{anyhow, Context};
use iceoryx2::prelude::*;
use torqued_shared::catalog::{Catalog, CatalogJoint, CatalogModel};
use torqued_shared::protocol::{ResponseHeader, Status};
use torqued_shared::services::{
    catalog_service, iceoryx_config, model_service, model_service_name, wake_event_service,
};
use tracing::{debug, info, warn};

use crate::batch_json::Op;
use crate::cli::ServeArgs;
use crate::config::{Mode, Settings};
use crate::dynamics::batch::{input_stride, write_values};
use crate::engine::{KernelChoice, Pool, Ticket, MAX_RUNNING};
use crate::model::Model;
use request::{check_request, Accepted};

/// Longest sleep in wait mode between checks of the shutdown flag.
const WAIT_PERIOD: Duration = Duration::from_millis(100);
/// In wait mode, how long after its last request or batch the service thread polls before it
/// sleeps on the wake-up event.
const WAIT_MODE_POLL: Duration = Duration::from_micros(300);

type ModelServer = iceoryx2::port::server::Server<
    ipc::Service,
    [f64],
    torqued_shared::RequestHeader,
    [f64],
    ResponseHeader,
>;
type CatalogServer = iceoryx2::port::server::Server<ipc::Service, [u8], (), [u8], ()>;
type ActiveRequest = iceoryx2::active_request::ActiveRequest<
    ipc::Service,
    [f64],
    torqued_shared::RequestHeader,
    [f64],
    ResponseHeader,
>;
type LoanedResponse = iceoryx2::response_mut_uninit::ResponseMutUninit<
    ipc::Service,
    [std::mem::MaybeUninit<f64>],
    ResponseHeader,
>;

/// Configurations the service thread evaluates at a time while a large batch is in progress,
/// so that a control loop's request waits at most that long.
const HELP_CHUNK: usize = 256;
/// Batches from this size on are shared with the pool's workers; smaller ones of at least
/// `HELP_CHUNK` are evaluated by the service thread alone, bite by bite. On a small machine a
/// worker woken for a few tens of microseconds of work competes with the service thread and
/// the waiting client for the cores (measured: 1024-batch round trips 85–90 µs shared,
/// 68–70 µs on the service thread alone).
const SHARE_FROM: usize = 2048;

/// How a large batch is being evaluated.
enum Progress {
    /// Published to the pool; its workers and the service thread claim parts of it.
    Shared(Ticket),
    /// Evaluated by the service thread alone, one bite per turn of the loop.
    Here {
        model: usize,
        count: usize,
        next: usize,
        finite: bool,
    },
}

/// A large batch in progress while the service thread keeps answering.
struct InFlight {
    progress: Progress,
    header: ResponseHeader,
    response: LoanedResponse,
    started: Instant,
    op: Op,
    dof: usize,
    /// Owns the request's shared memory, which the workers are reading.
    request: ActiveRequest,
}

impl InFlight {
    /// Evaluates the next bite of a batch the service thread runs alone; false if this batch
    /// is not one, or has nothing left.
    fn bite(&mut self, pool: &mut Pool) -> bool {
        let Progress::Here {
            model,
            count,
            next,
            finite,
        } = &mut self.progress
        else {
            return false;
        };
        if *next >= *count {
            return false;
        }
        let (op, dof) = (self.op, self.dof);
        let len = HELP_CHUNK.min(*count - *next);
        let stride = input_stride(op, dof);
        let input = &self.request.payload()[*next * stride..(*next + len) * stride];
        let out = &mut self.response.payload_mut()[*next * dof..(*next + len) * dof];
        *finite &= pool.evaluate_here(*model, op, input, out);
        *next += len;
        true
    }
}

/// `torqued serve`: resolves the settings, then serves until SIGINT/SIGTERM.
pub fn run(instance: &str, args: &ServeArgs) -> anyhow::Result<()> {
    init_logging();
    let settings = Settings::resolve(args)?;
    let models: Vec<Arc<Model>> = settings
        .models
        .iter()
        .map(|spec| {
            settings
                .load
                .load(spec)
                .map(Arc::new)
                .with_context(|| format!("model '{spec}'"))
        })
        .collect::<anyhow::Result<_>>()?;
    for model in &models {
        for warning in &model.warnings {
            warn!(model = %model.name, "{warning}");
        }
    }
    let shutdown = Arc::new(AtomicBool::new(false));
    for signal in [signal_hook::consts::SIGINT, signal_hook::consts::SIGTERM] {
        signal_hook::flag::register(signal, shutdown.clone())?;
    }
    let server = Server::new(instance, models, &settings)?;
    server.serve(&shutdown)
}

fn init_logging() {
    let filter = tracing_subscriber::EnvFilter::try_from_default_env()
        .unwrap_or_else(|_| tracing_subscriber::EnvFilter::new("info"));
    let _ = tracing_subscriber::fmt()
        .with_env_filter(filter)
        .with_writer(std::io::stderr)
        .with_ansi(
            std::io::IsTerminal::is_terminal(&std::io::stderr())
                && std::env::var_os("NO_COLOR").is_none_or(|v| v.is_empty()),
        )
        .try_init();
    set_log_level(LogLevel::Error);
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
    pub fn new(
        instance: &str,
        models: Vec<Arc<Model>>,
        settings: &Settings,
    ) -> anyhow::Result<Server> {
        let config = iceoryx_config(instance).map_err(|e| anyhow!(e))?;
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
            let service = model_service(&node, &model.name, true).map_err(|e| {
                anyhow!("cannot create service for '{}' ({e}); is another torqued serving instance '{instance}'?", model.name)
            })?;
            let server = service
                .server_builder()
                .initial_max_slice_len(model.dof.max(1) * 1024)
                .allocation_strategy(AllocationStrategy::PowerOfTwo)
                .create()
                .map_err(|e| anyhow!("cannot create server port for '{}': {e:?}", model.name))?;
            debug!(model = %model.name, "server port ready");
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
        if settings.pin_cores && !crate::engine::pin_current_thread(0) {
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
                model = %model.name,
                dof = model.dof,
                service = %model_service_name(&model.name),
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

    /// Serves until `shutdown` is set; requests already received are answered first.
    pub fn serve(mut self, shutdown: &AtomicBool) -> anyhow::Result<()> {
        let mut last_housekeeping = Instant::now();
        let mut idle_spins = 0u32;
        // When the loop last found nothing to do after having had work; read only when idle, so
        // that the busy paths read no clock for it.
        let mut idle_since: Option<Instant> = None;
        while !shutdown.load(Ordering::Relaxed) {
            if let Some(listener) = &self.wake_listener {
                // Drain wake-ups first, then serve: a request sent after the drain comes with
                // a notification that ends the next wait.
                let _ = listener.try_wait(|_| {});
            }
            let served = self.serve_pending();
            if !self.in_flight.is_empty() {
                // Work on the large batches a little at a time, answering between bites.
                self.advance_batches();
                self.finish_batches();
                idle_since = None;
                continue;
            }
            if served > 0 {
                idle_spins = 0;
                idle_since = None;
                continue;
            }
            idle_spins = idle_spins.wrapping_add(1);
            if (idle_spins.is_multiple_of(4096) || self.mode == Mode::Wait)
                && last_housekeeping.elapsed() >= self.housekeeping_period
            {
                self.node.try_cleanup_dead_nodes();
                last_housekeeping = Instant::now();
            }
            match &self.wake_listener {
                // Just busy: keep polling a while, yielding the core, so that a client streaming
                // batches does not pay for a wake-up per batch.
                Some(_)
                    if idle_since.get_or_insert_with(Instant::now).elapsed() < WAIT_MODE_POLL =>
                {
                    std::thread::yield_now()
                }
                Some(listener) => {
                    let _ = listener.timed_wait(|_| {}, WAIT_PERIOD);
                    // The events were consumed; serve whatever they announced.
                }
                None => std::hint::spin_loop(),
            }
        }
        info!("shutting down: answering requests already received");
        self.serve_pending();
        while !self.in_flight.is_empty() {
            self.advance_batches();
            self.finish_batches();
        }
        info!("torqued stopped");
        Ok(())
    }

    /// Answers every request waiting on any port; returns how many there were.
    fn serve_pending(&mut self) -> usize {
        let mut served = 0;
        for index in 0..self.model_servers.len() {
            loop {
                let active = match self.model_servers[index].receive() {
                    Ok(Some(active)) => active,
                    Ok(None) => break,
                    Err(e) => {
                        warn!(model = %self.pool.models()[index].name, "receive failed: {e:?}");
                        break;
                    }
                };
                served += 1;
                self.answer(index, active);
            }
        }
        loop {
            match self.catalog_server.receive() {
                Ok(Some(active)) => {
                    served += 1;
                    let json = &self.catalog_json;
                    match active.loan_slice_uninit(json.len()) {
                        Ok(response) => {
                            let response = response.write_from_slice(json);
                            if let Err(e) = response.send() {
                                debug!("catalog response not sent: {e:?}");
                            }
                        }
                        Err(e) => warn!("catalog response not loaned: {e:?}"),
                    }
                }
                Ok(None) => break,
                Err(e) => {
                    warn!("catalog receive failed: {e:?}");
                    break;
                }
            }
        }
        served
    }

    fn answer(&mut self, index: usize, active: ActiveRequest) {
        let header = *active.user_header();
        let dof = self.pool.models()[index].dof;
        let payload: &[f64] = active.payload();
        let (accepted, mut response_header) =
            match check_request(&header, payload, dof, self.max_batch) {
                Ok(accepted) => (
                    Some(accepted),
                    ResponseHeader {
                        request_id: header.request_id,
                        count: header.count,
                        dof: dof as u32,
                        ..ResponseHeader::default()
                    },
                ),
                Err(rejected) => (None, rejected),
            };
        let Some(Accepted {
            op,
            count,
            response_len: len,
        }) = accepted
        else {
            send_header_only(&active, response_header);
            return;
        };
        let mut response = match active.loan_slice_uninit(len) {
            Ok(response) if response.payload().len() == len => response,
            loaned => {
                // Never an ok status over a payload that was not (or could not be) written.
                match loaned {
                    Ok(response) => warn!(
                        len,
                        got = response.payload().len(),
                        "loaned response of the wrong size"
                    ),
                    Err(e) => warn!(len, "cannot loan a response: {e:?}"),
                }
                send_header_only(&active, request::rejection(&header, Status::Internal));
                return;
            }
        };
        let out = response.payload_mut();
        let started = Instant::now();
        match op {
            None => {
                // Echo: the same response size, no computation.
                let copied = payload.len().min(out.len());
                write_values(&mut out[..copied], &payload[..copied]);
                for slot in &mut out[copied..] {
                    slot.write(0.0);
                }
            }
            Some(op) => {
                if let Some(progress) = self.start_batch(index, op, count, payload, out) {
                    self.in_flight.push(InFlight {
                        progress,
                        header: response_header,
                        response,
                        started,
                        op,
                        dof,
                        request: active,
                    });
                    return;
                }
                // Writes every one of the `len` values (or reports a non-finite input).
                if !self.pool.evaluate(index, op, payload, out) {
                    drop(response);
                    reject_non_finite(&active, op, dof);
                    return;
                }
            }
        }
        response_header.compute_ns = started.elapsed().as_nanos() as u64;
        // SAFETY: the payload holds `len` values (checked at the loan), and every one was just
        // written: by the echo's copy and fill, or by `Pool::evaluate`, which writes all
        // `count · dof` = `len` of them when it returns (its kernels store every
        // configuration of every claimed range, and the claims cover the batch).
        unsafe { send_written(response, response_header) };
    }

    /// Starts a batch that is not to be evaluated at once: from `SHARE_FROM` configurations on
    /// on the pool (where it has workers), from `HELP_CHUNK` on by the service thread alone,
    /// bite by bite. `None`: evaluate it now (small, or `MAX_RUNNING` batches in progress).
    /// The caller keeps the request and the response, which own `input` and `output`, in
    /// `in_flight` until the batch is done.
    fn start_batch(
        &mut self,
        model: usize,
        op: Op,
        count: usize,
        input: &[f64],
        output: &mut [std::mem::MaybeUninit<f64>],
    ) -> Option<Progress> {
        if count < HELP_CHUNK || self.in_flight.len() >= MAX_RUNNING {
            return None;
        }
        if count >= SHARE_FROM && self.pool.shares(count) {
            // SAFETY: both buffers stay alive and untouched until the pool reports the batch
            // done (see above).
            let ticket = unsafe {
                self.pool
                    .submit(model, op, input.as_ptr(), count, output.as_mut_ptr().cast())
            };
            if let Some(ticket) = ticket {
                return Some(Progress::Shared(ticket));
            }
        }
        Some(Progress::Here {
            model,
            count,
            next: 0,
            finite: true,
        })
    }

    /// One bite of work on the large batches: of a batch the service thread runs alone if
    /// there is one, otherwise of the batches shared with the pool.
    fn advance_batches(&mut self) {
        let pool = &mut self.pool;
        if self.in_flight.iter_mut().any(|flight| flight.bite(pool)) {
            return;
        }
        if !self.pool.help(HELP_CHUNK) {
            // Nothing left to claim: the rest is held by workers. Where they share the cores
            // with other threads (clients, on a small machine), let them run.
            std::thread::yield_now();
        }
    }

    /// Sends the responses of the large batches that are complete.
    fn finish_batches(&mut self) {
        let mut k = 0;
        while k < self.in_flight.len() {
            let finite = match self.in_flight[k].progress {
                Progress::Shared(ticket) if self.pool.is_done(ticket) => {
                    self.pool.inputs_finite(ticket)
                }
                Progress::Here {
                    count,
                    next,
                    finite,
                    ..
                } if next >= count => finite,
                _ => {
                    k += 1;
                    continue;
                }
            };
            let done = self.in_flight.swap_remove(k);
            if !finite {
                drop(done.response);
                reject_non_finite(&done.request, done.op, done.dof);
                continue;
            }
            let header = ResponseHeader {
                compute_ns: done.started.elapsed().as_nanos() as u64,
                ..done.header
            };
            // SAFETY: the batch is complete: a service-thread batch evaluated bites covering
            // 0..count (`next >= count`), each writing all its configurations' values; a shared
            // batch is reported done by the pool only once every configuration was written.
            // The payload was loaned with exactly count · dof values (checked in `answer`).
            unsafe { send_written(done.response, header) };
        }
    }
}

/// Answers a request whose evaluation met a non-finite input with where it was (the loaned
/// full-size response is dropped unsent).
fn reject_non_finite(active: &ActiveRequest, op: Op, dof: usize) {
    let rejection = request::non_finite_rejection(active.user_header(), active.payload(), op, dof);
    send_header_only(active, rejection);
}

/// Answers with a header and an empty payload (a rejection, or an internal error).
fn send_header_only(active: &ActiveRequest, header: ResponseHeader) {
    match active.loan_slice_uninit(0) {
        Ok(response) if response.payload().is_empty() => {
            // SAFETY: an empty payload has no value to initialise.
            unsafe { send_written(response, header) }
        }
        Ok(_) => warn!("loaned a non-empty response for a header-only answer"),
        Err(e) => warn!("cannot loan a response: {e:?}"),
    }
}

/// Sends a response under `header`.
///
/// # Safety
/// Every value of the response's payload must have been written.
unsafe fn send_written(mut response: LoanedResponse, header: ResponseHeader) {
    *response.user_header_mut() = header;
    // SAFETY: the caller guarantees that the whole payload is initialised.
    let response = unsafe { response.assume_init() };
    if let Err(e) = response.send() {
        debug!("response not delivered (client gone?): {e:?}");
    }
}

fn catalog_entry(model: &Model) -> CatalogModel {
    CatalogModel {
        name: model.name.clone(),
        service: model_service_name(&model.name),
        dof: model.dof,
        gravity: model.gravity.to_array(),
        total_mass: model.total_mass,
        joints: model
            .joints
            .iter()
            .map(|j| CatalogJoint {
                name: j.name.clone(),
                kind: j.kind.name().to_string(),
                lower: j.limits.map(|l| l.lower),
                upper: j.limits.map(|l| l.upper),
            })
            .collect(),
    }
}
