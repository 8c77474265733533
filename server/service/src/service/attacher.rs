//! The attacher thread: everything about clients coming and going, off the service thread.
//!
//! It owns the instance's node and the catalog's and the attach service's server ports (every
//! new client connects to those) and, for each attach request,
//! opens the client's own service and creates the server's port on it — iceoryx2 connects a
//! new server port to the clients already there, so the connection is made here — then hands
//! the port to the service thread ([`super::handles`]). Handles the service thread gives back
//! (their client gone) are dropped here, which is where iceoryx2 tears their connections down.
//! Dead processes are cleaned up elsewhere ([`crate::dead_processes`]), never on this thread.

use std::collections::HashMap;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc::{Receiver, Sender};
use std::sync::{Arc, Mutex};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

use iceoryx2::identifiers::UniqueNodeId;
use iceoryx2::prelude::*;
use torqued_shared::attach::{AttachAnswer, AttachRequest, MAX_ATTACH_ANSWER, MAX_ATTACH_REQUEST};
use torqued_shared::services::{
    model_service, AttachServiceFactory, Capacity, CatalogServiceFactory, CLIENT_SERVICE_PREFIX,
    MAX_ACTIVE_REQUESTS_PER_CLIENT,
};
use tracing::{debug, info, warn};

use super::handle_services::HandleService;
use super::ports::{ByteServer, Ipc};

/// What the attacher knows of a served model.
#[derive(Debug, Clone)]
pub(crate) struct ServedModel {
    pub(crate) name: String,
    pub(crate) dof: usize,
    pub(crate) nq: usize,
}

/// Everything the attacher thread owns.
pub(crate) struct Attacher {
    pub(crate) node: Node<Ipc>,
    pub(crate) attach_server: ByteServer,
    pub(crate) catalog_server: ByteServer,
    /// The catalog's JSON, replaced by the service thread when a payload changes.
    pub(crate) catalog_json: Arc<Mutex<Vec<u8>>>,
    pub(crate) models: Vec<ServedModel>,
    /// The largest batch: it sizes every response slot.
    pub(crate) max_batch: usize,
    /// Client handles served at once, and per process.
    pub(crate) capacity: Capacity,
    pub(crate) arriving: Sender<HandleService>,
    pub(crate) leaving: Receiver<HandleService>,
    /// Wakes the service thread (wait mode) when a handle was handed over.
    pub(crate) wake: Option<iceoryx2::port::notifier::Notifier<Ipc>>,
    /// What the attacher sleeps on: clients notify it after a catalog or attach request, the
    /// service thread when it gives a handle back or stops. (Polling instead, even every 500 µs,
    /// put the attacher's wake-ups in the way of spinning threads: a single request's p99
    /// through a spin-mode server went from 5 to 15–26 µs.)
    pub(crate) listener: iceoryx2::port::listener::Listener<Ipc>,
    pub(crate) housekeeping_period: Duration,
    /// The service thread's SCHED_FIFO priority, if any ([`crate::realtime`]).
    pub(crate) realtime_priority: Option<u8>,
    /// Handles held by each client process (at most [`Capacity::handles_per_process`]: counted
    /// per process, not per node, since a process can make any number of nodes); together,
    /// every handle handed to the service thread and not yet given back.
    pub(crate) handles_per_client: HashMap<u32, usize>,
    // Kept alive as long as the ports.
    pub(crate) _attach: AttachServiceFactory<Ipc>,
    pub(crate) _catalog: CatalogServiceFactory<Ipc>,
    pub(crate) _attacher_wake: iceoryx2::service::port_factory::event::PortFactory<Ipc>,
}

impl Attacher {
    /// Runs the attacher on its own thread until `stop` is set.
    pub(crate) fn start(self, stop: Arc<AtomicBool>) -> std::io::Result<JoinHandle<()>> {
        std::thread::Builder::new()
            .name("torqued-attacher".into())
            .spawn(move || self.run(&stop))
    }

    fn run(mut self, stop: &AtomicBool) {
        if let Some(priority) = self
            .realtime_priority
            .and_then(crate::realtime::attacher_priority)
        {
            match crate::realtime::make_thread_realtime("the attacher thread", priority) {
                Ok(()) => debug!(priority, "attacher under SCHED_FIFO"),
                Err(e) => warn!("{e:#}"),
            }
        }
        let mut next_line_id = 0u64;
        while !stop.load(Ordering::Relaxed) {
            // Drain the wake-ups first, then work: a request sent after the drain comes with a
            // notification that ends the next wait.
            let _ = self.listener.try_wait(|_| {});
            let mut busy = false;
            while let Ok(handle) = self.leaving.try_recv() {
                self.let_go(handle);
                busy = true;
            }
            busy |= self.serve_catalog();
            while let Some(active) = self.receive_attach() {
                busy = true;
                let answer = match self.attach(active.payload(), next_line_id) {
                    Ok(()) => {
                        next_line_id += 1;
                        AttachAnswer {
                            attached: true,
                            reason: String::new(),
                        }
                    }
                    Err(reason) => {
                        info!("attach refused: {reason}");
                        AttachAnswer {
                            attached: false,
                            reason,
                        }
                    }
                };
                answer_bytes(&active, &answer_json(answer));
            }
            // Dead processes' ports are removed by the cleaner thread
            // ([`crate::dead_processes`]), never here: iceoryx2's clean-up can wait on a dead
            // process's half-made file, and attaching must not wait with it.
            if !busy {
                let _ = self.listener.timed_wait(|_| {}, self.housekeeping_period);
            }
        }
        debug!("attacher stopped");
    }

