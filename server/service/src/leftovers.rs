//! What an instance leaves on disk and in shared memory once no process uses it: its root
//! directory (`$XDG_RUNTIME_DIR/torqued/<instance>` or `/tmp/torqued-<uid>/<instance>`, with
//! iceoryx2's `nodes/` and `services/`) and
//! iceoryx2's files in `/dev/shm` (its global management segment among them). A clean exit
//! and `torqued cleanup` clean up the nodes of dead processes, then remove all of it when no
//! other process's node (a client still holding a handle) is alive.

use std::path::Path;
use std::time::Duration;

use iceoryx2::node::NodeView;
use iceoryx2::prelude::*;
use torqued_shared::services::{iceoryx_config, root_dir};

/// What [`remove_if_unused`] found and did.
#[derive(Debug, Default, PartialEq, Eq)]
pub struct Removal {
    /// Nodes of other processes still alive on the instance (as iceoryx2's node state says);
    /// nothing was removed if there are any.
    pub live_nodes: usize,
    /// Paths removed.
    pub removed: Vec<String>,
}

/// Nodes of the instance whose process is alive, other than this process's own (which are
/// going: this is asked on the way out). A node whose state cannot be read for lack of
/// permission counts as alive; one in an undefined state (its files half made or half
/// removed) does not.
pub fn live_nodes(instance: &str) -> usize {
    let Ok(config) = iceoryx_config(instance) else {
        return 0;
    };
    let me = std::process::id();
    let mut live = 0;
    let _ = Node::<ipc::Service>::list(&config, |state| {
        match state {
            NodeState::Alive(view) => {
                let pid = view.id().pid::<ipc::Service>().map(|p| p.value() as u32);
                if pid.is_err() || pid.is_ok_and(|pid| pid != me) {
                    live += 1;
                }
            }
            NodeState::Inaccessible(_) => live += 1,
            NodeState::Dead(_) | NodeState::Undefined(_) => {}
        }
        CallbackProgression::Continue
    });
    live
}

/// Removes everything the instance left, its root directory and its files in /dev/shm, if no
/// node of another process is alive on it.
pub fn remove_if_unused(instance: &str) -> Removal {
    let live_nodes = live_nodes(instance);
    let mut removal = Removal {
        live_nodes,
        removed: Vec::new(),
    };
    if live_nodes > 0 {
        return removal;
    }
    let dir = root_dir(instance);
    // Not followed if it is a link: `remove_dir_all` removes links, never what they point to.
    if Path::new(&dir).is_dir() && std::fs::remove_dir_all(&dir).is_ok() {
        removal.removed.push(dir.clone());
    }
    for (path, _) in crate::shm_files::instance_files(instance) {
        if std::fs::remove_file(&path).is_ok() {
            removal.removed.push(path);
        }
    }
    removal
}

/// `torqued cleanup` (and a server's clean exit): removes the nodes of dead processes from the
/// instance's services, waiting for that at most `within` (see [`crate::dead_processes`]),
/// then removes its leftovers if nothing else is alive there.
pub fn cleanup(instance: &str, within: Duration) -> anyhow::Result<Removal> {
    let dir = root_dir(instance);
    if std::fs::symlink_metadata(&dir).is_ok() {
        // Nothing on a path another user could have planted or can change is opened or
        // removed: the same check as a client's.
        torqued_shared::root_path::check_for_client(Path::new(&dir))
            .map_err(|unsafe_path| anyhow::anyhow!("not cleaned up: {unsafe_path}"))?;
    }
    if Path::new(&dir).is_dir() {
        if let Err(e) = crate::dead_processes::make_instance_config_global(instance) {
            tracing::warn!("dead nodes without details will not be cleaned up: {e:#}");
        }
        let housekeeping = crate::dead_processes::Housekeeping::start(instance, within)?;
        if !housekeeping.wait_for_cleanup(within) {
            tracing::warn!("the clean-up of dead nodes did not finish within {within:?}");
        }
        housekeeping.stop(Duration::from_millis(50));
        crate::dead_processes::remove_half_made_nodes(instance);
    }
    Ok(remove_if_unused(instance))
}
