//! A 1 kHz control loop with gravity compensation: every millisecond, read the joint positions,
//! ask the server for τ = g(q) and command it, then report how the deadlines were kept.
//!
//! ```sh
//! torqued &                                  # a server with the built-in models
//! cargo run --profile ci -p torqued-client --example gravity_loop -- --instance torqued --seconds 2
//! ```
//!
//! Options: `--instance NAME` (default `$TORQUED_INSTANCE`, else `torqued`), `--model NAME`
//! (default `panda`), `--seconds S` (default 2).

use std::time::{Duration, Instant};

use torqued_client::Client;

/// The control period: 1 kHz.
const PERIOD: Duration = Duration::from_millis(1);

fn main() -> std::process::ExitCode {
    match run() {
        Ok(()) => std::process::ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("gravity_loop: {e}");
            std::process::ExitCode::FAILURE
        }
    }
}

fn run() -> Result<(), Box<dyn std::error::Error>> {
    let args = Args::parse()?;

    // One client and one model handle, opened once before the loop (opening warms the
    // connection up). Both are single-threaded: open them on the control thread. A real-time
    // loop on a core of its own would wait busily: `Client::connect_with(instance,
    // ClientOptions { polling: Polling::Busy, ..Default::default() })`.
    let client = Client::connect(&args.instance)?;
    let robot = client.model(&args.model)?;
    let dof = robot.dof();

    // Every buffer is allocated before the loop: the loop itself allocates nothing.
    let mut q = vec![0.0; dof];
    let mut tau = vec![0.0; dof];
    let rounds = (args.seconds * 1000.0).ceil() as usize;
    let mut round_trips = Vec::with_capacity(rounds); // ns, one per round
    let mut missed = 0usize;

    let start = Instant::now();
    let mut tick = start;
    for round in 0..rounds {
        // 1. Read the robot's state. Here: a slow sine around the zero configuration (rad).
        let t = (tick - start).as_secs_f64();
        for (j, q_j) in q.iter_mut().enumerate() {
            *q_j = 0.3 * (2.0 * std::f64::consts::PI * 0.5 * t + j as f64).sin();
        }

        // 2. Gravity compensation: τ = g(q) in N·m (N for prismatic joints), dof order.
        let sent = Instant::now();
        robot.gravity(&q, &mut tau)?;
        let answered = Instant::now();
        round_trips.push((answered - sent).as_nanos() as u64);

        // 3. Command τ to the robot's drives here (this example only computes it).

        // A deadline is missed when the answer comes after the end of this round's period.
        let deadline = tick + PERIOD;
        if answered > deadline {
            missed += 1;
        }

        // 4. Wait for the next tick: sleep most of the way, then spin for the last 100 µs
        // (a sleep alone can overshoot by more than that). A loop that fell behind skips the
        // ticks it missed rather than running a burst of rounds to catch up.
        tick = deadline;
        let now = Instant::now();
        if now > tick {
            let behind = (now - tick).as_nanos() / PERIOD.as_nanos();
            tick += PERIOD * (behind as u32 + 1);
        }
        if round + 1 < rounds {
            if let Some(rest) = tick.checked_duration_since(Instant::now()) {
                if rest > Duration::from_micros(100) {
                    std::thread::sleep(rest - Duration::from_micros(100));
                }
            }
            while Instant::now() < tick {
                std::hint::spin_loop();
            }
        }
    }
    let elapsed = start.elapsed();

    // Deadline statistics: round-trip percentiles in µs.
    round_trips.sort_unstable();
    let percentile = |p: f64| {
        let k = ((round_trips.len() as f64 - 1.0) * p).round() as usize;
        round_trips[k] as f64 / 1000.0
    };
    println!(
        "{} at {:.0} Hz for {:.2} s: last τ = {:.3?} N·m",
        robot.name(),
        1.0 / PERIOD.as_secs_f64(),
        elapsed.as_secs_f64(),
        tau
    );
    println!(
        "rounds {}, round trip p50 {:.1} µs, p99 {:.1} µs, max {:.1} µs, missed deadlines {} \
         (period {} µs)",
        round_trips.len(),
        percentile(0.50),
        percentile(0.99),
        percentile(1.0),
        missed,
        PERIOD.as_micros()
    );
    Ok(())
}

/// The command line, parsed with std only.
struct Args {
    instance: String,
    model: String,
    seconds: f64,
}

impl Args {
    fn parse() -> Result<Args, String> {
        let mut args = Args {
            instance: std::env::var("TORQUED_INSTANCE").unwrap_or_else(|_| "torqued".into()),
            model: "panda".into(),
            seconds: 2.0,
        };
        let mut argv = std::env::args().skip(1);
        while let Some(flag) = argv.next() {
            let mut value = || argv.next().ok_or(format!("{flag} needs a value"));
            match flag.as_str() {
                "--instance" => args.instance = value()?,
                "--model" => args.model = value()?,
                "--seconds" => {
                    args.seconds = value()?.parse().map_err(|e| format!("--seconds: {e}"))?;
                    if !(args.seconds > 0.0 && args.seconds.is_finite()) {
                        return Err("--seconds must be positive".into());
                    }
                }
                _ => {
                    return Err(format!(
                        "unknown argument {flag}; usage: gravity_loop [--instance NAME] \
                         [--model NAME] [--seconds S]"
                    ))
                }
            }
        }
        Ok(args)
    }
}
