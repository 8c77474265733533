//! `torquectl bench latency`: one configuration per request, back to back or on a fixed
//! schedule, against the transport floor (echo), a Unix-socket peer doing the same computation,
//! and the kernel called in this process — all in the same run with the same payloads.

use std::path::PathBuf;
use std::time::{Duration, Instant};

use clap::Args;
use indicatif::{ProgressBar, ProgressStyle};
use serde::Serialize;
use serde_json::json;
use torqued_client::{Client, ClientOptions, ModelHandle, Polling};
use torqued_dynamics::algorithm::rnea::rnea_unchecked;
use torqued_dynamics::Operation;
use torqued_dynamics::{forward_dynamics, gravity, mass_matrix, nonlinear_effects, Data};

use super::local_model::{local_model, served_inputs};
use super::machine::Machine;
use super::stats::{latency_stats, LatencyStats};
use super::uds::UdsPeer;

/// Distinct configurations cycled through.
const PAYLOADS: usize = 1024;

#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum ClientMode {
    /// Busy-poll for the response (for 200 µs, then yield, then sleep between polls).
    Spin,
    /// Sleep between polls.
    Wait,
    /// Busy-poll until the response, never yielding nor sleeping (for a loop under
    /// SCHED_FIFO on a core it may keep).
    Busy,
}

#[derive(Debug, Args)]
pub struct LatencyArgs {
    /// A model the server serves, by name.
    #[arg(long, value_name = "NAME", default_value = "panda")]
    pub model: String,
    /// What each request computes (the echo baseline and the Unix-socket peer stay inverse
    /// dynamics' size and computation; the socket peer runs only for `rnea`).
    #[arg(long, value_enum, default_value = "rnea")]
    pub op: crate::cli::OpArg,
    /// Timed requests per measurement.
    #[arg(long, default_value_t = 100_000)]
    pub n: usize,
    /// Untimed requests before each measurement.
    #[arg(long, default_value_t = 2_000)]
    pub warmup: usize,
    /// How this client waits for answers (the server's own mode is reported as server_mode).
    #[arg(long, value_enum, default_value = "spin")]
    pub mode: ClientMode,
    /// Issue requests on a fixed schedule of HZ per second instead of back to back, and report
    /// deadline misses (an answer later than the next tick) and start jitter.
    #[arg(long, value_name = "HZ")]
    pub rate: Option<f64>,
    /// Write the latency distributions as an SVG plot (CDF, log time axis).
    #[arg(long, value_name = "FILE")]
    pub plot: Option<PathBuf>,
    /// Leave out the Unix-socket baseline.
    #[arg(long)]
    pub no_uds: bool,
    /// The served model's file, for the in-process and Unix-socket baselines of a model that
    /// is not a built-in (without it they are left out for such a model).
    #[arg(long, value_name = "PATH")]
    pub model_file: Option<String>,
    /// Print the figures as JSON instead of a table.
    #[arg(long)]
    pub json: bool,
}

#[derive(Debug, Serialize)]
struct Schedule {
    rate_hz: f64,
    deadline_misses: usize,
    miss_ratio: f64,
    jitter_p50_us: f64,
    jitter_p99_us: f64,
    jitter_max_us: f64,
}

struct Measured {
    latencies_ns: Vec<u64>,
    schedule: Option<Schedule>,
}

fn progress(label: &str, total: usize) -> ProgressBar {
    let bar = ProgressBar::new(total as u64);
    bar.set_style(
        ProgressStyle::with_template("{prefix:>12} [{bar:40}] {pos}/{len} {per_sec} eta {eta}")
            .expect("template")
            .progress_chars("=> "),
    );
    bar.set_prefix(label.to_string());
    bar
}