    fn receive_attach(&self) -> Option<ByteActive> {
        match self.attach_server.receive() {
            Ok(active) => active,
            Err(e) => {
                warn!("attach receive failed: {e:?}");
                None
            }
        }
    }

    /// Answers every catalog request; whether there was one.
    fn serve_catalog(&self) -> bool {
        let mut any = false;
        loop {
            match self.catalog_server.receive() {
                Ok(Some(active)) => {
                    any = true;
                    let json = self
                        .catalog_json
                        .lock()
                        .unwrap_or_else(|poisoned| poisoned.into_inner());
                    answer_bytes(&active, &json);
                }
                Ok(None) => return any,
                Err(e) => {
                    warn!("catalog receive failed: {e:?}");
                    return any;
                }
            }
        }
    }

    /// Handles of the client process `pid`.
    fn handles_held_by(&self, pid: u32) -> usize {
        self.handles_per_client.get(&pid).copied().unwrap_or(0)
    }

    /// Drops a handle the service thread gave back (its client has gone).
    fn let_go(&mut self, handle: HandleService) {
        debug!(handle = handle.id, "dropping a client handle");
        let pid = process_of(handle.client_node);
        if let Some(held) = self.handles_per_client.get_mut(&pid) {
            *held -= 1;
            if *held == 0 {
                self.handles_per_client.remove(&pid);
            }
        }
    }

    /// Checks an attach request, creates the server's port on the client's service and hands
    /// it to the service thread.
    fn attach(&mut self, request: &[u8], id: u64) -> Result<(), String> {
        if request.len() > MAX_ATTACH_REQUEST {
            return Err(format!(
                "an attach request of {} bytes (at most {MAX_ATTACH_REQUEST})",
                request.len()
            ));
        }
        let request: AttachRequest =
            serde_json::from_slice(request).map_err(|e| format!("not an attach request: {e}"))?;
        let Some(model) = self.models.iter().position(|m| m.name == request.model) else {
            let served: Vec<&str> = self.models.iter().map(|m| m.name.as_str()).collect();
            return Err(format!(
                "no model named '{}' is served here (served: {})",
                echoed(&request.model),
                served.join(", ")
            ));
        };
        let (dof, nq) = (self.models[model].dof, self.models[model].nq);
        if request.dof != dof || request.nq != nq {
            return Err(format!(
                "model '{}' has {dof} degrees of freedom and {nq} configuration values here, \
                 the client expected {} and {}: open a new handle (the server was restarted \
                 with another model under this name)",
                echoed(&request.model),
                request.dof,
                request.nq
            ));
        }
        if !request.service.starts_with(CLIENT_SERVICE_PREFIX) {
            return Err(format!(
                "service '{}' is not a client's (they start with '{CLIENT_SERVICE_PREFIX}')",
                echoed(&request.service)
            ));
        }
        let service = model_service(&self.node, &request.service, false)
            .map_err(|e| format!("cannot open the client's service: {}", echoed(&e)))?;
        if service.dynamic_config().number_of_clients() == 0 {
            return Err(format!(
                "service '{}' has no client port (create it before attaching)",
                echoed(&request.service)
            ));
        }
        if service.dynamic_config().number_of_servers() > 0 {
            // Asked twice (the first answer was late): it is served.
            return Ok(());
        }
        let mut client_node = None;
        service.dynamic_config().list_clients(|client| {
            client_node = Some(client.node_id);
            CallbackProgression::Stop
        });
        let Some(client_node) = client_node else {
            return Err(format!(
                "service '{}' has no client port (create it before attaching)",
                echoed(&request.service)
            ));
        };
        let pid = process_of(client_node);
        let per_process = self.capacity.handles_per_process();
        let mut held = self.handles_held_by(pid);
        if held >= per_process {
            // Some of them may have gone without the service thread having looked yet (a
            // handle dropped just before this one was opened): wake it, and take back what
            // it gives back for a moment.
            if let Some(wake) = &self.wake {
                let _ = wake.notify();
            }
            let deadline = Instant::now() + DEPARTURE_GRACE;
            while held >= per_process {
                let Some(left) = deadline.checked_duration_since(Instant::now()) else {
                    break;
                };
                let Ok(handle) = self.leaving.recv_timeout(left) else {
                    break;
                };
                self.let_go(handle);
                held = self.handles_held_by(pid);
            }
        }
        if held >= per_process {
            return Err(format!(
                "this client process holds {held} model handles already, the most one process \
                 may ({per_process}): drop some, or share one handle"
            ));
        }
        let served = self.handles_per_client.values().sum::<usize>();
        let max_clients = self.capacity.max_clients;
        if served >= max_clients {
            return Err(format!(
                "instance full: {served} of {max_clients} clients (handles) are served; close \
                 some, or start the server with a larger --max-clients"
            ));
        }
        let port = service
            .server_builder()
            // One fixed-size segment, room for the largest batch in every slot: a growable one
            // is up to 255 segments, and iceoryx2 walks every slot of every segment when a
            // connection changes. The file is sparse: only written pages are memory, and they
            // go with the handle.
            .initial_max_slice_len(
                torqued_shared::protocol::response_slot_len(self.max_batch, dof).max(1),
            )
            .allocation_strategy(AllocationStrategy::Static)
            // One response per request (the default, 2, sizes the segment for two).
            .max_loaned_responses_per_request(1)
            // Room for every request the one client may have in flight, not for iceoryx2's
            // worst case (which also counts requests the client gave up on). A response that
            // finds no room is answered OutOfMemory.
            .override_response_preallocation(|_| MAX_ACTIVE_REQUESTS_PER_CLIENT)
            .create()
            .map_err(|e| format!("cannot create the server port: {e:?}"))?;
        let handle = HandleService {
            id,
            model,
            port,
            service,
            client_node,
            own_model: None,
            own_changes: 0,
        };
        self.arriving
            .send(handle)
            .map_err(|_| "the server is stopping".to_string())?;
        *self.handles_per_client.entry(pid).or_default() += 1;
        if let Some(wake) = &self.wake {
            let _ = wake.notify();
        }
        debug!(handle = id, model = %request.model, service = %request.service, "attached");
        Ok(())
    }
}

