//! A zero-copy batch: 4096 configurations written in place into the request loaned in shared
//! memory, inverse dynamics computed by the server, and the torques read in place from the
//! response; no buffer of the client's own, no copy either way.
//!
//! ```sh
//! torqued &                                  # a server with the built-in models
//! cargo run --profile ci -p torqued-client --example zero_copy_batch -- --instance torqued
//! ```
//!
//! Options: `--instance NAME` (default `$TORQUED_INSTANCE`, else `torqued`), `--model NAME`
//! (default `panda`), `--count N` configurations per batch (default 4096), `--batches N`
//! (default 20).

use std::time::{Duration, Instant};

use torqued_client::{Client, Operation};

fn main() -> std::process::ExitCode {
    match run() {
        Ok(()) => std::process::ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("zero_copy_batch: {e}");
            std::process::ExitCode::FAILURE
        }
    }
}

fn run() -> Result<(), Box<dyn std::error::Error>> {
    let args = Args::parse()?;
    let client = Client::connect(&args.instance)?;
    let robot = client.model(&args.model)?;
    let dof = robot.dof();
    // The server's limit on a batch (`torqued serve --max-batch`).
    let count = args.count.min(client.catalog().max_batch);

    let start = Instant::now();
    let mut compute = Duration::ZERO;
    let mut first_row = Vec::new();
    for _ in 0..args.batches {
        // Loan a request for `count` configurations of inverse dynamics: each one is
        // `[q | q̇ | q̈]`, 3·dof values, configuration-major.
        let mut request = robot.batch(Operation::InverseDynamics, count)?;
        let stride = request.stride();
        // Write every configuration in place, straight into shared memory (`values_mut`
        // first sets the loan to 0.0, so that it never shows bytes of an earlier request).
        let values = request.values_mut();
        for (k, config) in values.chunks_exact_mut(stride).enumerate() {
            let (q, rest) = config.split_at_mut(dof);
            let (qd, qdd) = rest.split_at_mut(dof);
            for j in 0..dof {
                let phase = (k * dof + j) as f64 * 1e-3;
                q[j] = phase.sin(); // rad
                qd[j] = 0.5 * phase.cos(); // rad/s
                qdd[j] = 0.1; // rad/s²
            }
        }
        // Send it and wait for the answer, which is read where the server wrote it.
        let response = request.send()?;
        compute += response.compute_time();
        // τ of configuration 0 (N·m): a slice into the response's shared memory.
        let tau0: &[f64] = response.tau(0);
        if first_row.is_empty() {
            // Copied out only to print it after the loop.
            first_row.extend_from_slice(tau0);
        }
    }
    let elapsed = start.elapsed().as_secs_f64();

    let configurations = (count * args.batches) as f64;
    println!(
        "{} batches of {count} {} configurations",
        args.batches,
        robot.name()
    );
    println!("tau[0] = {first_row:.4?} N·m");
    println!(
        "throughput {:.0} configurations/s ({:.1} µs per batch round trip, {:.1} µs of it \
         computing on the server)",
        configurations / elapsed,
        elapsed * 1e6 / args.batches as f64,
        compute.as_secs_f64() * 1e6 / args.batches as f64
    );
    Ok(())
}

/// The command line, parsed with std only.
struct Args {
    instance: String,
    model: String,
    count: usize,
    batches: usize,
}

impl Args {
    fn parse() -> Result<Args, String> {
        let mut args = Args {
            instance: std::env::var("TORQUED_INSTANCE").unwrap_or_else(|_| "torqued".into()),
            model: "panda".into(),
            count: 4096,
            batches: 20,
        };
        let mut argv = std::env::args().skip(1);
        while let Some(flag) = argv.next() {
            let mut value = || argv.next().ok_or(format!("{flag} needs a value"));
            let number = |v: String| {
                v.parse::<usize>()
                    .ok()
                    .filter(|&n| n > 0)
                    .ok_or(format!("{flag} takes a positive whole number"))
            };
            match flag.as_str() {
                "--instance" => args.instance = value()?,
                "--model" => args.model = value()?,
                "--count" => args.count = number(value()?)?,
                "--batches" => args.batches = number(value()?)?,
                _ => {
                    return Err(format!(
                        "unknown argument {flag}; usage: zero_copy_batch [--instance NAME] \
                         [--model NAME] [--count N] [--batches N]"
                    ))
                }
            }
        }
        Ok(args)
    }
}
