//! `torqued inspect`: a model's dofs in order, joints, limits and mass.

use clap::Args;

use super::ModelLoadArgs;
use torqued_dynamics::model::info::ModelSummary;

#[derive(Debug, Args)]
pub struct InspectArgs {
    /// Built-in name, path (.urdf, .toml, .json) or NAME=PATH.
    #[arg(long, value_name = "M")]
    pub model: String,
    /// Print JSON instead of a table.
    #[arg(long)]
    pub json: bool,
    #[command(flatten)]
    pub load: ModelLoadArgs,
    #[command(flatten)]
    pub root: super::RootJointArgs,
}

pub fn run(args: &InspectArgs) -> anyhow::Result<()> {
    let model = args.load.load_as(&args.model, args.root)?;
    let summary = ModelSummary::of(&model);
    if args.json {
        crate::out!("{}", serde_json::to_string_pretty(&summary)?);
    } else {
        crate::out!("{}", summary.to_text().trim_end());
    }
    Ok(())
}
