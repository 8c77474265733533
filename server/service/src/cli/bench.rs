//! `torqued bench`: in-process timing of the kernels over many varied inputs after a warm-up.

use std::time::{Duration, Instant};

use clap::Args;
use serde::Serialize;

use super::ModelLoadArgs;
use torqued_dynamics::inputs::random_wire_batch;
use torqued_dynamics::{BatchEngine, KernelChoice, Model, Operation};

use super::{EvalOp, KernelArg, ReferenceArg};
use torqued_dynamics::algorithm::forward::{ForwardMethod, ForwardMethods};
use torqued_dynamics::algorithm::kinematics::{kinematics_unchecked, KinematicsQuery};
use torqued_dynamics::algorithm::Data;
use torqued_dynamics::simd::{detected_isa, evaluate_kinematics_simd_into, SimdData};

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
    /// What to compute: rnea (inverse dynamics), gravity, mass-matrix, nle, forward, or
    /// kinematics (frames of --links, the jacobian of --link, com; one thread).
    #[arg(long, value_enum, default_value = "rnea")]
    pub op: EvalOp,
    /// The links of --op frames, comma-separated.
    #[arg(long, value_delimiter = ',', value_name = "LINK,..")]
    pub links: Vec<String>,
    /// The link of --op jacobian.
    #[arg(long, value_name = "LINK")]
    pub link: Option<String>,
    /// The reference frame of --op jacobian.
    #[arg(long, value_enum, default_value = "local-world-aligned")]
    pub reference: ReferenceArg,
    /// Measuring time after a warm-up of a quarter of it.
    #[arg(long, default_value_t = 2.0)]
    pub seconds: f64,
    /// Print one JSON object instead of a sentence.
    #[arg(long)]
    pub json: bool,
    /// How --op forward is computed: auto (the model's plan picks, by its size and root
    /// joint), articulated-body, or mass-matrix (M by CRBA, then its tree-sparse LDLᵀ).
    /// Both give q̈ to rounding; the choice is only for comparing them.
    #[arg(long, value_enum, default_value = "auto")]
    pub forward: ForwardArg,
    #[command(flatten)]
    pub load: ModelLoadArgs,
    #[command(flatten)]
    pub root: super::RootJointArgs,
}

/// `--forward`: which forward-dynamics method `--op forward` times.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum ForwardArg {
    /// The model's plan picks.
    Auto,
    /// The articulated-body algorithm.
    ArticulatedBody,
    /// M(q) by the composite rigid body algorithm and its tree-sparse factorisation.
    MassMatrix,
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
    let mut model = args.load.load_as(&args.model, args.root)?;
    let method = match args.forward {
        ForwardArg::Auto => None,
        ForwardArg::ArticulatedBody => Some(ForwardMethod::ArticulatedBody),
        ForwardArg::MassMatrix => Some(ForwardMethod::FactorisedMassMatrix),
    };
    if let Some(method) = method {
        model = model.with_forward_methods(ForwardMethods {
            one: method,
            lanes: method,
        });
    }
    let model = std::sync::Arc::new(model);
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

/// The kinematics query of --op frames, jacobian or com (`None` for the dynamics).
fn kinematics_query(model: &Model, args: &BenchArgs) -> anyhow::Result<Option<KinematicsQuery>> {
    let files = super::eval::EvalFiles {
        input: String::new(),
        output: String::new(),
        op: args.op,
        links: args.links.clone(),
        link: args.link.clone(),
        reference: args.reference,
    };
    files.kinematics_query(|link| {
        model
            .link_index(link)
            .ok_or_else(|| super::eval::no_such_link(link, model.link_names()))
    })
}

/// Timed samples of `call(k, timed)` (each sample ≥ 1024 configurations, `batch` per call): a
/// warm-up of a quarter of `seconds` (`timed` false), then `seconds` of samples; ns per
/// configuration each.
fn samples(batch: usize, seconds: f64, mut call: impl FnMut(usize, bool)) -> Vec<f64> {
    let reps = 1024usize.div_ceil(batch);
    let mut k = 0;
    let mut run_for = |budget: Duration, times: &mut Vec<f64>, timed: bool| {
        let start = Instant::now();
        while start.elapsed() < budget || times.is_empty() {
            let t0 = Instant::now();
            for _ in 0..reps {
                call(k, timed);
                k += 1;
            }
            times.push(t0.elapsed().as_nanos() as f64 / (reps * batch) as f64);
        }
    };
    run_for(
        Duration::from_secs_f64(seconds / 4.0),
        &mut Vec::new(),
        false,
    );
    let mut times = Vec::with_capacity(1 << 16);
    run_for(Duration::from_secs_f64(seconds), &mut times, true);
    times
}

