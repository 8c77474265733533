//! `torqued eval`: a JSON batch evaluated in this process (no server needed).

use anyhow::Context;
use clap::Args;

use super::ModelLoadArgs;
use torqued_dynamics::algorithm::batch::evaluate_scalar;
use torqued_dynamics::algorithm::batch::find_non_finite_output;
use torqued_dynamics::algorithm::kinematics::KinematicsQuery;
use torqued_dynamics::algorithm::Data;
use torqued_dynamics::batch_json::{
    format_kinematics, format_output, parse_batch, read_input, write_output, KinematicsOutput,
};
use torqued_dynamics::simd::{detected_isa, evaluate_kinematics_simd_into, SimdData};
use torqued_dynamics::Model;
use torqued_dynamics::Operation;

use super::{EvalOp, ReferenceArg};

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
    pub op: EvalOp,
    /// The links of --op frames, comma-separated (`torqued inspect` lists a model's links).
    #[arg(long, value_delimiter = ',', value_name = "LINK,..")]
    pub links: Vec<String>,
    /// The link of --op jacobian.
    #[arg(long, value_name = "LINK")]
    pub link: Option<String>,
    /// The reference frame of --op jacobian.
    #[arg(long, value_enum, default_value = "local-world-aligned")]
    pub reference: ReferenceArg,
}

impl EvalFiles {
    /// The kinematics query of --op frames, jacobian or com, its link names resolved by
    /// `index` (an unknown name is an error that lists the links); `None` for the dynamics.
    pub fn kinematics_query(
        &self,
        index: impl Fn(&str) -> Result<usize, String>,
    ) -> anyhow::Result<Option<KinematicsQuery>> {
        Ok(Some(match self.op {
            EvalOp::Frames => {
                anyhow::ensure!(
                    !self.links.is_empty(),
                    "--op frames needs --links LINK,.. (the links whose placements to compute)"
                );
                let links = self
                    .links
                    .iter()
                    .map(|l| index(l))
                    .collect::<Result<_, _>>();
                KinematicsQuery::Frames(links.map_err(anyhow::Error::msg)?)
            }
            EvalOp::Jacobian => {
                let link = self
                    .link
                    .as_deref()
                    .ok_or_else(|| anyhow::anyhow!("--op jacobian needs --link LINK"))?;
                KinematicsQuery::Jacobian {
                    link: index(link).map_err(anyhow::Error::msg)?,
                    reference: self.reference.into(),
                }
            }
            EvalOp::Com => KinematicsQuery::CenterOfMass,
            _ => return Ok(None),
        }))
    }
}

/// An unknown link's error, with the model's links.
pub fn no_such_link(link: &str, links: &[String]) -> String {
    format!(
        "the model has no link '{link}' (its links: {})",
        links.join(", ")
    )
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
    #[command(flatten)]
    pub root: super::RootJointArgs,
}

pub fn run(args: &EvalArgs) -> anyhow::Result<()> {
    let files = &args.files;
    let model = args.load.load_as(&args.model, args.root)?;
    let query = files.kinematics_query(|link| {
        model
            .link_index(link)
            .ok_or_else(|| no_such_link(link, model.link_names()))
    })?;
    // Kinematics reads q only, as gravity does.
    let op = files.op.dynamics().unwrap_or(Operation::Gravity);
    let text = read_input(&files.input).with_context(|| format!("cannot read {}", files.input))?;
    for warning in model.warnings() {
        eprintln!("torqued: warning: model '{}': {warning}", model.name());
    }
    let (n, nq) = (model.dof(), model.nq());
    let joints: Vec<&str> = model.joint_names().collect();
    let batch = parse_batch(&text, op, &joints, model.root_joint()).map_err(anyhow::Error::msg)?;
    // The wire layout, the one path every batch takes.
    let mut wire = vec![0.0; batch.count * model.input_stride(op)];
    batch.write_wire(op, nq, n, &mut wire);
    if model.base().is_some() {
        let found =
            torqued_dynamics::algorithm::batch::find_bad_quaternion(&wire, model.input_stride(op));
        if let Some(bad) = found {
            anyhow::bail!(
                "configuration {}: q[3..7], the base's quaternion (qx, qy, qz, qw), has norm {} \
                 (a free-flyer's q is [x, y, z, qx, qy, qz, qw | joints]; the quaternion must \
                 be a unit one, within 1e-6)",
                bad.config,
                bad.norm
            );
        }
    }
    if let Some(query) = query {
        return kinematics(&model, &query, &wire, batch.count, &files.output);
    }
    let out_stride = op.output_stride(n);
    let mut results = vec![0.0; batch.count * out_stride];
    let names = model.dof_names();
    let joints_only = joints.clone();
    let joints: Vec<&str> = names.iter().map(String::as_str).collect();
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
    let out = format_output(
        model.name(),
        joints_only,
        model.root_joint(),
        op,
        &results,
        batch.columns.as_deref(),
    );
    write_output(&files.output, &out).with_context(|| format!("cannot write {}", files.output))
}

/// `query` at every configuration of `wire` (q only), written as `format_kinematics` says.
fn kinematics(
    model: &Model,
    query: &KinematicsQuery,
    wire: &[f64],
    count: usize,
    output: &str,
) -> anyhow::Result<()> {
    let n = model.dof();
    let stride = query.output_stride(n);
    let mut results = vec![std::mem::MaybeUninit::new(0.0); count * stride];
    let mut lanes = SimdData::new(model);
    let finite =
        evaluate_kinematics_simd_into(detected_isa(), model, &mut lanes, query, wire, &mut results);
    let results: Vec<f64> = results
        .into_iter()
        // SAFETY: every value was initialised (to 0.0) when the vector was made; the
        // evaluation only overwrites them.
        .map(|v| unsafe { v.assume_init() })
        .collect();
    if !finite {
        let (config, _) = find_non_finite_output(&results, stride).unwrap_or((0, 0));
        anyhow::bail!("configuration {config}: a result is not finite although every input is");
    }
    let names = model.link_names();
    let frames: Vec<&str>;
    let what = match query {
        KinematicsQuery::Frames(links) => {
            frames = links.iter().map(|&l| names[l].as_str()).collect();
            KinematicsOutput::Frames(&frames)
        }
        KinematicsQuery::Jacobian { link, reference } => KinematicsOutput::Jacobian {
            link: &names[*link],
            reference: reference.name(),
        },
        KinematicsQuery::CenterOfMass => KinematicsOutput::CenterOfMass,
    };
    let text = format_kinematics(model.name(), what, n, &results);
    write_output(output, &text).with_context(|| format!("cannot write {output}"))
}
