//! `--realtime-priority P`: the service thread runs under SCHED_FIFO at P and answers, the
//! attacher thread at P − 1, the workers stay ordinary; out-of-range priorities are refused;
//! where this process may not use SCHED_FIFO, the server refuses to start and says why; under
//! SCHED_FIFO the workers, not the service thread, evaluate the large batches.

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

/// Every thread of `pid`: its id, the fields of its /proc stat from the third (state) on,
/// and its name. A thread that ends between the listing and the read is left out.
fn threads(pid: u32) -> Vec<(u32, Vec<String>, String)> {
    let mut threads = Vec::new();
    for entry in std::fs::read_dir(format!("/proc/{pid}/task")).unwrap() {
        let Ok(entry) = entry else { continue };
        let tid: u32 = entry.file_name().to_str().unwrap().parse().unwrap();
        let Ok(stat) = std::fs::read_to_string(format!("/proc/{pid}/task/{tid}/stat")) else {
            continue;
        };
        let fields = stat[stat.rfind(')').unwrap() + 2..]
            .split(' ')
            .map(str::to_string)
            .collect();
        let name = stat[stat.find('(').unwrap() + 1..stat.rfind(')').unwrap()].to_string();
        threads.push((tid, fields, name));
    }
    threads
}

/// CPU time (user + system, clock ticks: fields 14 and 15) of every thread of `pid`, with its
/// id and name.
fn thread_cpu_ticks(pid: u32) -> Vec<(u32, u64, String)> {
    threads(pid)
        .into_iter()
        .map(|(tid, fields, name)| {
            let ticks = fields[11].parse::<u64>().unwrap() + fields[12].parse::<u64>().unwrap();
            (tid, ticks, name)
        })
        .collect()
}

