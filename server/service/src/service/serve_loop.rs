//! The service loop: poll every client's port, advance the large batches a chunk at a time, and
//! in wait mode sleep on the wake-up event.

use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use tracing::info;

use super::Server;

/// Longest sleep in wait mode between checks of the shutdown flag.
const WAIT_PERIOD: Duration = Duration::from_millis(100);
/// In wait mode, how long after its last request or batch the service thread polls before it
/// sleeps on the wake-up event.
const WAIT_MODE_POLL: Duration = Duration::from_micros(300);
/// Longest sleep in wait mode while the workers alone have batches in progress (under
/// `--realtime-priority`, where the service thread computes none): the latest a finished
/// batch is noticed, besides the kernel's wake-up latency.
const WORKERS_POLL: Duration = Duration::from_micros(100);

impl Server {
    /// Serves until `shutdown` is set, then answers what was received and returns.
    pub fn serve(mut self, shutdown: &AtomicBool) -> anyhow::Result<()> {
        // When the loop last found nothing to do after having had work; read only when idle, so
        // that the busy paths read no clock for it.
        let mut idle_since: Option<Instant> = None;
        let mut attacher_ended = false;
        while !shutdown.load(Ordering::Relaxed) {
            if let Some(listener) = &self.wake_listener {
                // Drain wake-ups first, then serve: a request sent after the drain comes with
                // a notification that ends the next wait.
                let _ = listener.try_wait(|_| {});
            }
            let served = self.serve_pending();
            let mut busy = served > 0;
            if !self.in_flight.is_empty() {
                // Work on the large batches a little at a time, answering between chunks.
                busy |= self.advance_batches();
                busy |= self.finish_batches() > 0;
                if !self.batches_on_workers {
                    idle_since = None;
                    continue;
                }
                // The workers compute them. The service thread must not poll for them without
                // end: a real-time thread that keeps its core busy is stopped by the kernel
                // for the rest of the period (sched_rt_runtime_us), so it waits as when idle.
            }
            if busy {
                idle_since = None;
                continue;
            }
            if self
                .attacher
                .as_ref()
                .is_some_and(std::thread::JoinHandle::is_finished)
            {
                // Only a bug ends it early; without it no client can attach any more. Stop
                // (answering what was received) and fail, for a supervisor to start it again.
                attacher_ended = true;
                break;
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
                    let period = if self.in_flight.is_empty() {
                        WAIT_PERIOD
                    } else {
                        WORKERS_POLL
                    };
                    let _ = listener.timed_wait(|_| {}, period);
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
        // The attacher and the housekeeping threads get STOP_WAIT together.
        let stopping = Instant::now();
        if let Some(attacher) = self.attacher.take() {
            super::attacher::stop(
                attacher,
                &self.stop_attacher,
                &self.handle_channels.wake_attacher,
                super::STOP_WAIT,
            );
        }
        if let Some(housekeeping) = self.housekeeping.take() {
            housekeeping.stop(super::STOP_WAIT.saturating_sub(stopping.elapsed()));
        }
        anyhow::ensure!(
            !attacher_ended,
            "the attacher thread ended unexpectedly (no new client could attach): stopped"
        );
        info!("torqued stopped");
        Ok(())
    }
}
