//! The client library's examples, run as a user would against a real server: they must exit 0
//! and print their statistics.

use std::process::{Command, Stdio};
use std::time::Duration;

use torqued_tests::{example, wait_bounded, ServerProcess};

fn run_example(server: &ServerProcess, name: &str, args: &[&str]) -> String {
    let child = Command::new(example(name))
        .args(["--instance", &server.instance])
        .args(args)
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap_or_else(|e| panic!("spawn example {name}: {e}"));
    let out = wait_bounded(child, Duration::from_secs(120));
    let stdout = String::from_utf8_lossy(&out.stdout).into_owned();
    assert!(
        out.status.success(),
        "{name} failed ({}): {stdout}{}",
        out.status,
        String::from_utf8_lossy(&out.stderr)
    );
    stdout
}

#[test]
fn the_examples_run_against_a_server() {
    let server = ServerProcess::start("examples", &["--model", "panda"]);

    let out = run_example(&server, "gravity_loop", &["--seconds", "0.5"]);
    let stats = out
        .lines()
        .find(|line| line.starts_with("rounds "))
        .unwrap_or_else(|| panic!("no statistics line: {out}"));
    assert!(
        stats.contains("p50") && stats.contains("p99") && stats.contains("max"),
        "{stats}"
    );
    assert!(
        stats.contains("µs") && stats.contains("missed deadlines"),
        "{stats}"
    );
    let rounds: usize = stats["rounds ".len()..]
        .split(',')
        .next()
        .and_then(|n| n.trim().parse().ok())
        .unwrap_or_else(|| panic!("rounds in {stats}"));
    assert_eq!(rounds, 500, "{stats}");

    let out = run_example(&server, "zero_copy_batch", &["--batches", "5"]);
    assert!(
        out.lines()
            .any(|line| line.starts_with("throughput ") && line.contains("configurations/s")),
        "no throughput line: {out}"
    );
    assert!(out.contains("tau[0] = ["), "no result row: {out}");
}