/// `torqued bench --op frames|jacobian|com`: one configuration at a time by the scalar text,
/// or batches in lane blocks (one thread).
fn measure_kinematics(
    model: &Model,
    args: &BenchArgs,
    query: &KinematicsQuery,
) -> anyhow::Result<BenchReport> {
    anyhow::ensure!(
        args.threads == 1,
        "kinematics runs on one thread: --threads 1"
    );
    let n = model.dof();
    let sets = (4096 / args.batch).clamp(1, 64);
    let inputs: Vec<Vec<f64>> = (0..sets)
        .map(|s| random_wire_batch(model, Operation::Gravity, args.batch, s as u64 + 1))
        .collect();
    let stride = query.output_stride(n);
    let scalar = matches!(args.kernel, KernelArg::Scalar)
        || (matches!(args.kernel, KernelArg::Auto) && args.batch < torqued_dynamics::simd::W);
    let mut output = vec![std::mem::MaybeUninit::new(0.0); args.batch * stride];
    let mut flat = vec![0.0; args.batch * stride];
    let (mut data, mut lanes) = (Data::new(model), SimdData::new(model));
    let nq = model.nq();
    let times = samples(args.batch, args.seconds, |k, _| {
        let input = &inputs[k % inputs.len()];
        if scalar {
            for (q, out) in input.chunks_exact(nq).zip(flat.chunks_exact_mut(stride)) {
                kinematics_unchecked(model, &mut data, q, query, out);
            }
        } else {
            let isa = detected_isa();
            evaluate_kinematics_simd_into(isa, model, &mut lanes, query, input, &mut output);
        }
    });
    std::hint::black_box((&output, &flat));
    let kernel = if scalar {
        "scalar"
    } else {
        detected_isa().name()
    };
    Ok(report(model, args, kernel.to_string(), times, 0))
}

/// The report of sorted-or-not `times` (ns per configuration).
fn report(
    model: &Model,
    args: &BenchArgs,
    kernel: String,
    mut times: Vec<f64>,
    worker_sleeps: u64,
) -> BenchReport {
    times.sort_by(f64::total_cmp);
    let pick = |p: f64| times[((times.len() - 1) as f64 * p).round() as usize];
    let median = pick(0.5);
    let op = match args.op.dynamics() {
        Some(op) => op.name().to_string(),
        None => match args.op {
            EvalOp::Frames => "frames",
            EvalOp::Jacobian => "jacobian",
            _ => "com",
        }
        .to_string(),
    };
    BenchReport {
        model: model.name().to_string(),
        dof: model.dof(),
        batch: args.batch,
        threads: args.threads,
        kernel,
        op,
        ns_per_config: median,
        configs_per_s: 1e9 / median,
        ns_per_config_p10: pick(0.1),
        ns_per_config_p90: pick(0.9),
        samples: times.len(),
        worker_sleeps,
    }
}

fn measure(model: std::sync::Arc<Model>, args: &BenchArgs) -> anyhow::Result<BenchReport> {
    if let Some(query) = kinematics_query(&model, args)? {
        return measure_kinematics(&model, args, &query);
    }
    let op = args.op.dynamics().expect("a dynamics operation");
    let n = model.dof();
    // Enough distinct inputs that the timing is not of one cached configuration.
    let sets = (4096 / args.batch).clamp(1, 64);
    let stride = model.input_stride(op);
    let inputs: Vec<Vec<f64>> = (0..sets)
        .map(|s| random_wire_batch(&model, op, args.batch, s as u64 + 1))
        .collect();
    debug_assert!(inputs.iter().all(|b| b.len() == args.batch * stride));
    let mut output = vec![0.0; args.batch * op.output_stride(n)];
    let mut engine = BatchEngine::new(model.clone(), args.threads, KernelChoice::from(args.kernel));
    let kernel = engine.kernel_for(args.batch).name().to_string();
    // The warm-up's sleeps do not count.
    let mut sleeps_before = None;
    let times = samples(args.batch, args.seconds, |k, timed| {
        if timed {
            sleeps_before.get_or_insert(engine.worker_sleeps());
        }
        engine.evaluate(op, &inputs[k % sets], &mut output);
    });
    std::hint::black_box(&output);
    let worker_sleeps = engine.worker_sleeps() - sleeps_before.unwrap_or(0);
    Ok(report(&model, args, kernel, times, worker_sleeps))
}
