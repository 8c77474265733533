use anyhow::Context;
use clap::Args;

use super::ModelLoadArgs;
use crate::batch_json::{format_output, parse_batch, read_input, write_output, EvalFiles};
use crate::dynamics::batch::{evaluate_scalar, input_stride};
use crate::dynamics::Data;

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
    let model = args.load.load(&args.model)?;
    let text = read_input(&files.input).with_context(|| format!("cannot read {}", files.input))?;
    for warning in &model.warnings {
        eprintln!("torqued: warning: model '{}': {warning}", model.name);
    }
    let n = model.dof;
    let joints: Vec<&str> = model.joint_names().collect();
    let batch = parse_batch(&text, files.op, &joints).map_err(anyhow::Error::msg)?;
    // The wire layout, the one path every batch takes.
    let mut wire = vec![0.0; batch.count * input_stride(files.op, n)];
    batch.write_wire(files.op, n, &mut wire);
    let mut tau = vec![0.0; batch.count * n];
    let mut data = Data::new(&model);
    evaluate_scalar(&model, &mut data, files.op, &wire, &mut tau);
    let out = format_output(&model.name, joints, &tau, batch.columns.as_deref());
    write_output(&files.output, &out).with_context(|| format!("cannot write {}", files.output))
}
