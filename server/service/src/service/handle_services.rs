//! Handle services: the server port of one client handle's own service, as the service thread
//! holds it. New ones arrive from the attacher thread, which made their connections; one whose
//! client is gone (its port left the service: a clean exit, or a dead process cleaned up) goes
//! back to the attacher, which drops it there, so that neither costs the service thread more
//! than a channel operation.

use std::sync::mpsc::{Receiver, Sender};
use std::sync::Arc;

use iceoryx2::service::port_factory::PortFactory;

use tracing::debug;

use super::ports::{Ipc, ModelServer};
use super::Server;
use torqued_dynamics::model::Model;
use torqued_shared::services::ModelServiceFactory;

/// One client handle's service and the server's port on it.
pub(crate) struct HandleService {
    /// Unique among this server's handles.
    pub(crate) id: u64,
    /// Index of the model it asks for.
    pub(crate) model: usize,
    pub(crate) port: ModelServer,
    pub(crate) service: ModelServiceFactory<Ipc>,
    /// The node of the client's port (the attacher counts each client's handles).
    pub(crate) client_node: iceoryx2::identifiers::UniqueNodeId,
    /// The handle's own payloads: the served model with them, which this handle's requests are
    /// evaluated with (`None`: the served model as it is). No other handle sees them.
    pub(crate) own_model: Option<Arc<Model>>,
    /// The handle's own payload changes: its answers carry the served model's version plus
    /// these.
    pub(crate) own_changes: u32,
}

impl HandleService {
    /// Whether the client's port is still on the service (one atomic load in shared memory).
    pub(crate) fn has_client(&self) -> bool {
        self.service.dynamic_config().number_of_clients() > 0
    }

    /// The model version this handle's answers are computed with: the served model's
    /// (`served`, which changes for every client only under `--shared-payloads`) plus the
    /// handle's own changes.
    pub(crate) fn model_version(&self, served: u32) -> u32 {
        served.wrapping_add(self.own_changes)
    }
}

/// The service thread's ends of the two channels to the attacher, and its wake-up.
pub(crate) struct HandleChannels {
    pub(crate) arriving: Receiver<HandleService>,
    pub(crate) leaving: Sender<HandleService>,
    pub(crate) wake_attacher: iceoryx2::port::notifier::Notifier<Ipc>,
}

impl Server {
    /// Takes the handles the attacher has made since the last call.
    pub(crate) fn take_arriving_handles(&mut self) {
        while let Ok(handle) = self.handle_channels.arriving.try_recv() {
            debug!(
                handle = handle.id,
                model = handle.model,
                "client handle arrived"
            );
            self.handles.push(handle);
        }
    }

    /// Hands every handle whose client is gone back to the attacher, unless a batch of it is in
    /// progress (its request and response hold the port's memory: the handle waits for it).
    pub(crate) fn let_departed_handles_go(&mut self) {
        let mut k = 0;
        let mut gone = false;
        while k < self.handles.len() {
            let handle = &self.handles[k];
            if handle.has_client()
                || self
                    .in_flight
                    .iter()
                    .any(|flight| flight.handle == Some(handle.id))
            {
                k += 1;
                continue;
            }
            let handle = self.handles.swap_remove(k);
            gone = true;
            debug!(handle = handle.id, "client handle left");
            if let Err(returned) = self.handle_channels.leaving.send(handle) {
                // The attacher has stopped (shutting down): drop it here.
                drop(returned.0);
            }
        }
        if gone {
            let _ = self.handle_channels.wake_attacher.notify();
        }
    }
}
