//! Clients killed at every moment of connecting, a process that takes all it may, and what a
//! stopping server or `torqued cleanup` leaves: nothing may freeze the instance, lock other
//! clients out or stay behind.
//!
//! These tests load the machine, so they run one at a time (`SERIAL`). Their figures are
//! printed (`cargo test --profile ci -p torqued-tests --test killed_clients -- --nocapture`).

use std::process::{Child, Command, Output, Stdio};
use std::sync::Mutex;
use std::time::{Duration, Instant};

use serde_json::Value;
use torqued_tests::{binary, leftovers, wait_bounded, ServerProcess};

static SERIAL: Mutex<()> = Mutex::new(());

fn serial() -> std::sync::MutexGuard<'static, ()> {
    SERIAL
        .lock()
        .unwrap_or_else(|poisoned| poisoned.into_inner())
}

const Q: &str = "0,0.1,0.2,-1,0,1,0.3";

/// `torquectl gravity` on `instance` with a client timeout of `timeout_s` seconds.
fn gravity(instance: &str, timeout_s: &str) -> Output {
    let child = Command::new(binary("torquectl"))
        .args(["--instance", instance, "--timeout", timeout_s])
        .args(["gravity", "--model", "panda", "--q", Q, "--json"])
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("spawn torquectl");
    wait_bounded(child, Duration::from_secs(60))
}

/// A torquectl that will be killed while it connects.
fn doomed_client(instance: &str) -> Child {
    Command::new(binary("torquectl"))
        .args(["--instance", instance, "--timeout", "5"])
        .args(["rnea", "--model", "panda", "--q", Q])
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .expect("spawn torquectl")
}

/// Time for `torqued --instance I cleanup`, and its output.
fn cleanup(instance: &str) -> (Duration, Output) {
    let started = Instant::now();
    let child = Command::new(binary("torqued"))
        .args(["--instance", instance, "cleanup"])
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("spawn torqued cleanup");
    let output = wait_bounded(child, Duration::from_secs(30));
    (started.elapsed(), output)
}

/// A small deterministic sequence for the kill delays (no extra dependency).
fn next_delay_ms(state: &mut u64) -> u64 {
    *state = state
        .wrapping_mul(6_364_136_223_846_793_005)
        .wrapping_add(1_442_695_040_888_963_407);
    2 + (*state >> 33) % 29
}

/// 1 500 torquectl processes (`TORQUED_KILLS` changes it), ten at a time, each SIGKILLed
/// 2–30 ms after it starts — in the middle of creating its node, its ports, its connections.
/// Meanwhile a 1 kHz control loop runs; its worst round trip is printed. Afterwards a new
/// client gets the known answer within 3 s, SIGTERM stops the server within 1 s, and
/// `torqued cleanup` finishes within 5 s and leaves nothing.
#[test]
fn clients_killed_while_connecting_never_freeze_the_instance() {
    let _serial = serial();
    let kills: usize = std::env::var("TORQUED_KILLS")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(1500);
    let mut server = ServerProcess::start("killconn", &["--model", "panda"]);
    let instance = server.instance.clone();
    let known = gravity(&instance, "60");
    assert!(known.status.success(), "{known:?}");
    let control = Command::new(binary("load_client"))
        .args(["--instance", &instance, "--model", "panda"])
        .args(["--period-us", "1000", "--duration-ms", "4000"])
        .args(["--timeout-ms", "30000"])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("spawn load_client");

    let started = Instant::now();
    let mut seed = 0x5eed_u64;
    let mut running: Vec<(Child, Instant)> = Vec::new();
    let mut launched = 0;
    while launched < kills || !running.is_empty() {
        while running.len() < 10 && launched < kills {
            let child = doomed_client(&instance);
            let kill_at = Instant::now() + Duration::from_millis(next_delay_ms(&mut seed));
            running.push((child, kill_at));
            launched += 1;
        }
        let now = Instant::now();
        running.retain_mut(|(child, kill_at)| {
            if now < *kill_at {
                return true;
            }
            let _ = child.kill();
            let _ = child.wait();
            false
        });
        std::thread::sleep(Duration::from_millis(1));
    }
    let storm = started.elapsed();

    let output = wait_bounded(control, Duration::from_secs(120));
    let stdout = String::from_utf8_lossy(&output.stdout);
    let loop_summary: Value = serde_json::from_str(stdout.trim())
        .unwrap_or_else(|e| panic!("{e}: {stdout}{}", String::from_utf8_lossy(&output.stderr)));
    println!(
        "{kills} clients killed while connecting in {storm:?}; the control loop meanwhile: \
         {loop_summary}"
    );
    assert_eq!(loop_summary["mismatches"], 0, "{loop_summary}");
    assert!(
        loop_summary["errors"].as_object().unwrap().is_empty(),
        "{loop_summary}"
    );

    // Served again within 3 s (each try waits at most 1 s for its answer).
    let after = Instant::now();
    let served = loop {
        let output = gravity(&instance, "1");
        if output.status.success() {
            break output;
        }
        assert!(
            after.elapsed() < Duration::from_secs(3),
            "no answer within 3 s after the kills: {}",
            String::from_utf8_lossy(&output.stderr)
        );
    };
    println!("answered {:?} after the kills", after.elapsed());
    assert_eq!(
        served.stdout, known.stdout,
        "a different answer after the kills"
    );
    // What the dead left is cleared while the server runs, not kept until it exits: a few
    // seconds after the kills, the nodes left are the live ones (the server's, its cleaner's)
    // and those of the last clients killed.
    let nodes = std::path::Path::new(&torqued_shared::services::root_dir(&instance)).join("nodes");
    let deadline = Instant::now() + Duration::from_secs(10);
    let node_dirs = loop {
        let count = std::fs::read_dir(&nodes)
            .map(|dir| dir.flatten().filter(|e| e.path().is_dir()).count())
            .unwrap_or(0);
        if count <= 12 || Instant::now() >= deadline {
            break count;
        }
        std::thread::sleep(Duration::from_millis(200));
    };
    println!("node directories left after the kills: {node_dirs}");
    assert!(
        node_dirs <= 12,
        "{node_dirs} node directories kept after {kills} kills"
    );

    let signalled = Instant::now();
    let status = server.stop_with("TERM").expect("the server stopped");
    let stop = signalled.elapsed();
    println!("stopped {stop:?} after SIGTERM ({status})");
    assert!(status.success(), "{status}");
    assert!(stop < Duration::from_secs(1), "SIGTERM took {stop:?}");

    let (took, output) = cleanup(&instance);
    println!(
        "cleanup in {took:?}: {}",
        String::from_utf8_lossy(&output.stdout)
    );
    assert!(output.status.success(), "{output:?}");
    assert!(took < Duration::from_secs(5), "cleanup took {took:?}");
    assert_eq!(leftovers(&instance), Vec::<String>::new());
}

