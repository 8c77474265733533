//! A client process for the fault and soak tests: calls the server for a while, checks every
//! answer against the in-process engine, and prints one JSON summary line on stdout.
//!
//! Each round it sends, on the next of its models in turn, one single-configuration inverse
//! dynamics request, and every `--batch-every`-th round a batch of `--batch` configurations
//! instead; `--period-us` paces the rounds (a control loop), 0 runs them back to back. Inputs
//! are pseudo-random per round, so a stale or misrouted answer does not match.
//!
//! Summary keys: `calls`, `ok`, `mismatches` (answers that differ from the engine by more than
//! 1e-9 relative), `errors` (message → count), `ok_after_error` (ok answers after the first
//! error), `max_us`, `p50_us`, `p99_us` (round trips of single requests), `configs` (checked).

use std::collections::BTreeMap;
use std::time::{Duration, Instant};

use clap::Parser;
use torqued_client::{Client, ClientOptions, ModelHandle, Operation, Polling};
use torqued_dynamics::algorithm::batch::evaluate_scalar;
use torqued_dynamics::algorithm::data::Data;
use torqued_dynamics::inputs::random_wire_batch;
use torqued_dynamics::model::source::{load_model, LoadOptions};
use torqued_dynamics::model::Model;
use torqued_dynamics::operation::Operation as EngineOperation;

/// Calls a torqued server for a while and checks every answer.
#[derive(Parser, Debug)]
struct Args {
    /// Instance to connect to.
    #[arg(long)]
    instance: String,
    /// Built-in model to call (repeat for several, used in turn).
    #[arg(long = "model", required = true)]
    models: Vec<String>,
    /// Time between the starts of two rounds, in microseconds (0: back to back).
    #[arg(long, default_value_t = 0)]
    period_us: u64,
    /// How long to run, in milliseconds.
    #[arg(long, default_value_t = 1000)]
    duration_ms: u64,
    /// Configurations of a batch round.
    #[arg(long, default_value_t = 0)]
    batch: usize,
    /// Every how many rounds a batch is sent instead of a single request (0: never).
    #[arg(long, default_value_t = 0)]
    batch_every: u64,
    /// Seed of the inputs.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Timeout of one call, in milliseconds.
    #[arg(long, default_value_t = 5000)]
    timeout_ms: u64,
    /// How the client waits for an answer: spin (then yield, then sleep: the library's
    /// default), sleep, or busy (spin until the answer; for a control loop under SCHED_FIFO).
    #[arg(long, value_enum, default_value_t = WaitArg::Spin)]
    polling: WaitArg,
}

#[derive(Clone, Copy, Debug, clap::ValueEnum)]
enum WaitArg {
    Spin,
    Sleep,
    Busy,
}

impl From<WaitArg> for Polling {
    fn from(arg: WaitArg) -> Self {
        match arg {
            WaitArg::Spin => Polling::Spin,
            WaitArg::Sleep => Polling::Sleep,
            WaitArg::Busy => Polling::Busy,
        }
    }
}

struct Target {
    handle: ModelHandle,
    model: Model,
    data: Data,
}

#[derive(Default)]
struct Summary {
    calls: u64,
    ok: u64,
    mismatches: u64,
    configs: u64,
    errors: BTreeMap<String, u64>,
    ok_after_error: u64,
    round_trips_ns: Vec<u64>,
}

fn main() {
    let args = Args::parse();
    let options = ClientOptions {
        timeout: Duration::from_millis(args.timeout_ms),
        polling: args.polling.into(),
        // A restarted server is waited for as long as an answer is.
        reattach_timeout: Duration::from_millis(args.timeout_ms),
        ..ClientOptions::default()
    };
    let client = Client::connect_with(&args.instance, options).expect("connect");
    let mut targets: Vec<Target> = args
        .models
        .iter()
        .map(|name| {
            let model = load_model(name, LoadOptions::default()).expect("built-in model");
            Target {
                handle: client.model(name).expect("model handle"),
                data: Data::new(&model),
                model,
            }
        })
        .collect();
    // Every handle is attached: a test that waits for this process's handles reads it.
    eprintln!("attached");
    let mut summary = Summary::default();
    let start = Instant::now();
    let end = start + Duration::from_millis(args.duration_ms);
    let mut round = 0u64;
    while Instant::now() < end {
        let target = &mut targets[(round as usize) % args.models.len()];
        let batch = args.batch_every > 0 && round % args.batch_every == args.batch_every - 1;
        let count = if batch { args.batch.max(1) } else { 1 };
        let seed = args.seed.wrapping_mul(1_000_003).wrapping_add(round);
        let result = call(target, count, seed);
        summary.calls += 1;
        match result {
            Ok((round_trip, matches)) => {
                summary.ok += 1;
                summary.configs += count as u64;
                if !matches {
                    summary.mismatches += 1;
                }
                if !summary.errors.is_empty() {
                    summary.ok_after_error += 1;
                }
                if count == 1 {
                    summary.round_trips_ns.push(round_trip.as_nanos() as u64);
                }
            }
            Err(message) => *summary.errors.entry(message).or_default() += 1,
        }
        round += 1;
        if args.period_us > 0 {
            let next = start + Duration::from_micros(args.period_us * round);
            let now = Instant::now();
            if next > now {
                std::thread::sleep(next - now);
            }
        }
    }
    print_summary(summary);
}

/// One request of `count` configurations; its round trip and whether it matched the engine.
fn call(target: &mut Target, count: usize, seed: u64) -> Result<(Duration, bool), String> {
    let dof = target.model.dof();
    let input = random_wire_batch(&target.model, EngineOperation::InverseDynamics, count, seed);
    let mut want = vec![0.0; count * dof];
    evaluate_scalar(
        &target.model,
        &mut target.data,
        EngineOperation::InverseDynamics,
        &input,
        &mut want,
    );
    let started = Instant::now();
    let got: Vec<f64> = if count == 1 {
        let mut tau = vec![0.0; dof];
        target
            .handle
            .inverse_dynamics(
                &input[..dof],
                &input[dof..2 * dof],
                &input[2 * dof..],
                &mut tau,
            )
            .map_err(|e| e.to_string())?;
        tau
    } else {
        let mut request = target
            .handle
            .batch(Operation::InverseDynamics, count)
            .map_err(|e| e.to_string())?;
        request.write_all(&input).map_err(|e| e.to_string())?;
        let response = request.send().map_err(|e| e.to_string())?;
        response.as_slice().to_vec()
    };
    let round_trip = started.elapsed();
    let matches = got.len() == want.len()
        && got
            .iter()
            .zip(&want)
            .all(|(g, w)| (g - w).abs() <= 1e-9 * w.abs().max(1.0));
    Ok((round_trip, matches))
}

fn print_summary(mut summary: Summary) {
    summary.round_trips_ns.sort_unstable();
    let quantile = |p: f64| -> f64 {
        let samples = &summary.round_trips_ns;
        if samples.is_empty() {
            return 0.0;
        }
        let index = ((samples.len() - 1) as f64 * p).round() as usize;
        samples[index] as f64 / 1000.0
    };
    let line = serde_json::json!({
        "calls": summary.calls,
        "ok": summary.ok,
        "mismatches": summary.mismatches,
        "configs": summary.configs,
        "errors": summary.errors,
        "ok_after_error": summary.ok_after_error,
        "max_us": quantile(1.0),
        "p50_us": quantile(0.5),
        "p99_us": quantile(0.99),
    });
    println!("{line}");
}
