//! The README's first steps, run as written against a real server: the block pasted into a
//! shell (on a private instance, `TORQUED_INSTANCE`) must succeed and print.

use std::path::PathBuf;
use std::process::{Command, Stdio};
use std::time::Duration;

use torqued_tests::{binary, leftovers, unique_instance, wait_bounded, ServerProcess};

fn repository_root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("..")
}

/// The shell lines of the block after the `<!-- readme-commands -->` marker, comments cut.
fn readme_commands() -> Vec<String> {
    let text = std::fs::read_to_string(repository_root().join("README.md")).unwrap();
    let after = text
        .split("<!-- readme-commands -->")
        .nth(1)
        .expect("README has a <!-- readme-commands --> block");
    let block = after
        .split("```sh\n")
        .nth(1)
        .and_then(|b| b.split("```").next())
        .expect("a ```sh block follows the marker");
    block
        .lines()
        .map(|line| match line.find(" #") {
            Some(at) => line[..at].trim().to_string(),
            None => line.trim().to_string(),
        })
        .filter(|line| !line.is_empty())
        .collect()
}

/// The block is run as one shell script, as a user pasting it would: `torqued &` starts the
/// server and the next line's client waits for it (torquectl's `--wait-for-server`), with no
/// readiness wait of the test's own. The instance is a private one (`TORQUED_INSTANCE`), and
/// the server is stopped (SIGTERM) when the script ends, leaving nothing behind.
#[test]
fn the_readme_first_steps_work_as_written() {
    let commands = readme_commands();
    assert!(commands.len() >= 5, "{commands:?}");
    assert!(
        commands.iter().any(|line| line.ends_with('&')),
        "the README starts a server"
    );
    let bin_dir = binary("torqued").parent().unwrap().to_path_buf();
    let instance = unique_instance("readme");
    // `jobs -p` is empty in a trap of a non-interactive sh: the servers' pids are kept.
    let mut script =
        String::from("set -e\nservers=\ntrap 'kill -TERM $servers 2>/dev/null; wait' EXIT\n");
    for line in &commands {
        if line.starts_with("export PATH=") {
            // The binaries of this build, wherever the README puts them.
            script.push_str(&format!("export PATH=\"{}:$PATH\"\n", bin_dir.display()));
        } else {
            assert!(
                line.starts_with("torqued") || line.starts_with("torquectl "),
                "unexpected README command: {line}"
            );
            script.push_str(line);
            script.push('\n');
            if line.ends_with('&') {
                script.push_str("servers=\"$servers $!\"\n");
            }
        }
    }
    let child = Command::new("sh")
        .args(["-c", &script])
        .current_dir(repository_root())
        .env("TORQUED_INSTANCE", &instance)
        .env("RUST_LOG", "warn")
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let out = wait_bounded(child, Duration::from_secs(120));
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "the README's first steps failed\nscript:\n{script}\nstdout: {stdout}\nstderr: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    // Every client line printed something: the tables' units and the JSON keys are there.
    for expected in ["panda", "N·m", "\"tau\"", "qdd"] {
        assert!(stdout.contains(expected), "no {expected} in: {stdout}");
    }
    assert_eq!(leftovers(&instance), Vec::<String>::new());
}

/// `torquectl … | head -1` and `torqued … | head -1`: the writer meets a closed pipe and ends
/// quietly, with status 0 and no backtrace.
#[test]
fn a_closed_pipe_ends_quietly() {
    let server = ServerProcess::start("pipe", &["--model", "panda", "--model", "ur5"]);
    for (program, args) in [
        ("torquectl", vec!["models", "--json"]),
        ("torquectl", vec!["completions", "bash"]),
        ("torqued", vec!["models", "--json"]),
        ("torqued", vec!["inspect", "--model", "solo12"]),
    ] {
        let mut child = Command::new(binary(program))
            .args(&args)
            .env("TORQUED_INSTANCE", &server.instance)
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap();
        // Close the pipe before the program writes (it connects or builds a model first), as
        // a reader that has seen enough would: its first write meets a closed pipe.
        drop(child.stdout.take());
        let out = wait_bounded(child, Duration::from_secs(30));
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert!(
            out.status.success() && !stderr.contains("panicked"),
            "{program} {args:?}: {:?} {stderr}",
            out.status
        );
    }
}

/// Human output names joint, type, value and unit on every row.
#[test]
fn human_output_is_a_table_with_units() {
    let server = ServerProcess::start("table", &["--model", "panda"]);
    let out = server.torquectl(
        &["gravity", "--model", "panda", "--q", "0,0.1,0.2,-1,0,1,0.3"],
        None,
    );
    assert!(out.status.success());
    let text = String::from_utf8_lossy(&out.stdout);
    let lines: Vec<&str> = text.lines().collect();
    assert_eq!(lines.len(), 8, "{text}");
    assert!(
        lines[0].contains("joint") && lines[0].contains("unit"),
        "{text}"
    );
    for row in &lines[1..] {
        let cells: Vec<&str> = row.split_whitespace().collect();
        assert_eq!(cells.len(), 4, "{row}");
        assert!(
            cells[0].starts_with("panda_joint") && cells[1] == "revolute",
            "{row}"
        );
        assert!(
            cells[2].parse::<f64>().is_ok() && !cells[2].contains('e'),
            "{row}"
        );
        assert_eq!(cells[3], "N·m", "{row}");
    }
}