/// A clean stop leaves nothing of the instance, on SIGTERM, SIGINT and SIGHUP alike (a closed
/// terminal), after clients came, went and were killed.
#[test]
fn every_stop_signal_exits_cleanly_and_leaves_nothing() {
    let _serial = serial();
    for signal in ["TERM", "INT", "HUP"] {
        let mut server = ServerProcess::start("clean-stop", &["--model", "panda"]);
        let instance = server.instance.clone();
        assert!(gravity(&instance, "60").status.success());
        for _ in 0..3 {
            let mut doomed = doomed_client(&instance);
            std::thread::sleep(Duration::from_millis(100));
            let _ = doomed.kill();
            let _ = doomed.wait();
        }
        let status = server.stop_with(signal).expect("the server stopped");
        assert!(status.success(), "SIG{signal}: {status}");
        assert_eq!(leftovers(&instance), Vec::<String>::new(), "SIG{signal}");
    }
}

/// After a server and its clients were SIGKILLed, `torqued cleanup` finds no live process
/// (it asks iceoryx2's node state, not the directory) and removes everything.
#[test]
fn cleanup_after_killed_processes_counts_no_live_one_and_removes_all() {
    let _serial = serial();
    let mut server = ServerProcess::start("killed-all", &["--model", "panda"]);
    let instance = server.instance.clone();
    let mut doomed = Vec::new();
    for _ in 0..4 {
        let mut child = Command::new(binary("crash_client"))
            .args([&instance, "panda", "1000", "1"])
            .stdout(Stdio::piped())
            .stderr(Stdio::null())
            .spawn()
            .expect("spawn crash_client");
        let mut line = String::new();
        std::io::BufRead::read_line(
            &mut std::io::BufReader::new(child.stdout.take().unwrap()),
            &mut line,
        )
        .unwrap();
        assert_eq!(line.trim(), "submitted");
        doomed.push(child);
    }
    server.stop_with("KILL");
    for mut child in doomed {
        let _ = child.kill();
        let _ = child.wait();
    }
    assert!(!leftovers(&instance).is_empty(), "the kills left nothing?");
    let (took, output) = cleanup(&instance);
    let said = String::from_utf8_lossy(&output.stdout);
    println!("cleanup in {took:?}: {said}");
    assert!(output.status.success(), "{output:?}");
    assert!(!said.contains("live process"), "{said}");
    assert_eq!(leftovers(&instance), Vec::<String>::new());
}

