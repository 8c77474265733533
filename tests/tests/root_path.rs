//! The instance's root path: `$XDG_RUNTIME_DIR/torqued/<instance>` when XDG_RUNTIME_DIR is set,
//! used by server and clients alike, and every directory on it checked — a directory of
//! another user, one writable by others (not sticky) or a symbolic link on the way is refused,
//! naming it.

use std::os::unix::fs::{MetadataExt, PermissionsExt};
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::Duration;

use torqued_tests::{binary, run_torquectl_with_env, unique_instance, wait_bounded, ServerProcess};

/// A fresh directory under /tmp (owner-only), removed when dropped.
struct Scratch(PathBuf);

impl Scratch {
    fn new(tag: &str) -> Scratch {
        let path = PathBuf::from(format!("/tmp/{}", unique_instance(&format!("xdg_{tag}"))));
        std::fs::create_dir(&path).unwrap();
        set_mode(&path, 0o700);
        Scratch(path)
    }

    fn text(&self) -> &str {
        self.0.to_str().unwrap()
    }
}

impl Drop for Scratch {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

fn set_mode(path: &Path, mode: u32) {
    std::fs::set_permissions(path, std::fs::Permissions::from_mode(mode)).unwrap();
}

fn mode_of(path: &Path) -> u32 {
    std::fs::symlink_metadata(path).unwrap().mode() & 0o7777
}

/// Starts `torqued serve` with `XDG_RUNTIME_DIR=runtime_dir` and expects it to refuse to start:
/// returns its standard error. A server that starts instead is killed after a while and the
/// test fails.
fn refused_with_runtime_dir(runtime_dir: &str) -> String {
    let child = Command::new(binary("torqued"))
        .args([
            "--instance",
            &unique_instance("refused"),
            "serve",
            "--model",
            "double_pendulum",
            "--mode",
            "wait",
        ])
        .env("XDG_RUNTIME_DIR", runtime_dir)
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .expect("spawn torqued");
    let out = wait_bounded(child, Duration::from_secs(20));
    let stderr = String::from_utf8_lossy(&out.stderr).into_owned();
    assert!(!out.status.success(), "started: {stderr}");
    stderr
}

#[test]
fn server_and_clients_use_the_runtime_directory() {
    let scratch = Scratch::new("fine");
    let env = [("XDG_RUNTIME_DIR", scratch.text())];
    let server = ServerProcess::start_with_env("xdg", &["--model", "double_pendulum"], &env);
    let parent = scratch.0.join("torqued");
    let dir = parent.join(&server.instance);
    assert_eq!(mode_of(&parent), 0o700, "{}", parent.display());
    assert_eq!(mode_of(&dir), 0o700, "{}", dir.display());

    // A client with the same XDG_RUNTIME_DIR finds the server.
    let out = run_torquectl_with_env(&server.instance, &["models"], &env);
    assert!(
        out.status.success() && String::from_utf8_lossy(&out.stdout).contains("double_pendulum"),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    // Without it the client looks in /tmp/torqued-<uid>, where this instance is not.
    let out = run_torquectl_with_env(&server.instance, &["models"], &[("XDG_RUNTIME_DIR", "")]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        !out.status.success() && stderr.contains("no torqued server"),
        "{stderr}"
    );
    let fallback = torqued_shared::root_path::root_parent_for(
        None,
        torqued_shared::root_path::effective_uid(),
    );
    assert!(!Path::new(&format!("{fallback}/{}", server.instance)).exists());

    // A root path that others could have changed since is not used by a client either.
    set_mode(&scratch.0, 0o777);
    let out = run_torquectl_with_env(&server.instance, &["models"], &env);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        !out.status.success()
            && stderr.contains(&format!("component {} ", scratch.text()))
            && stderr.contains("mode 777"),
        "{stderr}"
    );
    set_mode(&scratch.0, 0o700);
}

#[test]
fn a_runtime_directory_of_another_user_is_refused() {
    let scratch = Scratch::new("owner");
    // Giving a directory away needs root (the tests run as root in CI).
    if let Err(e) = std::os::unix::fs::chown(&scratch.0, Some(65534), None) {
        eprintln!("NOTE: not checked: cannot chown ({e}); run as root");
        return;
    }
    let stderr = refused_with_runtime_dir(scratch.text());
    assert!(
        stderr.contains(&format!("component {} ", scratch.text()))
            && stderr.contains("owned by uid 65534"),
        "{stderr}"
    );
    assert!(!scratch.0.join("torqued").exists());
}

#[test]
fn a_runtime_directory_writable_by_others_is_refused() {
    let scratch = Scratch::new("open");
    for (mode, says) in [(0o777, "mode 777"), (0o775, "mode 775")] {
        set_mode(&scratch.0, mode);
        let stderr = refused_with_runtime_dir(scratch.text());
        assert!(
            stderr.contains(&format!("component {} ", scratch.text())) && stderr.contains(says),
            "{mode:o}: {stderr}"
        );
        assert!(!scratch.0.join("torqued").exists());
    }
}

#[test]
fn a_symbolic_link_on_the_root_path_is_refused() {
    let scratch = Scratch::new("link");
    let real = scratch.0.join("real");
    std::fs::create_dir(&real).unwrap();
    set_mode(&real, 0o700);
    let link = scratch.0.join("link");
    std::os::unix::fs::symlink(&real, &link).unwrap();
    let stderr = refused_with_runtime_dir(link.to_str().unwrap());
    assert!(
        stderr.contains(&format!("component {} ", link.display()))
            && stderr.contains("symbolic link"),
        "{stderr}"
    );
    assert!(!real.join("torqued").exists());
}
