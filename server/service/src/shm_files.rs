//! The instance's files in /dev/shm. iceoryx2 creates its global management segment (the node
//! counter every process of the instance increments) writable by every user, so that other
//! users' processes could join; torqued's instances are private, so the server refuses files of
//! its instance that belong to another user (planted before it started) and takes write access
//! from everyone else on the ones it finds.

use std::os::unix::fs::{MetadataExt, PermissionsExt};

use anyhow::Context;
use torqued_shared::services::{instance_file_tail, SHM_DIR};

use crate::root_dir::current_uid;

/// The instance's files in [`SHM_DIR`]: (path, the part of the name after the instance's
/// prefix and hash).
pub fn instance_files(instance: &str) -> Vec<(String, String)> {
    let Ok(entries) = std::fs::read_dir(SHM_DIR) else {
        return Vec::new();
    };
    entries
        .filter_map(|e| e.ok())
        .filter_map(|e| e.file_name().into_string().ok())
        .filter_map(|name| {
            let tail = instance_file_tail(instance, &name)?.to_string();
            Some((format!("{SHM_DIR}/{name}"), tail))
        })
        .collect()
}

/// Refuses an instance file owned by another user, and removes group and other write (and
/// read) access from the others: afterwards none is writable by another user. `group`: the
/// group let in with `--group`, which keeps read and write. Returns how many files it changed.
pub fn make_private(instance: &str, group: Option<u32>) -> anyhow::Result<usize> {
    let me = current_uid();
    let mut changed = 0;
    for (path, _) in instance_files(instance) {
        let meta = match std::fs::symlink_metadata(&path) {
            Ok(meta) => meta,
            // Removed by its owner since the listing.
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => continue,
            Err(e) => return Err(e).with_context(|| format!("cannot inspect {path}")),
        };
        anyhow::ensure!(
            meta.uid() == me,
            "{path} belongs to uid {}, not to this user (uid {me}): another user has created \
             files of instance '{instance}'; remove them, or choose another --instance",
            meta.uid()
        );
        anyhow::ensure!(
            meta.file_type().is_file(),
            "{path} is not a plain file (a link planted there?); remove it"
        );
        let bits = meta.mode() & 0o777;
        let allowed = match group {
            Some(gid) if meta.gid() == gid => 0o770,
            _ => 0o700,
        };
        if bits & !allowed != 0 {
            std::fs::set_permissions(&path, std::fs::Permissions::from_mode(bits & allowed))
                .with_context(|| format!("cannot restrict the mode of {path}"))?;
            changed += 1;
        }
    }
    Ok(changed)
}
