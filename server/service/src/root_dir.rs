//! The instance's root directory (`$XDG_RUNTIME_DIR/torqued/<instance>`, or
//! `/tmp/torqued-<uid>/<instance>` without `XDG_RUNTIME_DIR`: see
//! [`torqued_shared::root_path`]), made private before the server touches it: created
//! owner-only (or owner and one named group with `--group`), and an existing one owned by
//! another user, or open to others, is refused — so that no other local user can plant or
//! alter what the instance reads. Every directory above it is checked as well: owned by root
//! or this user, writable by no one else unless sticky, no symbolic link.

use std::os::unix::fs::{DirBuilderExt, MetadataExt, PermissionsExt};
use std::path::Path;

use anyhow::Context;
use torqued_shared::root_path::{check_directory, check_path, root_parent, Trust};

/// Creates or checks the root directory of `instance` and every directory above it. `group`:
/// the group id let in (read, write and enter), if any.
///
/// The checks come first and the directories are used by name afterwards (iceoryx2 opens its
/// files by path). That is safe because of what is checked: once a directory is owned by root
/// or this user and writable by no other user (or sticky, where no one may rename or remove
/// another's entry), no other user can rename, remove or replace anything in it, so the
/// directories checked stay the directories used. Each is checked from the top down without
/// following symbolic links, and what this function creates it creates with `mkdir` (which
/// never follows one and fails on anything already there, which is then checked like the
/// rest).
pub fn prepare(instance: &str, group: Option<u32>) -> anyhow::Result<()> {
    prepare_in(&root_parent(), instance, group)
}

/// [`prepare`] with the directory of instances given: `parent` (made if missing, like the
/// instance's directory in it).
fn prepare_in(parent: &str, instance: &str, group: Option<u32>) -> anyhow::Result<()> {
    let trust = Trust::this_user(group);
    let mode = if group.is_some() { 0o770 } else { 0o700 };
    let parent_path = Path::new(parent);
    let dir = format!("{parent}/{instance}");
    if let Some(above) = parent_path.parent() {
        check_path(above, &trust).map_err(|e| {
            anyhow::anyhow!(
                "{e}; the instance's root directory would be {dir} ($XDG_RUNTIME_DIR/torqued, \
                 or /tmp/torqued-<uid> without XDG_RUNTIME_DIR)"
            )
        })?;
    }
    // This user's directory of instances (`torqued` or `torqued-<uid>`). Already there: made
    // by an earlier server of this user, or one starting beside this one — or by someone
    // else, which the check after this refuses.
    match std::fs::DirBuilder::new().mode(mode).create(parent_path) {
        Ok(()) => finish_private(parent_path, mode, group)?,
        Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => {}
        Err(e) => return Err(e).with_context(|| format!("cannot create {parent}")),
    }
    check_directory(parent_path, &trust).map_err(|e| anyhow::anyhow!("{e}"))?;

    let path = Path::new(&dir);
    match std::fs::symlink_metadata(path) {
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => {
            std::fs::DirBuilder::new()
                .mode(mode)
                .create(path)
                .with_context(|| format!("cannot create the instance's root directory {dir}"))?;
            finish_private(path, mode, group)
        }
        Err(e) => Err(e).with_context(|| format!("cannot inspect {dir}")),
        Ok(meta) => check_existing(&dir, &meta, group),
    }
}

