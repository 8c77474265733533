//! Where an instance's root directory lives, and the check of every directory on the way to it.
//!
//! The root directories of one user's instances live in `$XDG_RUNTIME_DIR/torqued` when
//! `XDG_RUNTIME_DIR` is set to an absolute path (the user's own runtime directory, typically
//! `/run/user/<uid>`, mode 700), otherwise in `/tmp/torqued-<uid>` (`uid`: the effective user).
//! Server and clients compute it with [`root_parent`], so they agree as long as they share
//! the user and the environment.
//!
//! A directory on that path is trusted ([`check_path`]) only if no other user can replace
//! what it holds: it is a real directory (not a symbolic link), owned by root or by the user,
//! and writable by no other user unless it is sticky (like `/tmp`, where no one may rename or
//! remove another's entries). Write access for one group is accepted only where the caller
//! names that group ([`Trust::group`]).

use std::ffi::OsStr;
use std::os::unix::fs::MetadataExt;
use std::path::{Component, Path, PathBuf};

/// The environment variable naming the user's runtime directory.
pub const RUNTIME_DIR_ENV: &str = "XDG_RUNTIME_DIR";
/// The directory made in `$XDG_RUNTIME_DIR` for the user's instances.
pub const RUNTIME_SUBDIR: &str = "torqued";
/// The per-user directory made in `/tmp` without `XDG_RUNTIME_DIR`: `/tmp/torqued-<uid>`.
pub const TMP_PREFIX: &str = "/tmp/torqued-";

/// This process's effective user id (the owner of what it creates).
pub fn effective_uid() -> u32 {
    rustix::process::geteuid().as_raw()
}

/// Where this user's instances keep their root directories, for this process's environment
/// and effective user (see the module's documentation).
pub fn root_parent() -> String {
    root_parent_for(
        std::env::var_os(RUNTIME_DIR_ENV).as_deref(),
        effective_uid(),
    )
}

/// [`root_parent`] for a given `XDG_RUNTIME_DIR` value and user: `<runtime dir>/torqued` if
/// the value is an absolute path in UTF-8 (iceoryx2 takes its root path as text), else
/// `/tmp/torqued-<uid>`.
pub fn root_parent_for(runtime_dir: Option<&OsStr>, uid: u32) -> String {
    match runtime_dir.and_then(OsStr::to_str) {
        Some(dir) if dir.starts_with('/') => {
            format!("{}/{RUNTIME_SUBDIR}", dir.trim_end_matches('/'))
        }
        _ => format!("{TMP_PREFIX}{uid}"),
    }
}

/// The root directory of an instance (its iceoryx2 root path), without a trailing `/`.
pub fn root_dir(instance: &str) -> String {
    format!("{}/{instance}", root_parent())
}

/// Whom the directories of a root path may belong to and be writable by.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Trust {
    /// The user besides root that may own them (this process's effective user).
    pub uid: u32,
    /// The group that may write to them (the server's `--group`), if any.
    pub group: Option<u32>,
}

impl Trust {
    /// This process's effective user, with write access for `group` accepted.
    pub fn this_user(group: Option<u32>) -> Trust {
        Trust {
            uid: effective_uid(),
            group,
        }
    }
}

/// What is wrong with one directory of a root path.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Problem {
    /// The path is not absolute or has a `.` or `..` component.
    NotPlain,
    /// It does not exist.
    Missing,
    /// It cannot be inspected (the error).
    Unreadable(String),
    /// It is a symbolic link.
    Symlink,
    /// It is not a directory.
    NotDirectory,
    /// It belongs to another user.
    Owner {
        /// Its owner.
        uid: u32,
        /// The user it should belong to (or root).
        expected: u32,
    },
    /// Others, or a group not trusted, may write to it, and it is not sticky.
    Writable {
        /// Its permission bits.
        mode: u32,
        /// Its group.
        gid: u32,
    },
}

/// A directory of a root path that is not to be trusted, and why.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct UnsafeComponent {
    /// The directory.
    pub path: PathBuf,
    /// What is wrong with it.
    pub problem: Problem,
}

