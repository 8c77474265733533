//! Real-time scheduling of the service thread (`--realtime-priority`): a control loop that
//! runs under SCHED_FIFO needs the thread that answers it not to wait behind ordinary
//! processes for a core.

use anyhow::bail;

/// Highest SCHED_FIFO priority Linux accepts.
pub const MAX_PRIORITY: u8 = 99;

/// Puts the calling thread (only it: threads it starts later inherit the policy, so the
/// server calls this after starting its workers) under SCHED_FIFO at `priority` (1–99).
pub fn make_current_thread_realtime(priority: u8) -> anyhow::Result<()> {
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
            "cannot run the service thread under SCHED_FIFO at priority {priority}: {error} \
             (it needs root, CAP_SYS_NICE, or a real-time priority limit `ulimit -r` of at \
             least {priority})"
        );
    }
    Ok(())
}