/// Gives a directory just made to `group` (if any) and sets its `mode`, whatever the umask
/// made of it.
fn finish_private(path: &Path, mode: u32, group: Option<u32>) -> anyhow::Result<()> {
    if let Some(gid) = group {
        std::os::unix::fs::chown(path, None, Some(gid))
            .with_context(|| format!("cannot give {} to group {gid}", path.display()))?;
    }
    std::fs::set_permissions(path, std::fs::Permissions::from_mode(mode))
        .with_context(|| format!("cannot set the mode of {}", path.display()))?;
    Ok(())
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
    torqued_shared::root_path::effective_uid()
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

#[cfg(test)]
mod tests {
    use super::*;

    /// A fresh private directory under /tmp, removed when dropped.
    struct Scratch(String);

    impl Scratch {
        fn new(tag: &str) -> Scratch {
            static NEXT: std::sync::atomic::AtomicUsize = std::sync::atomic::AtomicUsize::new(0);
            let n = NEXT.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
            let path = format!("/tmp/root-dir-{tag}-{}-{n}", std::process::id());
            std::fs::create_dir(&path).unwrap();
            set_mode(&path, 0o700);
            Scratch(path)
        }
    }

    impl Drop for Scratch {
        fn drop(&mut self) {
            let _ = std::fs::remove_dir_all(&self.0);
        }
    }

    fn set_mode(path: &str, mode: u32) {
        std::fs::set_permissions(path, std::fs::Permissions::from_mode(mode)).unwrap();
    }

    fn mode_of(path: &str) -> u32 {
        std::fs::symlink_metadata(path).unwrap().mode() & 0o7777
    }

    fn refusal(parent: &str) -> String {
        match prepare_in(parent, "inst", None) {
            Ok(()) => panic!("{parent} was accepted"),
            Err(e) => format!("{e:#}"),
        }
    }

    #[test]
    fn the_directories_made_are_private_and_found_again() {
        let scratch = Scratch::new("made");
        let parent = format!("{}/torqued", scratch.0);
        prepare_in(&parent, "inst", None).unwrap();
        assert_eq!(mode_of(&parent), 0o700);
        assert_eq!(mode_of(&format!("{parent}/inst")), 0o700);
        // A second start finds both and accepts them; a second instance beside the first.
        prepare_in(&parent, "inst", None).unwrap();
        prepare_in(&parent, "other", None).unwrap();
        assert_eq!(mode_of(&format!("{parent}/other")), 0o700);
    }

    #[test]
    fn with_a_group_the_directories_made_let_it_in() {
        let scratch = Scratch::new("group");
        let parent = format!("{}/torqued", scratch.0);
        let gid = std::fs::metadata(&scratch.0).unwrap().gid();
        prepare_in(&parent, "inst", Some(gid)).unwrap();
        for dir in [parent.clone(), format!("{parent}/inst")] {
            assert_eq!(mode_of(&dir), 0o770, "{dir}");
            assert_eq!(std::fs::metadata(&dir).unwrap().gid(), gid, "{dir}");
        }
        // Without the group, its write access to the directory of instances is refused.
        let refused = refusal(&parent);
        assert!(
            refused.contains(&parent) && refused.contains("mode 770"),
            "{refused}"
        );
    }

    #[test]
    fn a_directory_above_open_to_others_is_refused_naming_it() {
        let scratch = Scratch::new("open");
        let above = format!("{}/above", scratch.0);
        std::fs::create_dir(&above).unwrap();
        set_mode(&above, 0o777);
        let refused = refusal(&format!("{above}/torqued"));
        assert!(
            refused.contains(&format!("component {above} ")) && refused.contains("mode 777"),
            "{refused}"
        );
        // Writable by its group only: refused too, unless that group is the one let in.
        set_mode(&above, 0o770);
        let refused = refusal(&format!("{above}/torqued"));
        assert!(refused.contains("mode 770"), "{refused}");
        let gid = std::fs::metadata(&above).unwrap().gid();
        prepare_in(&format!("{above}/torqued"), "inst", Some(gid)).unwrap();
        // Sticky, like /tmp: accepted.
        let sticky = format!("{}/sticky", scratch.0);
        std::fs::create_dir(&sticky).unwrap();
        set_mode(&sticky, 0o1777);
        prepare_in(&format!("{sticky}/torqued"), "inst", None).unwrap();
    }

    #[test]
    fn a_symbolic_link_on_the_way_is_refused_naming_it() {
        let scratch = Scratch::new("link");
        let real = format!("{}/real", scratch.0);
        std::fs::create_dir(&real).unwrap();
        let link = format!("{}/link", scratch.0);
        std::os::unix::fs::symlink(&real, &link).unwrap();
        let refused = refusal(&format!("{link}/torqued"));
        assert!(
            refused.contains(&format!("component {link} ")) && refused.contains("symbolic link"),
            "{refused}"
        );
        assert!(!std::path::Path::new(&format!("{real}/torqued")).exists());
        // The directory of instances itself a link (to a directory of ours): refused too.
        let refused = refusal(&link);
        assert!(refused.contains("symbolic link"), "{refused}");
    }

    #[test]
    fn directories_of_another_user_are_refused_naming_them() {
        if current_uid() != 0 {
            eprintln!("NOTE: not checked: giving a directory away needs root");
            return;
        }
        let scratch = Scratch::new("owner");
        // Above the directory of instances.
        let above = format!("{}/above", scratch.0);
        std::fs::create_dir(&above).unwrap();
        std::os::unix::fs::chown(&above, Some(65534), None).unwrap();
        let refused = refusal(&format!("{above}/torqued"));
        assert!(
            refused.contains(&format!("component {above} "))
                && refused.contains("owned by uid 65534"),
            "{refused}"
        );
        // The directory of instances made by another user before the server's first start
        // (even owner-only: its owner could move the instance's directory away).
        let planted = format!("{}/torqued", scratch.0);
        std::fs::create_dir(&planted).unwrap();
        set_mode(&planted, 0o755);
        std::os::unix::fs::chown(&planted, Some(65534), None).unwrap();
        let refused = refusal(&planted);
        assert!(
            refused.contains(&planted) && refused.contains("owned by uid 65534"),
            "{refused}"
        );
        assert!(!std::path::Path::new(&format!("{planted}/inst")).exists());
    }
}
