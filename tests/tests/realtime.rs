//! `--realtime-priority P`: the service thread runs under SCHED_FIFO at P and answers, the
//! attacher thread at P − 1, the workers stay ordinary; out-of-range priorities are refused;
//! where this process may not use SCHED_FIFO, the server refuses to start and says why.

use std::process::{Command, Stdio};
use std::time::Duration;

use torqued_tests::{binary, unique_instance, wait_bounded, ServerProcess};

/// Whether this process may put a thread under SCHED_FIFO (tried, with the server's own
/// call, on a scratch thread).
fn may_use_fifo() -> bool {
    std::thread::spawn(|| torqued_server::realtime::make_current_thread_realtime(10).is_ok())
        .join()
        .unwrap()
}

/// (thread id, policy, real-time priority, name) of every thread of `pid`, from /proc (fields
/// 41 and 40 of each thread's stat, and its comm).
fn thread_policies(pid: u32) -> Vec<(u32, u32, u32, String)> {
    let mut threads = Vec::new();
    for entry in std::fs::read_dir(format!("/proc/{pid}/task")).unwrap() {
        let Ok(entry) = entry else { continue };
        let tid: u32 = entry.file_name().to_str().unwrap().parse().unwrap();
        // A thread may end between the listing and the read.
        let Ok(stat) = std::fs::read_to_string(format!("/proc/{pid}/task/{tid}/stat")) else {
            continue;
        };
        let fields: Vec<&str> = stat[stat.rfind(')').unwrap() + 2..].split(' ').collect();
        // Fields from the third on: rt_priority is field 40, policy field 41.
        let name = stat[stat.find('(').unwrap() + 1..stat.rfind(')').unwrap()].to_string();
        threads.push((
            tid,
            fields[38].parse().unwrap(),
            fields[37].parse().unwrap(),
            name,
        ));
    }
    threads
}

fn serve_fails(args: &[&str]) -> String {
    let output = wait_bounded(
        Command::new(binary("torqued"))
            .args([
                "--instance",
                &unique_instance("rt-refused"),
                "serve",
                "--model",
                "panda",
            ])
            .args(args)
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap(),
        Duration::from_secs(30),
    );
    let stderr = String::from_utf8_lossy(&output.stderr).into_owned();
    assert!(!output.status.success(), "{args:?} started: {stderr}");
    stderr
}

#[test]
fn out_of_range_priorities_are_refused() {
    for priority in ["0", "100", "-3", "high"] {
        let stderr = serve_fails(&[&format!("--realtime-priority={priority}")]);
        assert!(
            stderr.contains("--realtime-priority"),
            "{priority}: {stderr}"
        );
    }
}

#[test]
fn the_service_and_attacher_threads_run_under_fifo_or_the_server_says_why_not() {
    let args = [
        "--model",
        "panda",
        "--mode",
        "wait",
        "--workers",
        "2",
        "--realtime-priority",
        "10",
    ];
    if !may_use_fifo() {
        let stderr = serve_fails(&args[2..]);
        assert!(
            stderr.contains("cannot run the service thread under SCHED_FIFO at priority 10"),
            "{stderr}"
        );
        eprintln!("SCHED_FIFO not permitted here: checked the refusal instead");
        return;
    }
    let server = ServerProcess::start("realtime", &args);
    let threads = thread_policies(server.pid());
    let fifo: Vec<_> = threads
        .iter()
        .filter(|t| t.1 == libc::SCHED_FIFO as u32)
        .collect();
    // The service thread is the main thread (its id is the process id), the attacher one
    // below it; workers stay ordinary.
    assert_eq!(fifo.len(), 2, "{threads:?}");
    let service = fifo
        .iter()
        .find(|t| t.0 == server.pid())
        .expect("service thread");
    assert_eq!(service.2, 10, "{threads:?}");
    let attacher = fifo.iter().find(|t| t.0 != server.pid()).unwrap();
    assert!(attacher.3.starts_with("torqued-attach"), "{threads:?}");
    assert_eq!(attacher.2, 9, "{threads:?}");
    assert!(
        threads.iter().any(|t| t.1 == libc::SCHED_OTHER as u32),
        "{threads:?}"
    );
    let mut tau = [0.0; 7];
    server
        .client()
        .model("panda")
        .unwrap()
        .gravity(&[0.1; 7], &mut tau)
        .unwrap();
    assert!(tau.iter().any(|t| t.abs() > 1.0), "{tau:?}");
}
