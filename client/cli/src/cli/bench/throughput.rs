//! `torquectl bench throughput` and `torquectl bench sweep`: batches kept in flight against the
//! server, with the in-process batch engine on as many threads as the server has workers as the
//! same-run baseline.

use std::collections::VecDeque;
use std::path::PathBuf;
use std::sync::Arc;
use std::time::{Duration, Instant};

use clap::Args;
use indicatif::ProgressBar;
use serde::Serialize;
use torqued_client::{Client, ClientOptions, ModelHandle};
use torqued_dynamics::Operation;

use crate::cli::{wire_operation, OpArg};
use torqued_dynamics::Model;
use torqued_dynamics::{BatchEngine, KernelChoice};

use super::local_model::{local_model, served_inputs};
use super::machine::Machine;

#[derive(Debug, Args)]
pub struct ThroughputArgs {
    /// A model the server serves, by name.
    #[arg(long, value_name = "NAME", default_value = "panda")]
    pub model: String,
    /// Configurations per request.
    #[arg(long, default_value_t = 4096)]
    pub batch: usize,
    /// Requests kept in flight (at most 16).
    #[arg(long, default_value_t = 2)]
    pub in_flight: usize,
    /// Measuring time (after a warm-up of a quarter of it).
    #[arg(long, default_value_t = 3.0)]
    pub seconds: f64,
    /// What to compute: rnea (inverse dynamics) or gravity.
    #[arg(long, value_enum, default_value = "rnea")]
    pub op: OpArg,
    /// Skip the in-process baseline.
    #[arg(long)]
    pub no_baseline: bool,
    /// The served model's file, for the in-process baseline of a model that is not a
    /// built-in (without it the baseline is left out for such a model).
    #[arg(long, value_name = "PATH")]
    pub model_file: Option<String>,
    /// Print the figures as JSON instead of a table.
    #[arg(long)]
    pub json: bool,
}

#[derive(Debug, Args)]
pub struct SweepArgs {
    /// Comma-separated models.
    #[arg(long, value_delimiter = ',', default_value = "panda")]
    pub models: Vec<String>,
    /// Comma-separated batch sizes.
    #[arg(long, value_delimiter = ',', default_value = "1,16,256,4096,65536")]
    pub batches: Vec<usize>,
    /// Comma-separated in-flight counts.
    #[arg(long, value_delimiter = ',', default_value = "1,4")]
    pub in_flight: Vec<usize>,
    /// Seconds per point.
    #[arg(long, default_value_t = 1.0)]
    pub seconds: f64,
    /// What to compute: rnea (inverse dynamics) or gravity.
    #[arg(long, value_enum, default_value = "rnea")]
    pub op: OpArg,
    /// Write throughput against batch size as an SVG plot.
    #[arg(long, value_name = "FILE")]
    pub plot: Option<PathBuf>,
    /// Print the figures as JSON instead of a table.
    #[arg(long)]
    pub json: bool,
}

#[derive(Debug, Clone, Serialize)]
pub struct Point {
    pub model: String,
    pub op: String,
    pub dof: usize,
    pub batch: usize,
    pub in_flight: usize,
    pub requests: usize,
    pub configs_per_s: f64,
    pub ns_per_config: f64,
    /// Request plus response payload bytes moved per second.
    pub bytes_per_s: f64,
    pub server_compute_fraction: f64,
}

