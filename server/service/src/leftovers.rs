//! What an instance leaves on disk and in shared memory once no process uses it: its root
//! directory (`/tmp/torqued/<instance>`, with iceoryx2's `nodes/` and `services/`) and
//! iceoryx2's global management segment in `/dev/shm`. A clean exit removes them when no other
//! node (a client still holding a handle) is alive; `torqued cleanup` does the same after
//! cleaning up the nodes of dead processes.

use std::path::Path;

use iceoryx2::prelude::*;
use torqued_shared::services::{iceoryx_config, root_dir};

/// What [`remove_if_unused`] found and did.
#[derive(Debug, Default, PartialEq, Eq)]
pub struct Removal {
    /// Nodes (processes) still using the instance; nothing was removed if there are any.
    pub live_nodes: usize,
    /// Paths removed.
    pub removed: Vec<String>,
}

/// Removes the instance's leftovers if no node of it is alive.
pub fn remove_if_unused(instance: &str) -> Removal {
    let dir = root_dir(instance);
    let nodes = Path::new(&dir).join("nodes");
    // iceoryx2 keeps a directory per node there (beside its monitor and lock files): a node is
    // a directory; any other entry left means something is still there too.
    let (node_dirs, entries) = std::fs::read_dir(&nodes)
        .map(|dir| {
            dir.flatten().fold((0, 0), |(dirs, all), entry| {
                let is_dir = entry.file_type().is_ok_and(|t| t.is_dir());
                (dirs + usize::from(is_dir), all + 1)
            })
        })
        .unwrap_or((0, 0));
    let live_nodes = if entries > 0 { node_dirs.max(1) } else { 0 };
    let mut removal = Removal {
        live_nodes,
        removed: Vec::new(),
    };
    if live_nodes > 0 {
        return removal;
    }
    for sub in ["services", "nodes"] {
        let path = Path::new(&dir).join(sub);
        if std::fs::remove_dir(&path).is_ok() {
            removal.removed.push(path.display().to_string());
        }
    }
    if std::fs::remove_dir(&dir).is_ok() {
        removal.removed.push(dir.clone());
    }
    for path in management_segments(instance) {
        if std::fs::remove_file(&path).is_ok() {
            removal.removed.push(path);
        }
    }
    removal
}

/// iceoryx2's global management segments of this instance in /dev/shm
/// (`tqd_<instance>_<hash>_node.….global_mgmt`).
fn management_segments(instance: &str) -> Vec<String> {
    crate::shm_files::instance_files(instance)
        .into_iter()
        .filter(|(_, tail)| tail.starts_with("_node.") && tail.ends_with(".global_mgmt"))
        .map(|(path, _)| path)
        .collect()
}

/// `torqued cleanup`: cleans up the nodes of dead processes on the instance, then removes its
/// leftovers if nothing is alive there any more.
pub fn cleanup(instance: &str) -> anyhow::Result<Removal> {
    if Path::new(&root_dir(instance)).is_dir() {
        let config = iceoryx_config(instance).map_err(|e| anyhow::anyhow!(e))?;
        let node = NodeBuilder::new()
            .config(&config)
            .signal_handling_mode(SignalHandlingMode::Disabled)
            .create::<ipc::Service>()
            .map_err(|e| anyhow::anyhow!("cannot open the instance's node: {e:?}"))?;
        node.try_cleanup_dead_nodes();
    }
    Ok(remove_if_unused(instance))
}
