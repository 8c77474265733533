//! The instance's root directory (`/tmp/torqued/<instance>`), made private before the server
//! touches it: created owner-only (or owner and one named group with `--group`), and an
//! existing one owned by another user, or open to others, is refused — so that no other local
//! user can plant or alter what the instance reads.

use std::os::unix::fs::{DirBuilderExt, MetadataExt, PermissionsExt};
use std::path::Path;

use anyhow::Context;
use torqued_shared::services::{root_dir, ROOT_PARENT};

/// Creates or checks the root directory of `instance`. `group`: the group id let in (read,
/// write and enter), if any.
pub fn prepare(instance: &str, group: Option<u32>) -> anyhow::Result<()> {
    let parent = Path::new(ROOT_PARENT);
    if !parent.exists() {
        // Shared by the instances of every user, like /tmp: sticky, so none can remove
        // another's.
        std::fs::create_dir_all(parent).with_context(|| format!("cannot create {ROOT_PARENT}"))?;
        let _ = std::fs::set_permissions(parent, std::fs::Permissions::from_mode(0o1777));
    }
    let dir = root_dir(instance);
    let path = Path::new(&dir);
    let mode = if group.is_some() { 0o770 } else { 0o700 };
    match std::fs::symlink_metadata(path) {
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => {
            std::fs::DirBuilder::new()
                .mode(mode)
                .create(path)
                .with_context(|| format!("cannot create the instance's root directory {dir}"))?;
            if let Some(gid) = group {
                std::os::unix::fs::chown(path, None, Some(gid))
                    .with_context(|| format!("cannot give {dir} to group {gid}"))?;
            }
            // The mode asked for, whatever the umask made of it.
            std::fs::set_permissions(path, std::fs::Permissions::from_mode(mode))
                .with_context(|| format!("cannot set the mode of {dir}"))?;
            Ok(())
        }
        Err(e) => Err(e).with_context(|| format!("cannot inspect {dir}")),
        Ok(meta) => check_existing(&dir, &meta, group),
    }
}

/// An existing root directory must be a directory of ours that others cannot enter, and that
/// only the given group (if any) may write.
fn check_existing(dir: &str, meta: &std::fs::Metadata, group: Option<u32>) -> anyhow::Result<()> {
    let me = current_uid();
    anyhow::ensure!(
        meta.file_type().is_dir(),
        "{dir} exists and is not a directory (a link or file planted there?); remove it"
    );
    anyhow::ensure!(
        meta.uid() == me,
        "{dir} is owned by uid {}, not by this user (uid {me}): another user's instance, or \
         planted; choose another --instance, or remove it",
        meta.uid()
    );
    let bits = meta.mode() & 0o777;
    let group_ok = match group {
        Some(gid) => meta.gid() == gid,
        None => bits & 0o020 == 0,
    };
    anyhow::ensure!(
        bits & 0o007 == 0 && group_ok,
        "{dir} has mode {bits:03o}: other users can reach it; `chmod 700 {dir}` (or remove it), \
         or let a group in explicitly with --group"
    );
    Ok(())
}

/// This process's effective user id (the owner of what it creates).
pub(crate) fn current_uid() -> u32 {
    // The owner of a file this process creates is its effective user; /proc/self is owned by
    // it too, which needs no FFI.
    std::fs::metadata("/proc/self")
        .map(|m| m.uid())
        .unwrap_or(u32::MAX)
}

/// A group given by name (looked up in /etc/group) or by number.
pub fn group_id(group: &str) -> anyhow::Result<u32> {
    if let Ok(gid) = group.parse::<u32>() {
        return Ok(gid);
    }
    let text = std::fs::read_to_string("/etc/group").context("cannot read /etc/group")?;
    text.lines()
        .filter_map(|line| {
            let mut fields = line.split(':');
            let name = fields.next()?;
            let gid = fields.nth(1)?.parse::<u32>().ok()?;
            (name == group).then_some(gid)
        })
        .next()
        .with_context(|| format!("no group named '{group}' in /etc/group"))
}
