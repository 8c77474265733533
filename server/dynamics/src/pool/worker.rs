//! A worker thread's loop: claim and evaluate while there is work, poll a while when there
//! is none (yielding the core after a few microseconds), then sleep until the next batch is
//! published.

use std::sync::atomic::Ordering;
use std::time::{Duration, Instant};

use super::kernel::Workspace;
use super::shared::{Done, Shared};

/// How long an idle worker polls before it sleeps.
const WORKER_SPIN: Duration = Duration::from_micros(50);
/// After this long idle, a polling worker yields its core between polls.
const WORKER_YIELD_AFTER: Duration = Duration::from_micros(5);

pub(crate) fn worker_loop(shared: &Shared, home: usize, mut workspaces: Vec<Workspace>) {
    // Finished ranges of the batch this worker is on, reported when it has no more of it.
    let mut unreported: Option<Done> = None;
    loop {
        let seen = shared.publications.load(Ordering::SeqCst);
        // Idle since the last piece of work, not since waking up: a worker busy on batch after
        // batch must not fall asleep in the short gap between two of them.
        let mut idle_since = Instant::now();
        loop {
            if shared.stop.load(Ordering::Relaxed) {
                return;
            }
            let claim = shared.claim(home, usize::MAX);
            if let Some(done) = unreported {
                if claim.as_ref().is_none_or(|c| c.slot != done.slot) {
                    shared.report(&done);
                    unreported = None;
                }
            }
            if let Some(claim) = claim {
                let finite = shared.work(&claim, &mut workspaces);
                let done = unreported.get_or_insert(Done {
                    slot: claim.slot,
                    count: 0,
                    finite: true,
                });
                done.count += claim.len;
                done.finite &= finite;
                idle_since = Instant::now();
                continue;
            }
            let idle = idle_since.elapsed();
            if idle > WORKER_SPIN {
                break;
            }
            if idle > WORKER_YIELD_AFTER {
                // Still polling, but a thread that wants this core (one holding the rest of a
                // batch, where threads outnumber cores) gets it.
                std::thread::yield_now();
            } else {
                std::hint::spin_loop();
            }
        }
        let mut guard = shared.sleep_lock.lock().unwrap_or_else(|e| e.into_inner());
        shared.sleepers.fetch_add(1, Ordering::SeqCst);
        // The announcer takes the lock before notifying, so a publication after this check
        // cannot be missed by the wait below.
        if shared.publications.load(Ordering::SeqCst) == seen {
            shared.sleeps.fetch_add(1, Ordering::Relaxed);
        }
        while shared.publications.load(Ordering::SeqCst) == seen
            && !shared.stop.load(Ordering::Relaxed)
        {
            guard = shared
                .published
                .wait(guard)
                .unwrap_or_else(|e| e.into_inner());
        }
        shared.sleepers.fetch_sub(1, Ordering::SeqCst);
        drop(guard);
    }
}
