//! Real-time scheduling of the service thread (`--realtime-priority P`): a control loop that
//! runs under SCHED_FIFO needs the thread that answers it not to wait behind ordinary
//! processes for a core. The attacher thread runs at P − 1 (ordinary for P = 1): below the
//! service thread, so that it never takes a core from it, but above ordinary processes, so that
//! none of them can preempt it in the middle of a memory-map change, on which a page fault of
//! the service thread would then wait (the process's memory-map lock).

use anyhow::bail;

/// Highest SCHED_FIFO priority Linux accepts.
pub const MAX_PRIORITY: u8 = 99;

/// Puts the calling thread (only it: threads it starts later inherit the policy, so the
/// server calls this after starting its workers) under SCHED_FIFO at `priority` (1–99).
pub fn make_current_thread_realtime(priority: u8) -> anyhow::Result<()> {
    make_thread_realtime("the service thread", priority)
}

/// The attacher's priority under a service thread at `priority`: one below, none for 1.
pub fn attacher_priority(priority: u8) -> Option<u8> {
    (priority > 1).then(|| priority - 1)
}

/// Puts the calling thread, described as `thread` in a refusal, under SCHED_FIFO at
/// `priority` (1–99).
pub fn make_thread_realtime(thread: &str, priority: u8) -> anyhow::Result<()> {
    if !(1..=MAX_PRIORITY).contains(&priority) {
        bail!("--realtime-priority {priority}: SCHED_FIFO priorities are 1 to {MAX_PRIORITY}");
    }
    let param = libc::sched_param {
        sched_priority: i32::from(priority),
    };
    // SAFETY: pthread_self() names the calling thread, which is alive for the call; `param` is
    // an initialised sched_param that outlives it, and the call only reads it.
    let rc = unsafe { libc::pthread_setschedparam(libc::pthread_self(), libc::SCHED_FIFO, &param) };
    if rc != 0 {
        let error = std::io::Error::from_raw_os_error(rc);
        bail!(
            "cannot run {thread} under SCHED_FIFO at priority {priority}: {error} \
             (it needs root, CAP_SYS_NICE, or a real-time priority limit `ulimit -r` of at \
             least {priority})"
        );
    }
    Ok(())
}

/// The kernel's real-time throttling: (runtime, period) in µs from
/// `/proc/sys/kernel/sched_rt_{runtime,period}_us`. Real-time threads of a core that run
/// longer than the runtime in a period are stopped for the rest of it; a runtime of -1 turns
/// it off. `None` where the files cannot be read.
pub fn throttling() -> Option<(i64, i64)> {
    let read = |name: &str| {
        std::fs::read_to_string(format!("/proc/sys/kernel/{name}"))
            .ok()
            .and_then(|text| text.trim().parse::<i64>().ok())
    };
    Some((read("sched_rt_runtime_us")?, read("sched_rt_period_us")?))
}

/// Refuses `--mode spin` with `--realtime-priority` while the kernel throttles real-time
/// threads: a SCHED_FIFO thread that never sleeps uses its core beyond the runtime and is
/// stopped for the rest of every period (50 ms of every second by default), every client
/// waiting that long.
pub fn check_spin_allowed(throttling: Option<(i64, i64)>) -> anyhow::Result<()> {
    match throttling {
        Some((-1, _)) => Ok(()),
        Some((runtime, period)) => bail!(
            "--mode spin with --realtime-priority: the kernel stops a real-time thread that \
             never sleeps for {} ms of every {} ms (sched_rt_runtime_us {runtime} of \
             sched_rt_period_us {period}), and every client would wait that long; use --mode \
             wait, or turn the throttling off on a machine with a core to spare \
             (`sysctl kernel.sched_rt_runtime_us=-1`)",
            (period - runtime) / 1000,
            period / 1000
        ),
        None => bail!(
            "--mode spin with --realtime-priority: cannot read the kernel's real-time \
             throttling (/proc/sys/kernel/sched_rt_runtime_us), which would stop a spinning \
             real-time thread for part of every period; use --mode wait"
        ),
    }
}

#[cfg(test)]
mod tests {
    use super::check_spin_allowed;

    #[test]
    fn spinning_under_fifo_is_refused_while_the_kernel_throttles() {
        let refused = check_spin_allowed(Some((950_000, 1_000_000)))
            .unwrap_err()
            .to_string();
        assert!(refused.contains("50 ms of every 1000 ms"), "{refused}");
        assert!(refused.contains("--mode wait"), "{refused}");
        assert!(check_spin_allowed(None).is_err());
        assert!(check_spin_allowed(Some((-1, 1_000_000))).is_ok());
    }
}