/// Keeps `in_flight` batches going for `seconds` (after a quarter as warm-up).
pub fn measure_server(
    handle: &ModelHandle,
    op: Operation,
    echo: bool,
    batch: usize,
    in_flight: usize,
    seconds: f64,
    inputs: &[f64],
    bar: Option<&ProgressBar>,
) -> anyhow::Result<Point> {
    anyhow::ensure!((1..=16).contains(&in_flight), "--in-flight must be 1..16");
    let n = handle.dof();
    let stride = op.input_stride(handle.nq(), n);
    anyhow::ensure!(
        inputs.len() == batch * stride,
        "inputs do not fit the batch"
    );
    // Echo sends the same request bytes and gets count·dof values back, with no computation.
    let operation = if echo {
        torqued_client::Operation::Echo
    } else {
        wire_operation(op)
    };
    let submit = || -> anyhow::Result<_> {
        let mut request = handle.batch(operation, batch)?;
        request.write_all(inputs)?;
        Ok(request.submit()?)
    };
    let mut pending = VecDeque::with_capacity(in_flight);
    let run = |pending: &mut VecDeque<_>,
               budget: Duration|
     -> anyhow::Result<(usize, Duration, Duration)> {
        let start = Instant::now();
        let (mut done, mut compute) = (0usize, Duration::ZERO);
        while pending.len() < in_flight {
            pending.push_back(submit()?);
        }
        while start.elapsed() < budget || done == 0 {
            let response = pending.pop_front().expect("in flight").wait()?;
            compute += response.compute_time();
            done += 1;
            pending.push_back(submit()?);
            if let Some(bar) = bar {
                bar.set_position(
                    (start.elapsed().as_secs_f64() * 100.0 / budget.as_secs_f64()) as u64,
                );
            }
        }
        Ok((done, start.elapsed(), compute))
    };
    run(&mut pending, Duration::from_secs_f64(seconds / 4.0))?;
    let (done, elapsed, compute) = run(&mut pending, Duration::from_secs_f64(seconds))?;
    while let Some(p) = pending.pop_front() {
        p.wait()?;
    }
    let configs = (done * batch) as f64;
    let secs = elapsed.as_secs_f64();
    Ok(Point {
        model: handle.name().to_string(),
        op: if echo {
            "echo".into()
        } else {
            op.name().to_string()
        },
        dof: n,
        batch,
        in_flight,
        requests: done,
        configs_per_s: configs / secs,
        ns_per_config: secs * 1e9 / configs,
        bytes_per_s: configs * ((stride + n) * 8) as f64 / secs,
        server_compute_fraction: compute.as_secs_f64() / secs,
    })
}

/// The in-process batch engine on `threads` threads, same batch and inputs.
pub fn measure_in_process(
    model: Model,
    op: Operation,
    batch: usize,
    threads: usize,
    seconds: f64,
    inputs: &[f64],
) -> anyhow::Result<f64> {
    let model = Arc::new(model);
    let mut output = vec![0.0; batch * model.dof()];
    let mut engine = BatchEngine::new(model, threads, KernelChoice::Auto);
    let run = |engine: &mut BatchEngine, output: &mut [f64], budget: Duration| {
        let start = Instant::now();
        let mut done = 0usize;
        while start.elapsed() < budget || done == 0 {
            engine.evaluate(op, inputs, output);
            done += 1;
        }
        (done * batch) as f64 / start.elapsed().as_secs_f64()
    };
    run(
        &mut engine,
        &mut output,
        Duration::from_secs_f64(seconds / 4.0),
    );
    Ok(run(
        &mut engine,
        &mut output,
        Duration::from_secs_f64(seconds),
    ))
}

pub fn run_throughput(
    instance: &str,
    options: ClientOptions,
    args: &ThroughputArgs,
) -> anyhow::Result<()> {
    anyhow::ensure!(args.batch >= 1, "--batch must be at least 1");
    anyhow::ensure!(
        args.seconds > 0.0 && args.seconds.is_finite(),
        "--seconds must be positive"
    );
    let client = Client::connect_with(instance, options)?;
    let handle = client.model(&args.model)?;
    let inputs = served_inputs(&handle, Operation::from(args.op), args.batch, 7);
    let bar = ProgressBar::new(100);
    let measure = |echo: bool| {
        measure_server(
            &handle,
            Operation::from(args.op),
            echo,
            args.batch,
            args.in_flight,
            args.seconds,
            &inputs,
            Some(&bar),
        )
    };
    let point = measure(false)?;
    // The transport floor: the same request bytes, count·dof values back, no computation.
    let echo = if Operation::from(args.op) == Operation::InverseDynamics {
        Some(measure(true)?)
    } else {
        None
    };
    bar.finish_and_clear();
    let workers = client.catalog().workers;
    let local = if args.no_baseline {
        None
    } else {
        local_model(&handle, args.model_file.as_deref())?
    };
    let baseline = match local {
        Some(local) => Some(measure_in_process(
            local.model,
            Operation::from(args.op),
            args.batch,
            workers,
            args.seconds,
            &inputs,
        )?),
        None => None,
    };
    let report = serde_json::json!({
        "model": point.model,
        "op": point.op,
        "dof": point.dof,
        "batch": point.batch,
        "in_flight": point.in_flight,
        "seconds": args.seconds,
        "requests": point.requests,
        "configs_per_s": point.configs_per_s,
        "ns_per_config": point.ns_per_config,
        "bytes_per_s": point.bytes_per_s,
        "server_compute_fraction": point.server_compute_fraction,
        "server_workers": workers,
        "server_mode": client.catalog().mode,
        "in_process_configs_per_s": baseline,
        "fraction_of_in_process": baseline.map(|b| point.configs_per_s / b),
        "echo_configs_per_s": echo.as_ref().map(|e| e.configs_per_s),
        // With one request in flight: round trip vs (echo round trip + in-process compute).
        "round_trip_us": (args.in_flight == 1).then(|| point.ns_per_config * args.batch as f64 / 1e3),
        "echo_round_trip_us": echo.as_ref().filter(|_| args.in_flight == 1).map(|e| e.ns_per_config * args.batch as f64 / 1e3),
        "in_process_batch_us": baseline.map(|b| args.batch as f64 / b * 1e6),
        "round_trip_over_echo_plus_compute": match (&echo, baseline) {
            (Some(e), Some(b)) if args.in_flight == 1 => {
                let compute_ns = 1e9 / b;
                Some(point.ns_per_config / (e.ns_per_config + compute_ns))
            }
            _ => None,
        },
        "machine": Machine::detect(),
    });
    if args.json {
        crate::out!("{}", serde_json::to_string_pretty(&report)?);
    } else {
        crate::out!(
            "{} {} batch {} × {} in flight: {:.3e} configs/s ({:.1} ns/config, {:.1} MB/s)",
            point.model,
            point.op,
            point.batch,
            point.in_flight,
            point.configs_per_s,
            point.ns_per_config,
            point.bytes_per_s / 1e6
        );
        if let Some(b) = baseline {
            crate::out!(
                "in-process on {workers} thread(s): {b:.3e} configs/s; through the server: {:.0}% of it",
                100.0 * point.configs_per_s / b
            );
        }
        if let Some(e) = &echo {
            crate::out!("echo of the same bytes: {:.3e} configs/s", e.configs_per_s);
            if let (Some(b), 1) = (baseline, args.in_flight) {
                let rt = point.ns_per_config * args.batch as f64 / 1e3;
                let floor = (e.ns_per_config + 1e9 / b) * args.batch as f64 / 1e3;
                crate::out!(
                    "round trip {rt:.1} µs vs echo + in-process compute {floor:.1} µs: {:.2}×",
                    rt / floor
                );
            }
        }
    }
    Ok(())
}

