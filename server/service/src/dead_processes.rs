//! What processes that died leave on an instance, and clearing it without ever waiting on it
//! for good.
//!
//! iceoryx2 makes a shared-memory resource in two steps: `shm_open` creates an empty file,
//! `ftruncate` gives it its size. A process killed between the two leaves a file of 0 bytes,
//! and iceoryx2 0.10's `DynamicStorage` open (used when a dead node's ports are removed, and
//! when ports connect) retries such a file every millisecond without looking at its timeout
//! (docs/iceoryx2_zero_size_wait.md reproduces it). Whichever thread opens it would wait
//! forever: the attacher, a new server's start-up, `torqued cleanup`.
//!
//! So two things here:
//! - [`remove_half_made_files`]: the instance's files in /dev/shm that have had 0 bytes for
//!   longer than [`HALF_MADE_AGE`]. A live process sizes its file right after creating it (two
//!   system calls apart), so a file still empty after that long belongs to a dead (or stopped)
//!   process. Removing it ends every wait on it: the retried open finds no file and fails.
//!   This is plain file-system work: nothing in it can wait on another process.
//! - [`remove_half_made_nodes`]: what is left of nodes of processes killed while they made
//!   them, which iceoryx2 never removes (no monitor token: never listed; no details file: its
//!   clean-up fails at the last step every time). File-system work and iceoryx2's node listing,
//!   which reads the monitor tokens and details files of the root directory, never shared
//!   memory.
//! - [`Housekeeping`]: a sweeper thread that does only those, every [`SWEEP_PERIOD`], and a
//!   cleaner thread with a node of its own that removes dead nodes' ports from the services
//!   (iceoryx2's clean-up). The cleaner may wait on a half-made file, but for at most
//!   [`HALF_MADE_AGE`] + [`SWEEP_PERIOD`] (the sweeper removes it), and it holds nothing any
//!   other thread waits for; stopping never waits for it longer than it is given.

use std::os::unix::fs::MetadataExt;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc;
use std::sync::Arc;
use std::thread::JoinHandle;
use std::time::{Duration, Instant, SystemTime};

use iceoryx2::node::{NodeState, NodeView};
use iceoryx2::prelude::*;
use torqued_shared::services::iceoryx_config;
use tracing::{debug, info, warn};

/// How long a 0-byte file of the instance must have existed before it is taken for a dead
/// process's half-made resource.
pub const HALF_MADE_AGE: Duration = Duration::from_millis(1000);

/// How often the sweeper looks for half-made files.
pub const SWEEP_PERIOD: Duration = Duration::from_millis(200);

/// Removes the instance's files in /dev/shm that are empty and at least [`HALF_MADE_AGE`] old;
/// returns how many it removed. Only files of this user are touched (another user's are
/// refused elsewhere, see [`crate::shm_files`]).
pub fn remove_half_made_files(instance: &str) -> usize {
    let me = crate::root_dir::current_uid();
    let now = SystemTime::now();
    let mut removed = 0;
    for (path, _) in crate::shm_files::instance_files(instance) {
        let Ok(meta) = std::fs::symlink_metadata(&path) else {
            continue;
        };
        if !meta.file_type().is_file() || meta.len() != 0 || meta.uid() != me {
            continue;
        }
        // The last change of an empty file is its creation (sizing it is a change).
        let changed = meta.modified().unwrap_or(now);
        let age = now.duration_since(changed).unwrap_or(Duration::ZERO);
        if age < HALF_MADE_AGE {
            continue;
        }
        if std::fs::remove_file(&path).is_ok() {
            info!(%path, "removed a half-made shared-memory file of a dead process");
            removed += 1;
        }
    }
    removed
}