/// Runs `call` `warmup + n` times (on the schedule if any) and times the last n.
fn measure(
    label: &str,
    n: usize,
    warmup: usize,
    rate: Option<f64>,
    mut call: impl FnMut(usize) -> anyhow::Result<()>,
) -> anyhow::Result<Measured> {
    for i in 0..warmup {
        call(i)?;
    }
    let bar = progress(label, n);
    let mut latencies_ns = Vec::with_capacity(n);
    let mut jitter_ns = Vec::new();
    let mut misses = 0;
    let period = rate.map(|hz| Duration::from_secs_f64(1.0 / hz));
    let start = Instant::now();
    for i in 0..n {
        let t0 = match period {
            Some(period) => {
                let due = start + period * i as u32;
                while Instant::now() < due {
                    std::hint::spin_loop();
                }
                let t0 = Instant::now();
                jitter_ns.push((t0 - due).as_nanos() as u64);
                t0
            }
            None => Instant::now(),
        };
        call(warmup + i)?;
        let elapsed = t0.elapsed();
        if let Some(period) = period {
            if elapsed > period {
                misses += 1;
            }
        }
        latencies_ns.push(elapsed.as_nanos() as u64);
        if i % 1024 == 0 {
            bar.set_position(i as u64);
        }
    }
    bar.finish_and_clear();
    let schedule = rate.map(|rate_hz| {
        let j = latency_stats(&mut jitter_ns);
        Schedule {
            rate_hz,
            deadline_misses: misses,
            miss_ratio: misses as f64 / n as f64,
            jitter_p50_us: j.p50_us,
            jitter_p99_us: j.p99_us,
            jitter_max_us: j.max_us,
        }
    });
    Ok(Measured {
        latencies_ns,
        schedule,
    })
}

