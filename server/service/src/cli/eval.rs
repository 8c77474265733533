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
    /// JSON batch `{"q": [[..]], "qd": [[..]], "qdd": [[..]]}` (rad, rad/s, rad/s²; m, m/s,
    /// m/s² for prismatic joints), one row per configuration, columns in the model's dof order
    /// or in the order of an optional "joints": \[names\] list; `-` reads standard input.
    #[arg(long, value_name = "IN.json")]
    pub input: String,
    /// Where to write {"model", "joints", "tau"} (τ in N·m, or N for prismatic joints);
    /// `-` writes standard output.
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
    let mut tau = vec![0.0; batch.count * n];
    let mut data = Data::new(&model);
    if !evaluate_scalar(&model, &mut data, op, &wire, &mut tau) {
        let (config, index) =
            torqued_dynamics::algorithm::batch::find_non_finite_output(&tau, n).unwrap_or((0, 0));
        anyhow::bail!(
            "configuration {config}: tau of joint '{}' is not finite although every input is \
             (an overflow: are the inputs sane?)",
            joints[index]
        );
    }
    let out = format_output(model.name(), joints, &tau, batch.columns.as_deref());
    write_output(&files.output, &out).with_context(|| format!("cannot write {}", files.output))
}