/// Removes the instance's node directories (`<root>/nodes/<id>/`) that have had no complete
/// monitor token (`<root>/nodes/<prefix><id>.node_monitor`, readable once complete) for at
/// least [`HALF_MADE_AGE`]: a process killed while it made its node. iceoryx2 lists nodes by their tokens, so it never sees such a
/// directory (it counts as neither alive nor dead) and never removes it; without this they pile
/// up, one per process killed at that moment. Returns how many it removed.
pub fn remove_half_made_nodes(instance: &str) -> usize {
    let nodes = std::path::Path::new(&torqued_shared::services::root_dir(instance)).join("nodes");
    let Ok(entries) = std::fs::read_dir(&nodes) else {
        return 0;
    };
    let prefix = torqued_shared::services::file_prefix(instance);
    let now = SystemTime::now();
    let mut removed = 0;
    for entry in entries.flatten() {
        let name = entry.file_name().to_string_lossy().into_owned();
        if name.is_empty() || !name.bytes().all(|b| b.is_ascii_digit()) {
            continue;
        }
        let Ok(meta) = std::fs::symlink_metadata(entry.path()) else {
            continue;
        };
        if !meta.is_dir() {
            continue;
        }
        let age = now
            .duration_since(meta.modified().unwrap_or(now))
            .unwrap_or(Duration::ZERO);
        // iceoryx2 creates the token write-only and makes it readable once it is complete.
        let monitor = nodes.join(format!("{prefix}{name}.node_monitor"));
        let monitor_complete = std::fs::symlink_metadata(&monitor).is_ok_and(|meta| {
            std::os::unix::fs::PermissionsExt::mode(&meta.permissions()) & 0o400 != 0
        });
        if age < HALF_MADE_AGE || monitor_complete {
            continue;
        }
        for suffix in [
            ".node_monitor",
            ".node_monitor_context",
            ".node_monitor_owner_lock",
        ] {
            let _ = std::fs::remove_file(nodes.join(format!("{prefix}{name}{suffix}")));
        }
        if std::fs::remove_dir_all(entry.path()).is_ok() {
            debug!(node = %name, "removed a half-made node directory of a dead process");
            removed += 1;
        }
    }
    // Dead nodes without details: iceoryx2's clean-up removes them from their services and
    // their ports, then fails to remove their directory (it still holds a file of the half-made
    // node) and leaves the node listed as dead, to fail again at every clean-up. After
    // [`HALF_MADE_AGE`] (several clean-ups) what is left of them goes.
    let Ok(config) = iceoryx_config(instance) else {
        return removed;
    };
    // Nodes in an undefined state (a monitor token whose state cannot be read: the process
    // was killed while it made it) that belong to no service (no service tag) go the same way.
    let mut half_made = Vec::new();
    let _ = Node::<ipc::Service>::list(&config, |state| {
        match state {
            NodeState::Dead(view) if view.details().is_none() => {
                half_made.push(view.id().value().to_string())
            }
            NodeState::Undefined(id) => {
                let id = id.value().to_string();
                let in_a_service = std::fs::read_dir(nodes.join(&id)).is_ok_and(|dir| {
                    dir.flatten()
                        .any(|e| e.file_name().to_string_lossy().ends_with(".service_tag"))
                });
                if !in_a_service {
                    half_made.push(id);
                }
            }
            _ => {}
        }
        CallbackProgression::Continue
    });
    for id in half_made {
        let dir = nodes.join(&id);
        let age = std::fs::symlink_metadata(&dir)
            .and_then(|meta| meta.modified())
            .map(|changed| now.duration_since(changed).unwrap_or(Duration::ZERO))
            .unwrap_or(HALF_MADE_AGE);
        if age < HALF_MADE_AGE {
            continue;
        }
        let _ = std::fs::remove_dir_all(&dir);
        for suffix in [
            ".node_monitor",
            ".node_monitor_context",
            ".node_monitor_owner_lock",
        ] {
            let _ = std::fs::remove_file(nodes.join(format!("{prefix}{id}{suffix}")));
        }
        debug!(node = %id, "removed what iceoryx2 left of a half-made node");
        removed += 1;
    }
    removed
}