impl std::fmt::Display for UnsafeComponent {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let path = self.path.display();
        write!(f, "root path component {path} ")?;
        match &self.problem {
            Problem::NotPlain => write!(f, "is not an absolute path without '.' or '..'"),
            Problem::Missing => write!(f, "does not exist"),
            Problem::Unreadable(e) => write!(f, "cannot be inspected: {e}"),
            Problem::Symlink => write!(
                f,
                "is a symbolic link (not followed: it could point anywhere); give the real \
                 directory"
            ),
            Problem::NotDirectory => write!(f, "is not a directory"),
            Problem::Owner { uid, expected } => write!(
                f,
                "is owned by uid {uid}, neither root nor this user (uid {expected}): that \
                 user could move or replace what it holds"
            ),
            Problem::Writable { mode, .. } if mode & 0o002 != 0 => write!(
                f,
                "has mode {:03o} and is not sticky: any user could replace what it holds; \
                 `chmod o-w {path}`",
                mode & 0o777
            ),
            Problem::Writable { mode, gid } => write!(
                f,
                "has mode {:03o} and is not sticky: the users of group {gid} could replace \
                 what it holds; `chmod g-w {path}`, or trust that group with `--group {gid}`",
                mode & 0o777
            ),
        }
    }
}

impl std::error::Error for UnsafeComponent {}

/// Checks one directory (not the directories above it) without following a symbolic link.
pub fn check_directory(path: &Path, trust: &Trust) -> Result<(), UnsafeComponent> {
    let unsafe_because = |problem| UnsafeComponent {
        path: path.to_path_buf(),
        problem,
    };
    let meta = match std::fs::symlink_metadata(path) {
        Ok(meta) => meta,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => {
            return Err(unsafe_because(Problem::Missing))
        }
        Err(e) => return Err(unsafe_because(Problem::Unreadable(e.to_string()))),
    };
    if meta.file_type().is_symlink() {
        return Err(unsafe_because(Problem::Symlink));
    }
    if !meta.is_dir() {
        return Err(unsafe_because(Problem::NotDirectory));
    }
    if meta.uid() != 0 && meta.uid() != trust.uid {
        return Err(unsafe_because(Problem::Owner {
            uid: meta.uid(),
            expected: trust.uid,
        }));
    }
    let mode = meta.mode();
    let sticky = mode & 0o1000 != 0;
    let others_write = mode & 0o002 != 0;
    let group_write = mode & 0o020 != 0 && trust.group != Some(meta.gid());
    if (others_write || group_write) && !sticky {
        return Err(unsafe_because(Problem::Writable {
            mode,
            gid: meta.gid(),
        }));
    }
    Ok(())
}

/// Checks every directory of `path`, from `/` down to `path` itself, in that order: the first
/// one that is missing or not to be trusted is the error.
///
/// Checking first and using the path afterwards (by name: iceoryx2 opens its files by path) is
/// safe once every directory passed: only its owner (root or this user) can rename, remove or
/// replace an entry of a directory that no one else may write to; in a sticky directory others
/// may add entries but not rename or remove one that is not theirs. So no other user can swap
/// any directory of the path once checked. The directories are checked from the top, each
/// with `lstat` (a symbolic link is refused, never followed), so the name checked is the
/// directory used.
pub fn check_path(path: &Path, trust: &Trust) -> Result<(), UnsafeComponent> {
    if !path.is_absolute() {
        return Err(UnsafeComponent {
            path: path.to_path_buf(),
            problem: Problem::NotPlain,
        });
    }
    let mut prefix = PathBuf::new();
    for component in path.components() {
        match component {
            Component::RootDir => prefix.push("/"),
            Component::Normal(name) => prefix.push(name),
            Component::CurDir | Component::ParentDir | Component::Prefix(_) => {
                return Err(UnsafeComponent {
                    path: path.to_path_buf(),
                    problem: Problem::NotPlain,
                })
            }
        }
        check_directory(&prefix, trust)?;
    }
    Ok(())
}