/// How long an attach request from a process at its handle limit waits for handles
/// of its that have gone to come back from the service thread before it is refused.
const DEPARTURE_GRACE: Duration = Duration::from_millis(20);

/// Stops the attacher thread (sets `stop`, wakes it) and waits for it, at most `within`: an
/// attacher still inside an iceoryx2 call then is left to end with the process, so that a
/// stop request is carried out whatever it is doing.
pub(crate) fn stop(
    attacher: JoinHandle<()>,
    stop: &AtomicBool,
    wake: &iceoryx2::port::notifier::Notifier<Ipc>,
    within: Duration,
) {
    stop.store(true, Ordering::Relaxed);
    let _ = wake.notify();
    match crate::dead_processes::join_until(attacher, Instant::now() + within) {
        Some(Ok(())) => {}
        Some(Err(_)) => warn!("the attacher thread panicked"),
        None => warn!("the attacher thread is still busy after {within:?}; not waiting for it"),
    }
}

/// The answer as JSON, in at most [`MAX_ATTACH_ANSWER`] bytes: a refusal whose reason would not
/// fit says so instead (a client must get an answer).
fn answer_json(answer: AttachAnswer) -> Vec<u8> {
    match serde_json::to_vec(&answer) {
        Ok(json) if json.len() <= MAX_ATTACH_ANSWER => json,
        _ => serde_json::to_vec(&AttachAnswer {
            attached: answer.attached,
            reason: "refused (its reason is too long to send)".to_string(),
        })
        .unwrap_or_default(),
    }
}

/// Longest piece of a client's text a refusal repeats, so that the reason stays readable and
/// its answer fits the attach port's slots.
const MAX_ECHOED: usize = 200;

/// `text` as a refusal repeats it: cut after [`MAX_ECHOED`] bytes (at a character boundary).
fn echoed(text: &str) -> String {
    if text.len() <= MAX_ECHOED {
        return text.to_string();
    }
    let mut end = MAX_ECHOED;
    while !text.is_char_boundary(end) {
        end -= 1;
    }
    format!("{}…", &text[..end])
}

type ByteActive = iceoryx2::active_request::ActiveRequest<Ipc, [u8], (), [u8], ()>;

fn answer_bytes(active: &ByteActive, bytes: &[u8]) {
    match active.loan_slice_uninit(bytes.len()) {
        Ok(response) => {
            let response = response.write_from_slice(bytes);
            if let Err(e) = response.send() {
                debug!("answer not sent: {e:?}");
            }
        }
        Err(e) => warn!("answer not loaned: {e:?}"),
    }
}

/// The process of a client node (its id says; 0 if it cannot be read, which then counts all
/// such nodes as one process).
fn process_of(node: UniqueNodeId) -> u32 {
    node.pid::<Ipc>().map_or(0, |pid| pid.value() as u32)
}