pub fn run_sweep(instance: &str, options: ClientOptions, args: &SweepArgs) -> anyhow::Result<()> {
    anyhow::ensure!(
        args.seconds > 0.0 && args.seconds.is_finite(),
        "--seconds must be positive"
    );
    let client = Client::connect_with(instance, options)?;
    let total = args.models.len() * args.batches.len() * args.in_flight.len();
    let bar = ProgressBar::new(total as u64);
    let mut points = Vec::with_capacity(total);
    for name in &args.models {
        let handle = client.model(name)?;
        for &batch in &args.batches {
            anyhow::ensure!(batch >= 1, "batch sizes must be at least 1");
            let inputs = served_inputs(&handle, Operation::from(args.op), batch, 7);
            for &in_flight in &args.in_flight {
                points.push(measure_server(
                    &handle,
                    Operation::from(args.op),
                    false,
                    batch,
                    in_flight,
                    args.seconds,
                    &inputs,
                    None,
                )?);
                bar.inc(1);
            }
        }
    }
    bar.finish_and_clear();
    if let Some(path) = &args.plot {
        let mut series: Vec<(String, Vec<(f64, f64)>)> = Vec::new();
        for p in &points {
            let key = format!("{} ({} in flight)", p.model, p.in_flight);
            match series.iter_mut().find(|(k, _)| *k == key) {
                Some((_, v)) => v.push((p.batch as f64, p.configs_per_s)),
                None => series.push((key, vec![(p.batch as f64, p.configs_per_s)])),
            }
        }
        super::plot::throughput(
            path,
            &format!("torqued {} throughput", Operation::from(args.op).name()),
            &series,
        )?;
    }
    if args.json {
        crate::out!(
            "{}",
            serde_json::to_string_pretty(&serde_json::json!({
                "points": points,
                "server_mode": client.catalog().mode,
                "server_workers": client.catalog().workers,
                "machine": Machine::detect(),
            }))?
        );
    } else {
        crate::out!(
            "{:<16} {:>8} {:>9} {:>14} {:>12} {:>10}",
            "model",
            "batch",
            "in-flight",
            "configs/s",
            "ns/config",
            "MB/s"
        );
        for p in &points {
            crate::out!(
                "{:<16} {:>8} {:>9} {:>14.4e} {:>12.1} {:>10.1}",
                p.model,
                p.batch,
                p.in_flight,
                p.configs_per_s,
                p.ns_per_config,
                p.bytes_per_s / 1e6
            );
        }
        if let Some(path) = &args.plot {
            crate::out!("plot written to {}", path.display());
        }
    }
    Ok(())
}
