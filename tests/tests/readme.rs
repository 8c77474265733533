//! The README's first steps, run as written against a real server: each `torqued … &` line
//! starts a server (on a private instance, which every later line reaches through
//! `TORQUED_INSTANCE`), every other `torqued`/`torquectl` line must succeed and print.

use std::path::PathBuf;
use std::process::{Command, Stdio};
use std::time::Duration;

use torqued_tests::{binary, wait_bounded, ServerProcess};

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

#[test]
fn the_readme_first_steps_work_as_written() {
    let commands = readme_commands();
    assert!(commands.len() >= 5, "{commands:?}");
    let bin_dir = binary("torqued").parent().unwrap().to_path_buf();
    let path = format!(
        "{}:{}",
        bin_dir.display(),
        std::env::var("PATH").unwrap_or_default()
    );
    let mut server: Option<ServerProcess> = None;
    let mut ran = 0;
    for line in &commands {
        if line.starts_with("export PATH=") {
            continue;
        }
        if let Some(serve) = line.strip_suffix('&') {
            let words: Vec<&str> = serve.split_whitespace().collect();
            assert_eq!(words[0], "torqued", "{line}");
            server = Some(ServerProcess::start_in(
                "readme",
                &words[1..],
                &repository_root(),
            ));
            continue;
        }
        assert!(
            line.starts_with("torqued ") || line.starts_with("torquectl "),
            "unexpected README command: {line}"
        );
        let instance = server.as_ref().map(|s| s.instance.clone());
        let mut command = Command::new("sh");
        command
            .args(["-c", line])
            .current_dir(repository_root())
            .env("PATH", &path)
            .stdin(Stdio::null())
            .stdout(Stdio::piped())
            .stderr(Stdio::piped());
        if let Some(instance) = &instance {
            command.env("TORQUED_INSTANCE", instance);
        }
        let out = wait_bounded(command.spawn().unwrap(), Duration::from_secs(60));
        assert!(
            out.status.success() && !out.stdout.is_empty(),
            "README command failed: {line}\nstdout: {}\nstderr: {}",
            String::from_utf8_lossy(&out.stdout),
            String::from_utf8_lossy(&out.stderr)
        );
        ran += 1;
    }
    assert!(server.is_some(), "the README starts a server");
    assert!(ran >= 5, "ran {ran} commands");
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
