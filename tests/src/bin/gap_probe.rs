//! What the machine itself takes from a thread: for `--seconds`, spins for 800 µs reading the
//! clock, then sleeps 200 µs (so that a SCHED_FIFO probe stays clear of the kernel's real-time
//! throttling), and reports the longest gaps between two consecutive clock reads inside the
//! spins. Run under `chrt -f` at a priority above everything else on a core (`taskset -c`), a
//! gap is time the core was not this thread's although no thread of the machine outranked it:
//! interrupts, or the hypervisor running something else on the core. Prints one JSON line.

use std::time::{Duration, Instant};

use clap::Parser;
use serde_json::json;

#[derive(Parser)]
#[command(about = "Longest gaps a spinning thread sees between clock reads (JSON)")]
struct Args {
    /// How long to probe, in seconds.
    #[arg(long, default_value_t = 4.0)]
    seconds: f64,
}

fn main() {
    let args = Args::parse();
    let spin = Duration::from_micros(800);
    let pause = Duration::from_micros(200);
    let end = Instant::now() + Duration::from_secs_f64(args.seconds);
    let mut longest = [Duration::ZERO; 5];
    let mut over_200_us = 0u64;
    while Instant::now() < end {
        let start = Instant::now();
        let mut last = start;
        loop {
            let now = Instant::now();
            let gap = now - last;
            last = now;
            if now - start > spin {
                break;
            }
            if gap > Duration::from_micros(200) {
                over_200_us += 1;
            }
            if let Some(k) = longest.iter().position(|&g| gap > g) {
                longest[k..].rotate_right(1);
                longest[k] = gap;
            }
        }
        std::thread::sleep(pause);
    }
    let longest_ms: Vec<f64> = longest.iter().map(|g| g.as_secs_f64() * 1e3).collect();
    println!(
        "{}",
        json!({"seconds": args.seconds, "gaps_over_200us": over_200_us, "longest_ms": longest_ms})
    );
}
