//! `torqued eval`: a JSON batch evaluated in this process (no server needed).

use anyhow::Context;
use clap::Args;

use super::ModelLoadArgs;
use torqued_dynamics::algorithm::batch::evaluate_scalar;
use torqued_dynamics::algorithm::Data;
use torqued_dynamics::batch_json::{format_output, parse_batch, read_input, write_output};
use torqued_dynamics::Operation;

use super::OpArg;

/// The files and operation of `eval` (torquectl has the same flags).
#[derive(Debug, Clone, Args)]
pub struct EvalFiles {
    /// JSON batch `{"q": [[..]], "qd": [[..]], "qdd": [[..]], "tau": [[..]]}` (rad, rad/s,
    /// rad/s², N·m; m, m/s, m/s², N for prismatic joints), one row per configuration, columns in
    /// the model's dof order or in the order of an optional "joints": \[names\] list; each
    /// --op reads its own fields (q: gravity, mass-matrix; q, qd: nle; q, qd, qdd: rnea; q, qd,
    /// tau: forward). `-` reads standard input.
    #[arg(long, value_name = "IN.json")]
    pub input: String,
    /// Where to write {"model", "joints", KEY}: KEY `tau` (N·m, or N for prismatic joints) for
    /// rnea, gravity and nle, `qdd` (rad/s², m/s²) for forward, `M` (one dof × dof matrix of
    /// rows per configuration) for mass-matrix; `-` writes standard output.
    #[arg(long, value_name = "OUT.json", default_value = "-")]
    pub output: String,
    /// What to compute.
    #[arg(long, value_enum, default_value = "rnea")]
    pub op: OpArg,
}

#[derive(Debug, Args)]
#[command(after_help = "Example:\n  torqued eval --model panda --input examples/panda_rnea.json")]
pub struct EvalArgs {
    /// Built-in name (`torqued models`), a model file (.urdf, DH table .toml/.json) or
    /// NAME=PATH.
    #[arg(long, value_name = "M")]
    pub model: String,
    #[command(flatten)]
    pub files: EvalFiles,
    #[command(flatten)]
    pub load: ModelLoadArgs,
}

pub fn run(args: &EvalArgs) -> anyhow::Result<()> {
    let files = &args.files;
    let op = Operation::from(files.op);
    let model = args.load.load(&args.model)?;
    let text = read_input(&files.input).with_context(|| format!("cannot read {}", files.input))?;
    for warning in model.warnings() {
        eprintln!("torqued: warning: model '{}': {warning}", model.name());
    }
    let n = model.dof();
    let joints: Vec<&str> = model.joint_names().collect();
    let batch = parse_batch(&text, op, &joints).map_err(anyhow::Error::msg)?;
    // The wire layout, the one path every batch takes.
    let mut wire = vec![0.0; batch.count * op.input_stride(n)];
    batch.write_wire(op, n, &mut wire);
    let out_stride = op.output_stride(n);
    let mut results = vec![0.0; batch.count * out_stride];
    let mut data = Data::new(&model);
    if !evaluate_scalar(&model, &mut data, op, &wire, &mut results) {
        let (config, index) =
            torqued_dynamics::algorithm::batch::find_non_finite_output(&results, out_stride)
                .unwrap_or((0, 0));
        let (what, cause) = match op {
            Operation::MassMatrix => (
                format!("M[{}][{}]", joints[index / n], joints[index % n]),
                "an overflow: are the inputs sane?",
            ),
            Operation::ForwardDynamics => (
                format!("qdd of joint '{}'", joints[index]),
                "an overflow, or a mass matrix that is not positive definite",
            ),
            _ => (
                format!("tau of joint '{}'", joints[index]),
                "an overflow: are the inputs sane?",
            ),
        };
        anyhow::bail!(
            "configuration {config}: {what} is not finite although every input is ({cause})"
        );
    }
    let out = format_output(model.name(), joints, op, &results, batch.columns.as_deref());
    write_output(&files.output, &out).with_context(|| format!("cannot write {}", files.output))
}
