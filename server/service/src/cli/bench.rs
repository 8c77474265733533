//! `torqued bench`: in-process timing of the kernels over many varied inputs after a warm-up.

use std::time::{Duration, Instant};

use clap::Args;
use serde::Serialize;

use super::ModelLoadArgs;
use torqued_dynamics::inputs::random_wire_batch;
use torqued_dynamics::{BatchEngine, KernelChoice, Model, Operation};

use super::{KernelArg, OpArg};

#[derive(Debug, Args)]
pub struct BenchArgs {
    /// Built-in name, path (.urdf, .toml, .json) or NAME=PATH.
    #[arg(long, value_name = "M", default_value = "panda")]
    pub model: String,
    /// Configurations per call.
    #[arg(long, default_value_t = 1)]
    pub batch: usize,
    /// Threads sharing each batch.
    #[arg(long, default_value_t = 1)]
    pub threads: usize,
    /// scalar: one configuration at a time; simd: lanes across configurations; auto: simd for
    /// batches of at least one lane block, scalar otherwise.
    #[arg(long, value_enum, default_value = "auto")]
    pub kernel: KernelArg,
    /// What to compute: rnea (inverse dynamics), gravity, mass-matrix, nle or forward.
    #[arg(long, value_enum, default_value = "rnea")]
    pub op: OpArg,
    /// Measuring time after a warm-up of a quarter of it.
    #[arg(long, default_value_t = 2.0)]
    pub seconds: f64,
    /// Print one JSON object instead of a sentence.
    #[arg(long)]
    pub json: bool,
    #[command(flatten)]
    pub load: ModelLoadArgs,
    #[command(flatten)]
    pub root: super::RootJointArgs,
}

#[derive(Debug, Serialize)]
pub struct BenchReport {
    pub model: String,
    pub dof: usize,
    pub batch: usize,
    pub threads: usize,
    pub kernel: String,
    pub op: String,
    /// Median over timed samples of (sample time / configurations in it).
    pub ns_per_config: f64,
    pub configs_per_s: f64,
    /// 10th and 90th percentile of the per-call ns/config: the spread.
    pub ns_per_config_p10: f64,
    pub ns_per_config_p90: f64,
    /// Timed samples (each of ≥ 1024 configurations).
    pub samples: usize,
    /// Times a worker fell asleep between batches during the timed part (each costs a
    /// wake-up); 0 with one thread.
    pub worker_sleeps: u64,
}

pub fn run(args: &BenchArgs) -> anyhow::Result<()> {
    anyhow::ensure!(args.batch >= 1, "--batch must be at least 1");
    anyhow::ensure!(args.threads >= 1, "--threads must be at least 1");
    anyhow::ensure!(
        args.seconds > 0.0 && args.seconds.is_finite(),
        "--seconds must be positive"
    );
    let model = std::sync::Arc::new(args.load.load_as(&args.model, args.root)?);
    let report = measure(model, args)?;
    if args.json {
        crate::out!("{}", serde_json::to_string(&report)?);
    } else {
        crate::out!(
            "{} {} (dof {}), batch {}, {} thread(s), {} kernel: {:.1} ns/config median (p10 {:.1}, p90 {:.1}), {:.3e} configs/s over {} samples",
            report.model,
            report.op,
            report.dof,
            report.batch,
            report.threads,
            report.kernel,
            report.ns_per_config,
            report.ns_per_config_p10,
            report.ns_per_config_p90,
            report.configs_per_s,
            report.samples
        );
    }
    Ok(())
}

fn measure(model: std::sync::Arc<Model>, args: &BenchArgs) -> anyhow::Result<BenchReport> {
    let n = model.dof();
    // Enough distinct inputs that the timing is not of one cached configuration.
    let sets = (4096 / args.batch).clamp(1, 64);
    let stride = model.input_stride(Operation::from(args.op));
    let inputs: Vec<Vec<f64>> = (0..sets)
        .map(|s| random_wire_batch(&model, args.op.into(), args.batch, s as u64 + 1))
        .collect();
    debug_assert!(inputs.iter().all(|b| b.len() == args.batch * stride));
    let op = Operation::from(args.op);
    let mut output = vec![0.0; args.batch * op.output_stride(n)];
    let mut engine = BatchEngine::new(model.clone(), args.threads, KernelChoice::from(args.kernel));
    let kernel = engine.kernel_for(args.batch).name().to_string();

    // Each timed sample covers enough calls (≥ 1024 configurations) that the clock's own cost
    // does not count.
    let reps = 1024usize.div_ceil(args.batch);
    let run_for =
        |engine: &mut BatchEngine, output: &mut [f64], budget: Duration, times: &mut Vec<f64>| {
            let start = Instant::now();
            let mut k = 0;
            while start.elapsed() < budget || times.is_empty() {
                let t0 = Instant::now();
                for _ in 0..reps {
                    engine.evaluate(args.op.into(), &inputs[k % sets], output);
                    k += 1;
                }
                times.push(t0.elapsed().as_nanos() as f64 / (reps * args.batch) as f64);
            }
        };
    let mut warm = Vec::new();
    run_for(
        &mut engine,
        &mut output,
        Duration::from_secs_f64(args.seconds / 4.0),
        &mut warm,
    );
    let mut times = Vec::with_capacity(1 << 16);
    let sleeps_before = engine.worker_sleeps();
    run_for(
        &mut engine,
        &mut output,
        Duration::from_secs_f64(args.seconds),
        &mut times,
    );
    std::hint::black_box(&output);
    let worker_sleeps = engine.worker_sleeps() - sleeps_before;
    times.sort_by(f64::total_cmp);
    let pick = |p: f64| times[((times.len() - 1) as f64 * p).round() as usize];
    let median = pick(0.5);
    Ok(BenchReport {
        model: model.name().to_string(),
        dof: n,
        batch: args.batch,
        threads: args.threads,
        kernel,
        op: Operation::from(args.op).name().to_string(),
        ns_per_config: median,
        configs_per_s: 1e9 / median,
        ns_per_config_p10: pick(0.1),
        ns_per_config_p90: pick(0.9),
        samples: times.len(),
        worker_sleeps,
    })
}