/// Makes the instance's iceoryx2 configuration this process's global one. iceoryx2 0.10 cleans
/// up a dead node whose details file is missing (a process killed before it wrote it) with the
/// global configuration instead of the node's own: with the default one it looks under
/// another root path and prefix, finds nothing, and reports the node removed, which then stays
/// and is "removed" again at every clean-up. A server (or `torqued cleanup`) works on one
/// instance, so its global configuration is that instance's. Must run before the process makes
/// its first node (which fixes the global configuration); a process whose global configuration
/// is already another is told so.
pub fn make_instance_config_global(instance: &str) -> anyhow::Result<()> {
    let config = iceoryx_config(instance).map_err(|e| anyhow::anyhow!(e))?;
    let path = format!(
        "{}/iceoryx2.toml",
        torqued_shared::services::root_dir(instance)
    );
    let text = toml::to_string(&config)?;
    std::fs::write(&path, text)?;
    let file = FilePath::new(path.as_bytes()).map_err(|e| anyhow::anyhow!("{path}: {e:?}"))?;
    let global = iceoryx2::config::Config::setup_global_config_from_file(&file)
        .map_err(|e| anyhow::anyhow!("cannot read back {path}: {e:?}"))?;
    anyhow::ensure!(
        *global == config,
        "this process's iceoryx2 configuration was set before the instance's"
    );
    Ok(())
}

/// The sweeper and cleaner threads of one instance.
#[derive(Debug)]
pub struct Housekeeping {
    stop: Arc<AtomicBool>,
    sweeper: Option<JoinHandle<()>>,
    cleaner: Option<JoinHandle<()>>,
    /// Set by the cleaner each time it finished a clean-up.
    cleanups: mpsc::Receiver<()>,
}

impl Housekeeping {
    /// Starts both threads. The cleaner runs iceoryx2's dead-node clean-up at once, then every
    /// `period`; the sweeper every [`SWEEP_PERIOD`].
    pub fn start(instance: &str, period: Duration) -> anyhow::Result<Housekeeping> {
        let stop = Arc::new(AtomicBool::new(false));
        let sweeper = {
            let stop = stop.clone();
            let instance = instance.to_string();
            std::thread::Builder::new()
                .name("torqued-sweeper".into())
                .spawn(move || {
                    while !stop.load(Ordering::Relaxed) {
                        remove_half_made_files(&instance);
                        remove_half_made_nodes(&instance);
                        std::thread::park_timeout(SWEEP_PERIOD);
                    }
                })?
        };
        let config = iceoryx_config(instance).map_err(|e| anyhow::anyhow!(e))?;
        let (done, cleanups) = mpsc::channel();
        let cleaner = {
            let stop = stop.clone();
            std::thread::Builder::new()
                .name("torqued-cleaner".into())
                .spawn(move || {
                    let node = match NodeBuilder::new()
                        .config(&config)
                        .signal_handling_mode(SignalHandlingMode::Disabled)
                        .create::<ipc::Service>()
                    {
                        Ok(node) => node,
                        Err(e) => {
                            warn!("no dead-node clean-up: cannot create its node: {e:?}");
                            return;
                        }
                    };
                    while !stop.load(Ordering::Relaxed) {
                        let state = node.try_cleanup_dead_nodes();
                        debug!(?state, "dead-node clean-up");
                        let _ = done.send(());
                        std::thread::park_timeout(period);
                    }
                })?
        };
        Ok(Housekeeping {
            stop,
            sweeper: Some(sweeper),
            cleaner: Some(cleaner),
            cleanups,
        })
    }

    /// Waits until the cleaner has finished one clean-up (the first, at start), at most
    /// `within`; whether it did.
    pub fn wait_for_cleanup(&self, within: Duration) -> bool {
        self.cleanups.recv_timeout(within).is_ok()
    }

    /// Stops both threads, waiting for them at most `within` together: a thread still busy
    /// then is left to end with the process (it holds nothing anyone waits for).
    pub fn stop(mut self, within: Duration) {
        self.stop.store(true, Ordering::Relaxed);
        let deadline = Instant::now() + within;
        for (name, thread) in [
            ("sweeper", self.sweeper.take()),
            ("cleaner", self.cleaner.take()),
        ] {
            let Some(thread) = thread else { continue };
            thread.thread().unpark();
            if join_until(thread, deadline).is_none() {
                warn!("the {name} thread is still busy; not waiting for it");
            }
        }
    }
}

/// Joins `thread` if it ends before `deadline`; `None` if it did not (it is then detached).
pub fn join_until<T>(thread: JoinHandle<T>, deadline: Instant) -> Option<std::thread::Result<T>> {
    while !thread.is_finished() {
        if Instant::now() >= deadline {
            return None;
        }
        std::thread::sleep(Duration::from_millis(2));
    }
    Some(thread.join())
}