pub fn run(instance: &str, options: ClientOptions, args: &LatencyArgs) -> anyhow::Result<()> {
    anyhow::ensure!(args.n >= 1, "--n must be at least 1");
    if let Some(rate) = args.rate {
        anyhow::ensure!(rate > 0.0 && rate.is_finite(), "--rate must be positive");
    }
    let options = ClientOptions {
        polling: match args.mode {
            ClientMode::Spin => Polling::Spin,
            ClientMode::Wait => Polling::Sleep,
            ClientMode::Busy => Polling::Busy,
        },
        ..options
    };
    let client = Client::connect_with(instance, options)?;
    let handle: ModelHandle = client.model(&args.model)?;
    let (n, nq) = (handle.dof(), handle.nq());
    // The same model in this process, for the socket peer and the in-process kernel.
    let local = local_model(&handle, args.model_file.as_deref())?;
    let op = Operation::from(args.op);
    let inputs = served_inputs(&handle, Operation::InverseDynamics, PAYLOADS, 42);
    let stride = nq + 2 * n;
    let config = |i: usize| &inputs[(i % PAYLOADS) * stride..][..stride];
    let mut tau = vec![0.0; n];
    // The operation's result (dof² values for M) and, in process, its workspaces.
    let mut result = vec![0.0; op.output_stride(n)];
    let mut mass = nalgebra::DMatrix::zeros(n, n);

    let echo = measure("echo", args.n, args.warmup, args.rate, |i| {
        let c = config(i);
        Ok(handle.echo(&c[..nq], &mut tau)?)
    })?;
    // Forward dynamics reads the third field as τ.
    let torqued = measure("torqued", args.n, args.warmup, args.rate, |i| {
        let (q, qd, third) = {
            let c = config(i);
            (&c[..nq], &c[nq..nq + n], &c[nq + n..])
        };
        match op {
            Operation::InverseDynamics => handle.inverse_dynamics(q, qd, third, &mut result)?,
            Operation::Gravity => handle.gravity(q, &mut result)?,
            Operation::MassMatrix => handle.mass_matrix(q, &mut result)?,
            Operation::NonlinearEffects => handle.nonlinear_effects(q, qd, &mut result)?,
            Operation::ForwardDynamics => handle.forward_dynamics(q, qd, third, &mut result)?,
        }
        Ok(())
    })?;
    let uds = match &local {
        // (The socket peer loads the model welded: fixed-base models only.)
        Some(local) if !args.no_uds && op == Operation::InverseDynamics && nq == n => {
            let mut peer = UdsPeer::start(&local.spec, n)?;
            Some(measure("uds", args.n, args.warmup, args.rate, |i| {
                peer.round_trip(config(i), &mut tau)
            })?)
        }
        _ => None,
    };
    let in_process = match &local {
        Some(local) => {
            let mut data = Data::new(&local.model);
            Some(measure("in-process", args.n, args.warmup, None, |i| {
                let c = config(i);
                let (q, qd, third) = (&c[..nq], &c[nq..nq + n], &c[nq + n..]);
                let model = &local.model;
                match op {
                    Operation::InverseDynamics => {
                        rnea_unchecked(model, &mut data, q, qd, third, &mut result)
                    }
                    Operation::Gravity => gravity(model, &mut data, q, &mut result)?,
                    Operation::MassMatrix => mass_matrix(model, &mut data, q, &mut mass)?,
                    Operation::NonlinearEffects => {
                        nonlinear_effects(model, &mut data, q, qd, &mut result)?
                    }
                    Operation::ForwardDynamics => {
                        forward_dynamics(model, &mut data, q, qd, third, &mut result)?
                    }
                }
                std::hint::black_box((&result, &mass));
                Ok(())
            })?)
        }
        None => None,
    };

    let mut echo_ns = echo.latencies_ns;
    let mut torqued_ns = torqued.latencies_ns;
    let mut in_process_ns = in_process.map(|m| m.latencies_ns).unwrap_or_default();
    let echo_stats = latency_stats(&mut echo_ns);
    let torqued_stats = latency_stats(&mut torqued_ns);
    let in_process_stats = (!in_process_ns.is_empty()).then(|| latency_stats(&mut in_process_ns));
    let (uds_stats, uds_schedule, mut uds_ns) = match uds {
        Some(m) => {
            let mut ns = m.latencies_ns;
            (Some(latency_stats(&mut ns)), m.schedule, ns)
        }
        None => (None, None, Vec::new()),
    };

    if let Some(path) = &args.plot {
        let to_us = |v: &[u64]| v.iter().map(|&x| x as f64 / 1000.0).collect::<Vec<f64>>();
        let (t, e, p, u) = (
            to_us(&torqued_ns),
            to_us(&echo_ns),
            to_us(&in_process_ns),
            to_us(&uds_ns),
        );
        let mut series: Vec<(&str, &[f64])> = vec![("torqued rnea", &t), ("echo (transport)", &e)];
        if !u.is_empty() {
            series.push(("unix socket + rnea", &u));
        }
        if !p.is_empty() {
            series.push(("in-process kernel", &p));
        }
        let title = format!(
            "{} single-configuration latency, {} requests each",
            args.model, args.n
        );
        super::plot::latency_cdf(path, &title, &series)?;
        uds_ns.clear();
    }

    let server_mode = client.catalog().mode.clone();
    let report = json!({
        "model": args.model,
        "op": op.name(),
        "dof": n,
        "n": args.n,
        "warmup": args.warmup,
        "mode": match args.mode { ClientMode::Spin => "spin", ClientMode::Wait => "wait", ClientMode::Busy => "busy" },
        "server_mode": server_mode,
        "torqued": torqued_stats,
        "echo": echo_stats,
        "uds": uds_stats,
        "in_process": in_process_stats,
        "ratios": {
            "torqued_p50_over_echo_p50": torqued_stats.p50_us / echo_stats.p50_us,
            "uds_p50_over_torqued_p50": uds_stats.as_ref().map(|u| u.p50_us / torqued_stats.p50_us),
        },
        "schedule": {
            "echo": echo.schedule,
            "torqued": torqued.schedule,
            "uds": uds_schedule,
        },
        "machine": Machine::detect(),
    });
    if args.json {
        crate::out!("{}", serde_json::to_string_pretty(&report)?);
    } else {
        print_table(
            &args.model,
            &server_mode,
            &[
                ("torqued", Some(&torqued_stats)),
                ("echo", Some(&echo_stats)),
                ("uds", uds_stats.as_ref()),
                ("in-process", in_process_stats.as_ref()),
            ],
        );
        crate::out!(
            "torqued p50 / echo p50 = {:.2}",
            torqued_stats.p50_us / echo_stats.p50_us
        );
        if let Some(s) = &torqued.schedule {
            crate::out!(
                "schedule {:.0} Hz: {} deadline misses ({:.4}%), start jitter p99 {:.2} µs, max {:.2} µs",
                s.rate_hz,
                s.deadline_misses,
                100.0 * s.miss_ratio,
                s.jitter_p99_us,
                s.jitter_max_us
            );
        }
        if let Some(path) = &args.plot {
            crate::out!("plot written to {}", path.display());
        }
    }
    Ok(())
}

fn print_table(model: &str, server_mode: &str, rows: &[(&str, Option<&LatencyStats>)]) {
    crate::out!("{model}, one configuration per request (server in {server_mode} mode), µs:");
    crate::out!(
        "{:<12} {:>9} {:>9} {:>9} {:>9} {:>9} {:>9}",
        "",
        "p50",
        "p90",
        "p99",
        "p99.9",
        "max",
        "samples"
    );
    for (name, stats) in rows {
        if let Some(s) = stats {
            crate::out!(
                "{:<12} {:>9.3} {:>9.3} {:>9.3} {:>9.3} {:>9.1} {:>9}",
                name,
                s.p50_us,
                s.p90_us,
                s.p99_us,
                s.p999_us,
                s.max_us,
                s.samples
            );
        }
    }
}