/// (thread id, policy, real-time priority, name) of every thread of `pid`, from /proc (fields
/// 41 and 40 of each thread's stat, and its comm).
fn thread_policies(pid: u32) -> Vec<(u32, u32, u32, String)> {
    threads(pid)
        .into_iter()
        .map(|(tid, fields, name)| {
            (
                tid,
                fields[38].parse().unwrap(),
                fields[37].parse().unwrap(),
                name,
            )
        })
        .collect()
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

/// Under SCHED_FIFO a service thread that evaluated a steady stream of large batches itself
/// would use its core beyond the kernel's real-time share and be stopped for the rest of
/// every second, every client waiting. Twelve clients (more than the pool's eight batch
/// slots, so that batches queue) send batches of 2000 for a while: every answer is right, and
/// the worker, not the service thread, did the computing.
#[test]
fn under_fifo_the_workers_evaluate_the_large_batches_and_every_answer_is_right() {
    if !may_use_fifo() {
        eprintln!("SCHED_FIFO not permitted here: the refusal is checked by the test above");
        let stderr = serve_fails(&["--workers", "2", "--realtime-priority", "10"]);
        assert!(stderr.contains("SCHED_FIFO"), "{stderr}");
        return;
    }
    let server = ServerProcess::start(
        "rt-batches",
        &[
            "--model",
            "panda",
            "--mode",
            "wait",
            "--workers",
            "2",
            "--realtime-priority",
            "10",
        ],
    );
    let before = thread_cpu_ticks(server.pid());
    let clients: Vec<_> = (0..12)
        .map(|k| {
            Command::new(binary("load_client"))
                .args(["--instance", &server.instance, "--model", "panda"])
                .args([
                    "--batch",
                    "2000",
                    "--batch-every",
                    "1",
                    "--duration-ms",
                    "1500",
                ])
                .args(["--seed", &k.to_string(), "--timeout-ms", "20000"])
                .stdout(Stdio::piped())
                .stderr(Stdio::piped())
                .spawn()
                .unwrap()
        })
        .collect();
    let mut batches = 0;
    for child in clients {
        let output = wait_bounded(child, Duration::from_secs(60));
        assert!(output.status.success(), "{output:?}");
        let summary: serde_json::Value = serde_json::from_slice(&output.stdout).unwrap();
        assert_eq!(summary["mismatches"], 0, "{summary}");
        assert_eq!(summary["errors"], serde_json::json!({}), "{summary}");
        assert_eq!(summary["ok"], summary["calls"], "{summary}");
        batches += summary["ok"].as_u64().unwrap();
    }
    assert!(batches >= 12, "{batches} batches answered");
    let after = thread_cpu_ticks(server.pid());
    let used = |name: &dyn Fn(u32, &str) -> bool| -> u64 {
        after
            .iter()
            .filter(|t| name(t.0, &t.2))
            .map(|t| {
                let earlier = before.iter().find(|b| b.0 == t.0).map_or(0, |b| b.1);
                t.1 - earlier
            })
            .sum()
    };
    let workers = used(&|_, name| name.starts_with("torqued-worker"));
    // The worker's CPU time is at least what the batches take to compute (the same kernels,
    // one thread, in this process), give or take; before, the service thread evaluated
    // batches below 2048 configurations itself and the worker never woke (0 ticks).
    let per_batch = cheapest_batch_seconds(2000);
    // SAFETY: sysconf takes no pointer and only reads a configuration value.
    let ticks_per_second = unsafe { libc::sysconf(libc::_SC_CLK_TCK) } as f64;
    let computing_ticks = batches as f64 * per_batch * ticks_per_second;
    assert!(
        workers as f64 >= 0.5 * computing_ticks,
        "{batches} batches: the worker used {workers} ticks, computing them takes \
         {computing_ticks:.1}"
    );
    eprintln!(
        "{batches} batches: worker {workers} ticks, computing them takes {computing_ticks:.1}"
    );
}

/// The least time, of a few tries, one thread takes to evaluate a Panda batch of `count`
/// inverse-dynamics configurations in this process.
fn cheapest_batch_seconds(count: usize) -> f64 {
    use torqued_dynamics::inputs::random_wire_batch;
    use torqued_dynamics::model::source::{load_model, LoadOptions};
    use torqued_dynamics::operation::Operation;
    use torqued_dynamics::pool::{KernelChoice, Pool};
    let model = std::sync::Arc::new(load_model("panda", LoadOptions::default()).unwrap());
    let dof = model.dof();
    let input = random_wire_batch(&model, Operation::InverseDynamics, count, 7);
    let mut output = vec![std::mem::MaybeUninit::new(0.0); count * dof];
    let mut pool = Pool::new(vec![model], 1, KernelChoice::Auto);
    (0..5)
        .map(|_| {
            let started = std::time::Instant::now();
            assert!(pool.evaluate(0, Operation::InverseDynamics, &input, &mut output));
            started.elapsed().as_secs_f64()
        })
        .fold(f64::INFINITY, f64::min)
}

/// `--mode spin` under SCHED_FIFO: refused, saying why, while the kernel throttles real-time
/// threads (a thread that never sleeps would be stopped for the rest of every period); served
/// where the throttling is off.
#[test]
fn spinning_under_fifo_is_refused_while_the_kernel_throttles() {
    let args = [
        "--mode",
        "spin",
        "--workers",
        "2",
        "--realtime-priority",
        "10",
    ];
    let runtime = std::fs::read_to_string("/proc/sys/kernel/sched_rt_runtime_us")
        .map(|text| text.trim().to_string())
        .unwrap_or_default();
    if runtime == "-1" {
        if !may_use_fifo() {
            let stderr = serve_fails(&args);
            assert!(stderr.contains("SCHED_FIFO"), "{stderr}");
            return;
        }
        eprintln!("real-time throttling is off here: checked that the server serves instead");
        let server = ServerProcess::start("rt-spin", &args);
        let mut tau = [0.0; 7];
        server
            .client()
            .model("panda")
            .unwrap()
            .gravity(&[0.1; 7], &mut tau)
            .unwrap();
        return;
    }
    // Refused before the thread's policy is even tried, with or without the permission.
    let stderr = serve_fails(&args);
    assert!(
        stderr.contains("--mode spin with --realtime-priority"),
        "{stderr}"
    );
    assert!(stderr.contains("--mode wait"), "{stderr}");
}