/// A process that opens as many handles as it can gets a quarter of `--max-clients`, and is
/// told why it gets no more; another process is still served. When every handle is taken,
/// the next client is told "instance full: N of N clients".
#[test]
fn a_greedy_process_leaves_room_and_a_full_instance_says_so() {
    let _serial = serial();
    let server = ServerProcess::start("greedy", &["--model", "panda", "--max-clients", "8"]);
    let instance = server.instance.clone();
    // This test process is the greedy one: connections and handles in a loop.
    let mut held = Vec::new();
    let mut refusal = None;
    for _ in 0..20 {
        let client = match torqued_client::Client::connect(&instance) {
            Ok(client) => client,
            Err(e) => {
                refusal = Some(e.to_string());
                break;
            }
        };
        match client.model("panda") {
            Ok(handle) => held.push((client, handle)),
            Err(e) => {
                refusal = Some(e.to_string());
                break;
            }
        }
    }
    assert_eq!(held.len(), 2, "a quarter of 8 handles for one process");
    let refusal = refusal.expect("the third handle was refused");
    assert!(
        refusal.contains("the most one process may (2)"),
        "{refusal}"
    );
    // Another process is served while the greedy one holds all it may.
    let other = gravity(&instance, "10");
    assert!(
        other.status.success(),
        "{}",
        String::from_utf8_lossy(&other.stderr)
    );

    // Three more processes hold two handles each: 8 of 8. Each is started once the one
    // before has attached both (it says so on stderr), and no probe runs meanwhile: a probe's
    // own handle would take a slot a holder needs.
    // (Each holder's stderr stays open, read no further, so that it can write there.)
    let holders: Vec<(Child, std::io::BufReader<std::process::ChildStderr>)> = (0..3)
        .map(|_| {
            let mut holder = Command::new(binary("load_client"))
                .args([
                    "--instance",
                    &instance,
                    "--model",
                    "panda",
                    "--model",
                    "panda",
                ])
                .args(["--period-us", "5000", "--duration-ms", "60000"])
                .stdout(Stdio::null())
                .stderr(Stdio::piped())
                .spawn()
                .expect("spawn load_client");
            let mut said = String::new();
            let mut stderr = std::io::BufReader::new(holder.stderr.take().expect("piped stderr"));
            std::io::BufRead::read_line(&mut stderr, &mut said).expect("read the holder's stderr");
            assert_eq!(said.trim(), "attached", "a holder failed: {said}");
            (holder, stderr)
        })
        .collect();
    let deadline = Instant::now() + Duration::from_secs(30);
    let full = loop {
        let output = gravity(&instance, "10");
        let stderr = String::from_utf8_lossy(&output.stderr).into_owned();
        if !output.status.success() && stderr.contains("instance full") {
            break stderr;
        }
        assert!(Instant::now() < deadline, "never full: {stderr}");
        std::thread::sleep(Duration::from_millis(100));
    };
    assert!(full.contains("instance full: 8 of 8 clients"), "{full}");
    for (mut holder, _stderr) in holders {
        let _ = holder.kill();
        let _ = holder.wait();
    }
    drop(held);
}

/// A client killed between creating its first connection's file and sizing it (it kills
/// itself there: `half_made_client`) leaves an empty file of a dead node, on which iceoryx2's
/// clean-up of that node waits without end. The instance still answers within 3 s, stops
/// within 1 s of SIGTERM, and `torqued cleanup` finishes within 5 s and leaves nothing.
#[test]
fn a_client_killed_inside_a_connections_creation_freezes_nothing() {
    let _serial = serial();
    let mut server = ServerProcess::start("halfmade", &["--model", "panda"]);
    let instance = server.instance.clone();
    let known = gravity(&instance, "60");
    assert!(known.status.success(), "{known:?}");
    let output = wait_bounded(
        Command::new(binary("half_made_client"))
            .arg(&instance)
            .stdout(Stdio::null())
            .stderr(Stdio::piped())
            .spawn()
            .expect("spawn half_made_client"),
        Duration::from_secs(30),
    );
    assert_eq!(
        std::os::unix::process::ExitStatusExt::signal(&output.status),
        Some(libc::SIGKILL),
        "half_made_client did not die inside a connection's creation: {output:?}"
    );
    let empty: Vec<String> = leftovers(&instance)
        .into_iter()
        .filter(|path| std::fs::metadata(path).is_ok_and(|m| m.is_file() && m.len() == 0))
        .collect();
    assert!(!empty.is_empty(), "no empty file left by the dead client");
    println!("left by the dead client: {empty:?}");

    let after = Instant::now();
    let served = loop {
        let output = gravity(&instance, "1");
        if output.status.success() {
            break output;
        }
        assert!(
            after.elapsed() < Duration::from_secs(3),
            "no answer within 3 s: {}",
            String::from_utf8_lossy(&output.stderr)
        );
    };
    assert_eq!(served.stdout, known.stdout);
    // A new client attaches after the dead one's clean-up has come and gone.
    std::thread::sleep(Duration::from_millis(1500));
    assert_eq!(gravity(&instance, "2").stdout, known.stdout);

    let signalled = Instant::now();
    let status = server.stop_with("TERM").expect("the server stopped");
    let stop = signalled.elapsed();
    assert!(status.success(), "{status}");
    assert!(stop < Duration::from_secs(1), "SIGTERM took {stop:?}");
    let (took, output) = cleanup(&instance);
    assert!(output.status.success(), "{output:?}");
    assert!(took < Duration::from_secs(5), "cleanup took {took:?}");
    assert_eq!(leftovers(&instance), Vec::<String>::new());
}
