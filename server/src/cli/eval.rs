use anyhow::Context;
use clap::Args;

use super::ModelLoadArgs;
use crate::batch_json::{format_output, parse_batch, read_input, write_output, Op};
use crate::dynamics::batch::{evaluate_scalar, input_stride};
use crate::dynamics::Data;

#[derive(Debug, Args)]
pub struct EvalArgs {
    /// Built-in name, path (.urdf, .toml, .json) or NAME=PATH.
    #[arg(long, value_name = "M")]
    pub model: String,
    /// JSON batch {"q": [[..]], "qd": [[..]], "qdd": [[..]]}; `-` reads standard input.
    #[arg(long, value_name = "IN.json")]
    pub input: String,
    /// Where to write {"model", "joints", "tau"}; `-` writes standard output.
    #[arg(long, value_name = "OUT.json", default_value = "-")]
    pub output: String,
    /// What to compute.
    #[arg(long, value_enum, default_value = "rnea")]
    pub op: Op,
    #[command(flatten)]
    pub load: ModelLoadArgs,
}

pub fn run(args: &EvalArgs) -> anyhow::Result<()> {
    let model = args.load.load(&args.model)?;
    let text = read_input(&args.input).with_context(|| format!("cannot read {}", args.input))?;
    let batch = parse_batch(&text, args.op, model.dof).map_err(anyhow::Error::msg)?;
    let n = model.dof;
    // Interleave into the wire layout, the one path every batch takes.
    let stride = input_stride(args.op, n);
    let mut wire = Vec::with_capacity(batch.count * stride);
    for k in 0..batch.count {
        let row = k * n..(k + 1) * n;
        wire.extend_from_slice(&batch.q[row.clone()]);
        if args.op == Op::Rnea {
            wire.extend_from_slice(&batch.qd[row.clone()]);
            wire.extend_from_slice(&batch.qdd[row]);
        }
    }
    let mut tau = vec![0.0; batch.count * n];
    let mut data = Data::new(&model);
    evaluate_scalar(&model, &mut data, args.op, &wire, &mut tau);
    let out = format_output(&model.name, model.joint_names().collect(), &tau, n);
    write_output(&args.output, &out).with_context(|| format!("cannot write {}", args.output))
}