/// The check a client makes of an instance's root directory `dir` before it opens the
/// instance: [`check_path`] for this user, with write access accepted for the group of `dir`
/// itself (the server's `--group`: only the owner of `dir`, which the check requires to be root
/// or this user, can have given it that group). A [`Problem::Missing`] directory means no
/// server has set the instance up.
pub fn check_for_client(dir: &Path) -> Result<(), UnsafeComponent> {
    let group = std::fs::symlink_metadata(dir).ok().map(|meta| meta.gid());
    check_path(dir, &Trust::this_user(group))
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::os::unix::fs::PermissionsExt;

    #[test]
    fn the_runtime_directory_is_preferred_when_absolute() {
        let parent = |dir: Option<&str>| root_parent_for(dir.map(OsStr::new), 1000);
        assert_eq!(parent(Some("/run/user/1000")), "/run/user/1000/torqued");
        assert_eq!(parent(Some("/run/user/1000/")), "/run/user/1000/torqued");
        assert_eq!(parent(Some("/")), "/torqued");
        // Unset, empty or relative: the per-user directory in /tmp.
        assert_eq!(parent(None), "/tmp/torqued-1000");
        assert_eq!(parent(Some("")), "/tmp/torqued-1000");
        assert_eq!(parent(Some("run/user/1000")), "/tmp/torqued-1000");
    }

    /// A fresh directory under /tmp, removed when dropped.
    struct Scratch(PathBuf);
    impl Scratch {
        fn new(tag: &str) -> Scratch {
            static NEXT: std::sync::atomic::AtomicUsize = std::sync::atomic::AtomicUsize::new(0);
            let n = NEXT.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
            let path = PathBuf::from(format!("/tmp/root-path-{tag}-{}-{n}", std::process::id()));
            std::fs::create_dir(&path).unwrap();
            std::fs::set_permissions(&path, std::fs::Permissions::from_mode(0o700)).unwrap();
            Scratch(path)
        }
    }
    impl Drop for Scratch {
        fn drop(&mut self) {
            let _ = std::fs::remove_dir_all(&self.0);
        }
    }

    fn problem(path: &Path, trust: &Trust) -> Option<Problem> {
        check_path(path, trust).err().map(|e| e.problem)
    }

    #[test]
    fn a_private_directory_passes_and_its_missing_child_is_named() {
        let scratch = Scratch::new("fine");
        let me = Trust::this_user(None);
        assert_eq!(check_path(&scratch.0, &me), Ok(()));
        let missing = scratch.0.join("absent");
        let error = check_path(&missing, &me).unwrap_err();
        assert_eq!(error.path, missing);
        assert_eq!(error.problem, Problem::Missing);
        assert_eq!(
            problem(Path::new("relative/path"), &me),
            Some(Problem::NotPlain)
        );
        assert_eq!(
            problem(&scratch.0.join("..").join("x"), &me),
            Some(Problem::NotPlain)
        );
    }

    #[test]
    fn writable_directories_pass_only_when_sticky_or_of_the_trusted_group() {
        let scratch = Scratch::new("writable");
        let me = Trust::this_user(None);
        let set = |mode| {
            std::fs::set_permissions(&scratch.0, std::fs::Permissions::from_mode(mode)).unwrap()
        };
        set(0o777);
        let error = check_path(&scratch.0, &me).unwrap_err();
        assert_eq!(error.path, scratch.0);
        assert!(matches!(error.problem, Problem::Writable { .. }));
        assert!(error.to_string().contains("mode 777"), "{error}");
        set(0o1777);
        assert_eq!(check_path(&scratch.0, &me), Ok(()));
        set(0o770);
        assert!(matches!(
            problem(&scratch.0, &me),
            Some(Problem::Writable { .. })
        ));
        let gid = std::fs::metadata(&scratch.0).unwrap().gid();
        assert_eq!(check_path(&scratch.0, &Trust::this_user(Some(gid))), Ok(()));
    }

    #[test]
    fn symbolic_links_and_files_are_refused() {
        let scratch = Scratch::new("links");
        let me = Trust::this_user(None);
        let real = scratch.0.join("real");
        std::fs::create_dir(&real).unwrap();
        let link = scratch.0.join("link");
        std::os::unix::fs::symlink(&real, &link).unwrap();
        let error = check_path(&link.join("below"), &me).unwrap_err();
        assert_eq!((error.path, error.problem), (link, Problem::Symlink));
        let file = scratch.0.join("file");
        std::fs::write(&file, b"").unwrap();
        assert_eq!(problem(&file, &me), Some(Problem::NotDirectory));
    }

    #[test]
    fn a_directory_of_another_user_is_refused() {
        let scratch = Scratch::new("owner");
        // Giving a directory away needs root; as anyone else the other user is the caller.
        let me = Trust::this_user(None);
        let stranger = Trust {
            uid: me.uid.wrapping_add(12345),
            group: None,
        };
        if me.uid == 0 {
            std::os::unix::fs::chown(&scratch.0, Some(65534), None).unwrap();
            assert_eq!(
                problem(&scratch.0, &me),
                Some(Problem::Owner {
                    uid: 65534,
                    expected: 0
                })
            );
        } else {
            assert_eq!(
                problem(&scratch.0, &stranger),
                Some(Problem::Owner {
                    uid: me.uid,
                    expected: stranger.uid
                })
            );
        }
    }
}
