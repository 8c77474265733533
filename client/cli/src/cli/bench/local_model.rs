//! The served model in this process too, for the in-process baselines: from `--model-file`,
//! or the built-in of the same name — used only if it is the same model (dof and joint names);
//! and benchmark inputs drawn from the server's catalog, so that any served model can be
//! benchmarked through the server even without a local copy.

use torqued_client::ModelHandle;
use torqued_dynamics::inputs::random_batch;
use torqued_dynamics::model::source::{load_model, LoadOptions};
use torqued_dynamics::model::RootJoint;
use torqued_dynamics::{Model, Operation};

/// A local copy of the served model and where it came from (a built-in name or a file path,
/// what the Unix-socket peer loads).
#[derive(Debug)]
pub struct LocalModel {
    pub model: Model,
    pub spec: String,
}

/// The served model in this process, if it can be had: `model_file` when given (an error if it
/// is not the served model), else the built-in of the same name if it matches; `None` (with a
/// note on stderr) otherwise.
pub fn local_model(
    handle: &ModelHandle,
    model_file: Option<&str>,
) -> anyhow::Result<Option<LocalModel>> {
    let served: Vec<&str> = handle.joint_names().collect();
    let matches = |model: &Model| {
        model.dof() == handle.dof()
            && model.nq() == handle.nq()
            && model.joint_names().eq(served.iter().copied())
    };
    // Loaded with the served model's root joint (a welded or a floating base).
    let mut options = LoadOptions::default();
    options.build.root_joint = root_joint(handle);
    if let Some(path) = model_file {
        let model = load_model(path, options)?;
        anyhow::ensure!(
            matches(&model),
            "{path} is not the served model '{}' (its dofs: {}; served: {})",
            handle.name(),
            model.joint_names().collect::<Vec<_>>().join(", "),
            served.join(", ")
        );
        return Ok(Some(LocalModel {
            model,
            spec: path.to_string(),
        }));
    }
    match load_model(handle.name(), options) {
        Ok(model) if matches(&model) => Ok(Some(LocalModel {
            model,
            spec: handle.name().to_string(),
        })),
        _ => {
            eprintln!(
                "note: '{}' is not a built-in model; the in-process baselines are left out \
                 (give its file with --model-file to add them)",
                handle.name()
            );
            Ok(None)
        }
    }
}

/// A wire-layout batch for the served model: q within the catalog's joint limits (±π where it
/// gives none), q̇ in ±2, q̈ in ±5.
pub fn served_inputs(handle: &ModelHandle, op: Operation, count: usize, seed: u64) -> Vec<f64> {
    let limits: Vec<(f64, f64)> = handle
        .info()
        .joints
        .iter()
        .map(|j| match (j.lower, j.upper) {
            (Some(lower), Some(upper)) if lower < upper => (lower, upper),
            _ => (-std::f64::consts::PI, std::f64::consts::PI),
        })
        .collect();
    random_batch(&limits, root_joint(handle), op, count, seed)
}

/// The served model's root joint.
fn root_joint(handle: &ModelHandle) -> RootJoint {
    handle.root_joint().parse().unwrap_or_default()
}
