//! torquectl's command line: the subcommands and their flags, and what each one does.

pub mod bench;
mod over_zenoh;

use anyhow::Context;
use clap::{Args, Parser, Subcommand};
use torqued_client::{Client, ClientOptions, Friction, Loads, Payload, Wrench};
use torqued_client::{KinematicsQuery, Reference};
use torqued_dynamics::batch_json::{
    format_kinematics, format_output, parse_batch, read_input, write_output, KinematicsOutput,
};
use torqued_dynamics::model::RootJoint;
use torqued_dynamics::Operation;

/// torquectl: talk to a running torqued server: list its models, ask for torques, evaluate
/// JSON batches, benchmark it.
///
/// Units are SI throughout: joint positions in rad (revolute) or m (prismatic), velocities in
/// rad/s or m/s, accelerations in rad/s² or m/s², torques in N·m (forces in N for prismatic
/// joints). Vectors are in the model's dof order, which `torquectl models` and
/// `torqued inspect` list: for URDF models Pinocchio's order (depth-first over the tree,
/// sibling joints sorted by name).
#[derive(Debug, Parser)]
#[command(name = "torquectl", version, after_help = EXAMPLES)]
pub struct Cli {
    /// The torqued instance to talk to (the server's --instance).
    #[arg(long, global = true, env = torqued_shared::INSTANCE_ENV, default_value = torqued_shared::DEFAULT_INSTANCE)]
    pub instance: String,
    /// Seconds to wait for any answer.
    #[arg(long, global = true, default_value_t = 5.0, value_name = "SECONDS")]
    pub timeout: f64,
    /// Seconds to wait for a server that is not there yet (one just started with `torqued &`)
    /// before saying there is none; 0 fails at once.
    #[arg(long, global = true, default_value_t = 3.0, value_name = "SECONDS")]
    pub wait_for_server: f64,
    /// Ask the servers of a Zenoh fleet on other hosts (`torqued serve --zenoh-listen …`)
    /// through this endpoint (repeatable, e.g. `tcp/10.0.0.2:7447`) instead of the local
    /// server over shared memory: batches are split across every server of the model, in
    /// proportion to their workers, and a share whose server dies goes to the others. Every
    /// subcommand but payload and bench works over Zenoh
    #[arg(long, global = true, value_name = "ENDPOINT")]
    pub zenoh: Vec<String>,
    /// The Zenoh fleet to ask (the servers' --zenoh-fleet)
    #[arg(long, global = true, value_name = "NAME", default_value = torqued_shared::zenoh_wire::DEFAULT_FLEET)]
    pub zenoh_fleet: String,
    /// A Zenoh JSON5 configuration file (TLS, access control, scouting) for --zenoh; its
    /// `connect` endpoints get those of --zenoh
    #[arg(long, global = true, value_name = "FILE")]
    pub zenoh_config: Option<std::path::PathBuf>,
    #[command(subcommand)]
    pub command: Command,
}

const EXAMPLES: &str = "Examples (with `torqued` serving the built-in models):
  torquectl models
  torquectl rnea --model panda --q 0,0.1,0.2,-1,0,1,0.3 --qdd 0,0,0,0,0,0,1
  torquectl gravity --model ur5 --q 0,-1.57,0,0,0,0 --json
  torquectl forward --model panda --q 0,0.1,0.2,-1,0,1,0.3 --tau 0,0,0,0,0,0,0.1
  torquectl eval --model panda --op mass-matrix --input examples/panda_rnea.json
  torquectl eval --model panda --input examples/panda_rnea.json
  torquectl bench latency --model panda --n 20000
  torquectl --zenoh tcp/127.0.0.1:7447 rnea --model panda --q 0,0.1,0.2,-1,0,1,0.3
  torquectl completions bash > ~/.local/share/bash-completion/completions/torquectl";

#[derive(Debug, Subcommand)]
pub enum Command {
    /// List the models the server holds: dof, mass, joints.
    #[command(after_help = "Examples:\n  torquectl models\n  torquectl models --json")]
    Models {
        /// Print the server's whole catalog as JSON (joint names, types, limits, gravity).
        #[arg(long)]
        json: bool,
    },
    /// Inverse dynamics τ = M(q) q̈ + C(q, q̇) q̇ + g(q) for one configuration (N·m / N).
    #[command(
        after_help = "Examples:\n  torquectl rnea --model panda --q 0,0.1,0.2,-1,0,1,0.3 --qdd 0,0,0,0,0,0,1\n  torquectl rnea --model panda --q 0,0,0,0,0,0,0 --qd 1,0,0,0,0,0,0 --json"
    )]
    Rnea(RneaArgs),
    /// Gravity torques g(q) for one configuration (N·m / N).
    #[command(
        after_help = "Examples:\n  torquectl gravity --model ur5 --q 0,-1.57,0,0,0,0\n  torquectl gravity --model panda --q 0,0.1,0.2,-1,0,1,0.3 --json"
    )]
    Gravity(GravityArgs),
    /// The joint-space mass matrix M(q) for one configuration (dof × dof, row by row; kg·m²
    /// between revolute joints, kg between prismatic ones, kg·m across).
    #[command(
        after_help = "Examples:\n  torquectl mass-matrix --model panda --q 0,0.1,0.2,-1,0,1,0.3\n  torquectl mass-matrix --model solo12 --q 0,0,0,0,0,0,0,0,0,0,0,0 --json"
    )]
    MassMatrix(MassMatrixArgs),
    /// Nonlinear effects C(q, q̇) q̇ + g(q) for one configuration (N·m / N).
    #[command(
        after_help = "Example:\n  torquectl nle --model panda --q 0,0.1,0.2,-1,0,1,0.3 --qd 0.5,0,0,0,0,0,0"
    )]
    Nle(NleArgs),
    /// Forward dynamics q̈ = M(q)⁻¹ (τ − C(q, q̇) q̇ − g(q)) for one configuration (rad/s² /
    /// m/s²).
    #[command(
        after_help = "Example:\n  torquectl forward --model panda --q 0,0.1,0.2,-1,0,1,0.3 --tau 0,0,0,0,0,0,0.1"
    )]
    Forward(ForwardArgs),
    /// Attach, replace or remove the payload of a link on the server (a tool change), for every
    /// client of the model; prints the model's new version. Only on a server started with
    /// `--shared-payloads`: otherwise a payload belongs to the handle that set it, and would
    /// end with this command (clients set their own with the client library).
    #[command(
        after_help = "Examples (a server started with --shared-payloads):\n  torquectl payload --model panda --link panda_hand --mass 1.5 --com 0,0,0.05\n  torquectl payload --model panda --link panda_hand --clear"
    )]
    Payload(PayloadArgs),
    /// Placements world_from_link of links in the world for one configuration (R, p in m).
    #[command(
        after_help = "Example:\n  torquectl frames --model panda --q 0,0.1,0.2,-1,0,1,0.3 --links panda_link7,panda_hand"
    )]
    Frames(FramesArgs),
    /// A link's frame Jacobian for one configuration: 6 × dof, rows [linear (m/s); angular
    /// (rad/s)] per unit of q̇, in --reference.
    #[command(
        after_help = "Example:\n  torquectl jacobian --model panda --q 0,0.1,0.2,-1,0,1,0.3 --link panda_hand --reference world"
    )]
    Jacobian(JacobianArgs),
    /// The centre of mass in the world (m) and its 3 × dof Jacobian for one configuration.
    #[command(after_help = "Example:\n  torquectl com --model solo12 --q 0,0,0,0,0,0,0,0,0,0,0,0")]
    Com(ComArgs),
    /// Evaluate a JSON batch on the server (same format as `torqued eval`).
    #[command(
        after_help = "Examples:\n  torquectl eval --model panda --input examples/panda_rnea.json\n  torquectl eval --model panda --op mass-matrix --input examples/panda_rnea.json --output M.json"
    )]
    Eval(EvalArgs),
    /// Benchmark the server against same-run baselines.
    #[command(subcommand)]
    Bench(bench::BenchCommand),
    /// Wait until the instance's server answers (for scripts that start one), then say so.
    /// Fails if none answers within --seconds.
    #[command(
        after_help = "Example:\n  torqued & torquectl wait --seconds 10 && torquectl models"
    )]
    Wait {
        /// How long to wait for the server.
        #[arg(long, default_value_t = 30.0, value_name = "SECONDS")]
        seconds: f64,
    },
    /// Print a shell completion script (bash, zsh, fish, elvish, powershell) to standard output.
    #[command(
        after_help = "Example:\n  torquectl completions bash > ~/.local/share/bash-completion/completions/torquectl"
    )]
    Completions {
        /// The shell to complete for.
        #[arg(value_enum)]
        shell: clap_complete::Shell,
    },
}

/// A comma- or space-separated vector, e.g. `--q 0,0.1,0.2`.
#[derive(Debug, Clone)]
pub struct Vector(pub Vec<f64>);

fn parse_vector(text: &str) -> Result<Vector, String> {
    text.split(|c: char| c == ',' || c.is_whitespace())
        .filter(|s| !s.is_empty())
        .map(|s| s.parse::<f64>().map_err(|e| format!("'{s}': {e}")))
        .collect::<Result<Vec<f64>, String>>()
        .map(Vector)
}

/// What to compute (`--op`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum OpArg {
    /// Inverse dynamics τ = M(q) q̈ + C(q, q̇) q̇ + g(q) (RNEA).
    Rnea,
    /// Gravity torques g(q).
    Gravity,
    /// The joint-space mass matrix M(q) (dof × dof; kg·m², kg·m, kg), from q.
    MassMatrix,
    /// Nonlinear effects C(q, q̇) q̇ + g(q) (N·m, N), from q and q̇.
    Nle,
    /// Forward dynamics q̈ = M(q)⁻¹ (τ − C(q, q̇) q̇ − g(q)) (rad/s², m/s²), from q, q̇ and τ.
    Forward,
}

impl From<OpArg> for Operation {
    fn from(arg: OpArg) -> Operation {
        match arg {
            OpArg::Rnea => Operation::InverseDynamics,
            OpArg::Gravity => Operation::Gravity,
            OpArg::MassMatrix => Operation::MassMatrix,
            OpArg::Nle => Operation::NonlinearEffects,
            OpArg::Forward => Operation::ForwardDynamics,
        }
    }
}

/// The protocol's code for an operation of the engine.
pub fn wire_operation(op: Operation) -> torqued_client::Operation {
    match op {
        Operation::InverseDynamics => torqued_client::Operation::InverseDynamics,
        Operation::Gravity => torqued_client::Operation::Gravity,
        Operation::MassMatrix => torqued_client::Operation::MassMatrix,
        Operation::NonlinearEffects => torqued_client::Operation::NonlinearEffects,
        Operation::ForwardDynamics => torqued_client::Operation::ForwardDynamics,
    }
}

/// The files and operation of `eval` (the same flags as `torqued eval`).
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
    /// The links of --op frames, comma-separated.
    #[arg(long, value_delimiter = ',', value_name = "LINK,..")]
    pub links: Vec<String>,
    /// The link of --op jacobian.
    #[arg(long, value_name = "LINK")]
    pub link: Option<String>,
    /// The reference frame of --op jacobian.
    #[arg(long, value_enum, default_value = "local-world-aligned")]
    pub reference: ReferenceArg,
}

#[derive(Debug, Args)]
pub struct EvalArgs {
    /// A model the server serves, by name (`torquectl models` lists them; to use a file, serve
    /// it: `torqued --model NAME=PATH`).
    #[arg(long, value_name = "NAME")]
    pub model: String,
    #[command(flatten)]
    pub files: EvalFiles,
}

/// The model and configuration of every single-configuration command.
#[derive(Debug, Args)]
pub struct ModelAt {
    /// A model the server serves, by name (`torquectl models` lists them).
    #[arg(long, value_name = "NAME")]
    pub model: String,
    /// Joint positions q (rad, or m for prismatic joints), comma-separated, in the model's dof
    /// order. A floating model (free-flyer, `torquectl models` says) takes the base's x, y, z
    /// (m, world) and unit quaternion qx, qy, qz, qw (world_from_base, scalar last) first, and
    /// its q̇, q̈, τ and results start with the base's linear and angular entries (base
    /// frame).
    #[arg(long, value_parser = parse_vector, allow_hyphen_values = true, value_name = "Q1,Q2,..")]
    pub q: Vector,
}

/// Joint velocities, for the commands that take them.
#[derive(Debug, Args)]
pub struct Velocities {
    /// Joint velocities q̇ (rad/s or m/s), same order (default zeros).
    #[arg(long, value_parser = parse_vector, allow_hyphen_values = true, value_name = "V1,V2,..")]
    pub qd: Option<Vector>,
}

/// External wrenches and the friction switch, for the commands that take them.
#[derive(Debug, Args)]
pub struct LoadArgs {
    /// An external wrench the environment applies to a link, in the link's frame: force (N)
    /// and moment about the link origin (N·m), e.g. `--wrench panda_hand:0,0,-10,0,0,0`.
    /// Repeat for several links.
    #[arg(long, value_parser = parse_wrench, allow_hyphen_values = true, value_name = "LINK:FX,FY,FZ,MX,MY,MZ")]
    pub wrench: Vec<Wrench>,
    /// Joint friction from the model file: `on`, `off`, or as the server was started
    /// (`default`).
    #[arg(long, value_enum, default_value_t = FrictionArg::Default)]
    pub friction: FrictionArg,
}

/// `--friction`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum FrictionArg {
    /// As the server was started (`torqued --friction`).
    Default,
    /// With the model file's joint friction.
    On,
    /// Rigid bodies only.
    Off,
}

fn parse_wrench(text: &str) -> Result<Wrench, String> {
    let (link, values) = text
        .rsplit_once(':')
        .ok_or_else(|| format!("'{text}': expected LINK:FX,FY,FZ,MX,MY,MZ"))?;
    let values = parse_vector(values)?.0;
    if link.is_empty() || values.len() != 6 {
        return Err(format!(
            "'{text}': expected a link name and 6 values (force N, moment N·m), got {}",
            values.len()
        ));
    }
    Ok(Wrench {
        link: link.to_string(),
        force: [values[0], values[1], values[2]],
        moment: [values[3], values[4], values[5]],
    })
}

impl LoadArgs {
    fn loads(&self) -> Loads {
        Loads {
            friction: match self.friction {
                FrictionArg::Default => Friction::ServerDefault,
                FrictionArg::On => Friction::On,
                FrictionArg::Off => Friction::Off,
            },
            wrenches: self.wrench.clone(),
        }
    }
}

#[derive(Debug, Args)]
pub struct PayloadArgs {
    /// A model the server serves, by name.
    #[arg(long, value_name = "NAME")]
    pub model: String,
    /// The link the payload is fixed to (`torquectl models --json` lists each model's links).
    #[arg(long, value_name = "LINK")]
    pub link: String,
    /// Remove the link's payload instead.
    #[arg(long, conflicts_with_all = ["mass", "com", "inertia"])]
    pub clear: bool,
    /// Mass (kg).
    #[arg(long, required_unless_present = "clear", allow_hyphen_values = true)]
    pub mass: Option<f64>,
    /// Centre of mass in the link frame (m), default the link origin.
    #[arg(long, value_parser = parse_vector, allow_hyphen_values = true, value_name = "X,Y,Z")]
    pub com: Option<Vector>,
    /// Inertia about the centre of mass in the link's axes (kg·m²): ixx,ixy,ixz,iyy,iyz,izz
    /// (default zero: a point mass).
    #[arg(long, value_parser = parse_vector, allow_hyphen_values = true, value_name = "IXX,IXY,IXZ,IYY,IYZ,IZZ")]
    pub inertia: Option<Vector>,
}

/// The vector given, or n zeros.
fn or_zeros(vector: &Option<Vector>, n: usize) -> Vec<f64> {
    vector
        .as_ref()
        .map_or_else(|| vec![0.0; n], |v| v.0.clone())
}

#[derive(Debug, Args)]
pub struct RneaArgs {
    #[command(flatten)]
    pub at: ModelAt,
    #[command(flatten)]
    pub velocities: Velocities,
    #[command(flatten)]
    pub loads: LoadArgs,
    /// Joint accelerations q̈ (rad/s² or m/s²), same order (default zeros).
    #[arg(long, value_parser = parse_vector, allow_hyphen_values = true, value_name = "A1,A2,..")]
    pub qdd: Option<Vector>,
    /// Print {"joints": [..], "tau": [..]} (full precision) instead of a table.
    #[arg(long)]
    pub json: bool,
}

#[derive(Debug, Args)]
pub struct GravityArgs {
    #[command(flatten)]
    pub at: ModelAt,
    /// Print {"joints": [..], "tau": [..]} (full precision) instead of a table.
    #[arg(long)]
    pub json: bool,
}

#[derive(Debug, Args)]
pub struct FramesArgs {
    #[command(flatten)]
    pub at: ModelAt,
    /// The links, comma-separated (`torquectl models --json` lists a model's links).
    #[arg(long, value_delimiter = ',', required = true, value_name = "LINK,..")]
    pub links: Vec<String>,
    /// Print {"model", "frames": {link: \[{"R", "p"}\]}} (as `eval --op frames`) instead of
    /// text.
    #[arg(long)]
    pub json: bool,
}

#[derive(Debug, Args)]
pub struct JacobianArgs {
    #[command(flatten)]
    pub at: ModelAt,
    /// The link.
    #[arg(long, value_name = "LINK")]
    pub link: String,
    /// The reference frame of the velocity.
    #[arg(long, value_enum, default_value = "local-world-aligned")]
    pub reference: ReferenceArg,
    /// Print {"model", "link", "reference", "J": \[\[6·dof\]\]} (as `eval --op jacobian`)
    /// instead of a table.
    #[arg(long)]
    pub json: bool,
}

#[derive(Debug, Args)]
pub struct ComArgs {
    #[command(flatten)]
    pub at: ModelAt,
    /// Print {"model", "com": \[\[3\]\], "Jcom": \[\[3·dof\]\]} (as `eval --op com`) instead of
    /// text.
    #[arg(long)]
    pub json: bool,
}

/// A Jacobian's reference frame (`--reference`), Pinocchio's `ReferenceFrame`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, clap::ValueEnum)]
pub enum ReferenceArg {
    /// World axes, at the point of the link that coincides with the world origin (WORLD).
    World,
    /// The link's own axes, at its origin (LOCAL).
    Local,
    /// World axes, at the link's origin (LOCAL_WORLD_ALIGNED): the usual end-effector
    /// Jacobian.
    #[default]
    LocalWorldAligned,
}

impl From<ReferenceArg> for Reference {
    fn from(arg: ReferenceArg) -> Reference {
        match arg {
            ReferenceArg::World => Reference::World,
            ReferenceArg::Local => Reference::Local,
            ReferenceArg::LocalWorldAligned => Reference::LocalWorldAligned,
        }
    }
}

/// What `eval` computes (`--op`): an operation of the dynamics, or kinematics.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum EvalOp {
    /// Inverse dynamics τ = M(q) q̈ + C(q, q̇) q̇ + g(q) (RNEA).
    Rnea,
    /// Gravity torques g(q).
    Gravity,
    /// The joint-space mass matrix M(q) (dof × dof; kg·m², kg·m, kg), from q.
    MassMatrix,
    /// Nonlinear effects C(q, q̇) q̇ + g(q) (N·m, N), from q and q̇.
    Nle,
    /// Forward dynamics q̈ = M(q)⁻¹ (τ − C(q, q̇) q̇ − g(q)) (rad/s², m/s²), from q, q̇ and τ.
    Forward,
    /// Placements world_from_link of --links in the world (R, p in m), from q.
    Frames,
    /// The frame Jacobian of --link (6 × dof: linear m/s, angular rad/s per unit of q̇) in
    /// --reference, from q.
    Jacobian,
    /// The centre of mass in the world (m) and its 3 × dof Jacobian, from q.
    Com,
}

impl EvalOp {
    /// The dynamics operation, or `None` for kinematics.
    pub fn dynamics(self) -> Option<Operation> {
        match self {
            EvalOp::Rnea => Some(Operation::InverseDynamics),
            EvalOp::Gravity => Some(Operation::Gravity),
            EvalOp::MassMatrix => Some(Operation::MassMatrix),
            EvalOp::Nle => Some(Operation::NonlinearEffects),
            EvalOp::Forward => Some(Operation::ForwardDynamics),
            EvalOp::Frames | EvalOp::Jacobian | EvalOp::Com => None,
        }
    }
}

#[derive(Debug, Args)]
pub struct MassMatrixArgs {
    #[command(flatten)]
    pub at: ModelAt,
    /// Print {"joints": [..], "M": [[..], ..]} (rows, full precision) instead of a table.
    #[arg(long)]
    pub json: bool,
}

#[derive(Debug, Args)]
pub struct NleArgs {
    #[command(flatten)]
    pub at: ModelAt,
    #[command(flatten)]
    pub velocities: Velocities,
    #[command(flatten)]
    pub loads: LoadArgs,
    /// Print {"joints": [..], "tau": [..]} (full precision) instead of a table.
    #[arg(long)]
    pub json: bool,
}

#[derive(Debug, Args)]
pub struct ForwardArgs {
    #[command(flatten)]
    pub at: ModelAt,
    #[command(flatten)]
    pub velocities: Velocities,
    #[command(flatten)]
    pub loads: LoadArgs,
    /// Joint torques τ (N·m, or N for prismatic joints), same order (default zeros: the robot
    /// falls under gravity).
    #[arg(long, value_parser = parse_vector, allow_hyphen_values = true, value_name = "T1,T2,..")]
    pub tau: Option<Vector>,
    /// Print {"joints": [..], "qdd": [..]} (full precision) instead of a table.
    #[arg(long)]
    pub json: bool,
}

/// The connection options the global flags ask for.
pub fn options(cli: &Cli) -> anyhow::Result<ClientOptions> {
    anyhow::ensure!(
        cli.timeout > 0.0 && cli.timeout.is_finite(),
        "--timeout must be positive"
    );
    anyhow::ensure!(
        cli.wait_for_server >= 0.0 && cli.wait_for_server.is_finite(),
        "--wait-for-server must be 0 or more"
    );
    Ok(ClientOptions {
        timeout: std::time::Duration::from_secs_f64(cli.timeout),
        start_wait: std::time::Duration::from_secs_f64(cli.wait_for_server),
        ..ClientOptions::default()
    })
}

pub fn connect(cli: &Cli) -> anyhow::Result<Client> {
    Ok(Client::connect_with(&cli.instance, options(cli)?)?)
}

/// Prints one configuration's τ (`key` "tau") or q̈ ("qdd"): JSON at full precision, or a
/// table of joint, type, value and unit.
fn print_joint_values(model: &torqued_client::ModelHandle, key: &str, values: &[f64], json: bool) {
    print_values_of(model.info(), model.model_version(), key, values, json);
}

/// [`print_joint_values`] for the model `info` describes, answered with `model_version`.
fn print_values_of(
    info: &torqued_client::CatalogModel,
    model_version: u32,
    key: &str,
    values: &[f64],
    json: bool,
) {
    let names: Vec<&str> = info.joints.iter().map(|j| j.name.as_str()).collect();
    if json {
        let mut document = serde_json::json!({
            "joints": names, key: values, "model_version": model_version
        });
        if info.root_joint != "fixed" {
            // The base's six entries come first in `key`; `joints` names the joints only.
            document["root_joint"] = info.root_joint.as_str().into();
        }
        crate::out!("{document}");
    } else {
        // A free-flyer's rows first (base-linear: N, m/s²; base-angular: N·m, rad/s²).
        let base = info.dof - info.joints.len();
        let joints: Vec<(&str, &str)> = torqued_shared::protocol::FREE_FLYER_DOF_NAMES[..base]
            .iter()
            .enumerate()
            .map(|(k, name)| (*name, if k < 3 { "base-linear" } else { "base-angular" }))
            .chain(
                info.joints
                    .iter()
                    .map(|j| (j.name.as_str(), j.kind.as_str())),
            )
            .collect();
        let table = if key == "qdd" {
            torqued_dynamics::report::acceleration_table(key, &joints, values)
        } else {
            torqued_dynamics::report::joint_table(key, &joints, values)
        };
        crate::out!("{}", table.trim_end());
    }
}

/// Prints M (dof × dof, row-major `mass`): JSON rows at full precision, or a table.
fn print_mass_matrix(info: &torqued_client::CatalogModel, mass: &[f64], json: bool) {
    let n = info.dof;
    let names: Vec<&str> = info.joints.iter().map(|j| j.name.as_str()).collect();
    let rows: Vec<&[f64]> = mass.chunks(n.max(1)).collect();
    if json {
        crate::out!("{}", serde_json::json!({ "joints": names, "M": rows }));
    } else {
        // Columns in the rows' order, numbered; a value that rounds to zero prints as
        // 0 (never -0.000000).
        let labels: Vec<String> = names
            .iter()
            .enumerate()
            .map(|(i, name)| format!("[{i}] {name}"))
            .collect();
        let width = labels.iter().map(|l| l.chars().count()).max().unwrap_or(0);
        crate::out!(
            "M(q) of {}: kg·m² between revolute joints, kg between prismatic ones, \
             kg·m across; columns in the rows' order",
            info.name
        );
        let header: Vec<String> = (0..n)
            .map(|j| format!("{:>12}", format!("[{j}]")))
            .collect();
        crate::out!("{:<width$} {}", "", header.join(" "));
        for (label, row) in labels.iter().zip(&rows) {
            let values: Vec<String> = row
                .iter()
                .map(|v| {
                    let shown = format!("{v:.6}");
                    let shown = if shown
                        .trim_start_matches('-')
                        .bytes()
                        .all(|b| b == b'0' || b == b'.')
                    {
                        "0".to_string()
                    } else {
                        shown
                    };
                    format!("{shown:>12}")
                })
                .collect();
            crate::out!("{label:<width$} {}", values.join(" "));
        }
    }
}

/// The names of q̇'s entries: a free-flyer's six, then the joints.
fn dof_names_of(info: &torqued_client::CatalogModel) -> Vec<String> {
    let base = info.dof - info.joints.len();
    torqued_shared::protocol::FREE_FLYER_DOF_NAMES[..base.min(6)]
        .iter()
        .map(|s| s.to_string())
        .chain(info.joints.iter().map(|j| j.name.clone()))
        .collect()
}

/// Prints the placements of `links` (12 values each: R row-major, p).
fn print_frames(info: &torqued_client::CatalogModel, links: &[&str], out: &[f64], json: bool) {
    if json {
        let what = KinematicsOutput::Frames(links);
        crate::out!("{}", format_kinematics(&info.name, what, info.dof, out));
    } else {
        for (link, values) in links.iter().zip(out.chunks(12)) {
            crate::out!("{link}: p = {} m", row_text(&values[9..]));
            for row in values[..9].chunks(3) {
                crate::out!("  R  {}", row_text(row));
            }
        }
    }
}

/// Prints a frame Jacobian (6 × dof).
fn print_jacobian(
    info: &torqued_client::CatalogModel,
    link: &str,
    reference: Reference,
    jacobian: &[f64],
    json: bool,
) {
    let n = info.dof;
    if json {
        let what = KinematicsOutput::Jacobian {
            link,
            reference: reference.name(),
        };
        crate::out!("{}", format_kinematics(&info.name, what, n, jacobian));
    } else {
        crate::out!(
            "J of {link} ({}), columns in dof order ({}):",
            reference.name(),
            dof_names_of(info).join(", ")
        );
        let rows = ["vx", "vy", "vz", "wx", "wy", "wz"];
        for (name, row) in rows.iter().zip(jacobian.chunks(n.max(1))) {
            crate::out!("  {name}  {}", row_text(row));
        }
    }
}

/// Prints the centre of mass and its Jacobian (3 + 3 × dof values).
fn print_com(info: &torqued_client::CatalogModel, values: &[f64], json: bool) {
    let n = info.dof;
    if json {
        let what = KinematicsOutput::CenterOfMass;
        crate::out!("{}", format_kinematics(&info.name, what, n, values));
    } else {
        crate::out!("com = {} m", row_text(&values[..3]));
        crate::out!(
            "Jcom, columns in dof order ({}):",
            dof_names_of(info).join(", ")
        );
        for (name, row) in ["x", "y", "z"].iter().zip(values[3..].chunks(n.max(1))) {
            crate::out!("  {name}  {}", row_text(row));
        }
    }
}

/// Values on one line, 6 significant digits each.
fn row_text(values: &[f64]) -> String {
    let cells: Vec<String> = values.iter().map(|v| format!("{v:>12.6}")).collect();
    format!("[{}]", cells.join(" "))
}

/// The kinematics query of `eval --op frames|jacobian|com` (`None` for the dynamics).
fn eval_query(
    info: &torqued_client::CatalogModel,
    args: &EvalFiles,
) -> anyhow::Result<Option<KinematicsQuery>> {
    let index = |link: &str| torqued_client::link_index(info, link);
    Ok(Some(match args.op {
        EvalOp::Frames => {
            anyhow::ensure!(
                !args.links.is_empty(),
                "--op frames needs --links LINK,.. (the links whose placements to compute)"
            );
            let links = args
                .links
                .iter()
                .map(|l| index(l))
                .collect::<Result<_, _>>()?;
            KinematicsQuery::Frames(links)
        }
        EvalOp::Jacobian => {
            let link = args
                .link
                .as_deref()
                .ok_or_else(|| anyhow::anyhow!("--op jacobian needs --link LINK"))?;
            KinematicsQuery::Jacobian {
                link: index(link)?,
                reference: args.reference.into(),
            }
        }
        EvalOp::Com => KinematicsQuery::CenterOfMass,
        _ => return Ok(None),
    }))
}

/// Writes the answer to an `eval --op frames|jacobian|com` (`values`: the query's output per
/// configuration) to `--output`.
fn write_kinematics_eval(
    info: &torqued_client::CatalogModel,
    query: &KinematicsQuery,
    args: &EvalFiles,
    values: &[f64],
) -> anyhow::Result<()> {
    let names: Vec<&str>;
    let what = match query {
        KinematicsQuery::Frames(_) => {
            names = args.links.iter().map(String::as_str).collect();
            KinematicsOutput::Frames(&names)
        }
        KinematicsQuery::Jacobian { reference, .. } => KinematicsOutput::Jacobian {
            link: args.link.as_deref().unwrap_or(""),
            reference: reference.name(),
        },
        KinematicsQuery::CenterOfMass => KinematicsOutput::CenterOfMass,
    };
    let out = format_kinematics(&info.name, what, info.dof, values);
    write_output(&args.output, &out).with_context(|| format!("cannot write {}", args.output))
}

pub fn run(cli: Cli) -> anyhow::Result<()> {
    if (!cli.zenoh.is_empty() || cli.zenoh_config.is_some())
        && !matches!(cli.command, Command::Completions { .. })
    {
        return over_zenoh::run(&cli);
    }
    match &cli.command {
        Command::Bench(command) => {
            bench::run(&cli.instance, options(&cli)?, command)?;
        }
        Command::Completions { shell } => {
            use clap::CommandFactory;
            let mut command = Cli::command();
            let mut script = Vec::new();
            clap_complete::generate(*shell, &mut command, "torquectl", &mut script);
            use std::io::Write;
            let mut out = std::io::stdout().lock();
            if let Err(e) = out.write_all(&script).and_then(|_| out.flush()) {
                crate::stdout::exit_on_write_error(&e);
            }
        }
        Command::Wait { seconds } => {
            anyhow::ensure!(
                *seconds >= 0.0 && seconds.is_finite(),
                "--seconds must be 0 or more"
            );
            let client = Client::connect_with(
                &cli.instance,
                ClientOptions {
                    start_wait: std::time::Duration::from_secs_f64(*seconds),
                    ..options(&cli)?
                },
            )?;
            let names: Vec<&str> = client.models().iter().map(|m| m.name.as_str()).collect();
            crate::out!(
                "instance {}: serving {}",
                client.instance(),
                names.join(", ")
            );
        }
        Command::Models { json } => {
            let client = connect(&cli)?;
            let catalog = client.catalog();
            if *json {
                crate::out!("{}", serde_json::to_string_pretty(catalog)?);
            } else {
                crate::out!(
                    "instance {} ({} mode, {} workers, max batch {})",
                    client.instance(),
                    catalog.mode,
                    catalog.workers,
                    catalog.max_batch
                );
                crate::out!(
                    "{:<16} {:>4} {:>10}  joints (dof order)",
                    "model",
                    "dof",
                    "mass [kg]"
                );
                for m in &catalog.models {
                    let joints: Vec<&str> = m.joints.iter().map(|j| j.name.as_str()).collect();
                    crate::out!(
                        "{:<16} {:>4} {:>10.4}  {}",
                        m.name,
                        m.dof,
                        m.total_mass,
                        joints.join(" ")
                    );
                    if m.root_joint == "free-flyer" {
                        crate::out!(
                            "{:<16} free-flyer: q has {} values, [x, y, z, qx, qy, qz, qw] of the \
                             base then the joints; q̇, q̈, τ {}, the base's [linear, angular] \
                             (base frame) first",
                            "",
                            m.nq,
                            m.dof
                        );
                    }
                    crate::out!("{:<16} links: {}", "", m.links.join(", "));
                    // Tool changes since the server started.
                    for p in &m.payloads {
                        crate::out!(
                            "{:<16} payload on {}: {:.4} kg (model version {})",
                            "",
                            p.link,
                            p.mass,
                            m.version
                        );
                    }
                }
            }
        }
        Command::Rnea(args) => {
            let client = connect(&cli)?;
            let model = client.model(&args.at.model)?;
            let n = model.dof();
            let qd = or_zeros(&args.velocities.qd, n);
            let qdd = or_zeros(&args.qdd, n);
            let mut tau = vec![0.0; n];
            model.inverse_dynamics_with(&args.at.q.0, &qd, &qdd, &args.loads.loads(), &mut tau)?;
            print_joint_values(&model, "tau", &tau, args.json);
        }
        Command::Gravity(args) => {
            let client = connect(&cli)?;
            let model = client.model(&args.at.model)?;
            let mut tau = vec![0.0; model.dof()];
            model.gravity(&args.at.q.0, &mut tau)?;
            print_joint_values(&model, "tau", &tau, args.json);
        }
        Command::MassMatrix(args) => {
            let client = connect(&cli)?;
            let model = client.model(&args.at.model)?;
            let n = model.dof();
            let mut mass = vec![0.0; n * n];
            model.mass_matrix(&args.at.q.0, &mut mass)?;
            print_mass_matrix(model.info(), &mass, args.json);
        }
        Command::Nle(args) => {
            let client = connect(&cli)?;
            let model = client.model(&args.at.model)?;
            let n = model.dof();
            let qd = or_zeros(&args.velocities.qd, n);
            let mut tau = vec![0.0; n];
            model.nonlinear_effects_with(&args.at.q.0, &qd, &args.loads.loads(), &mut tau)?;
            print_joint_values(&model, "tau", &tau, args.json);
        }
        Command::Forward(args) => {
            let client = connect(&cli)?;
            let model = client.model(&args.at.model)?;
            let n = model.dof();
            let qd = or_zeros(&args.velocities.qd, n);
            let tau = or_zeros(&args.tau, n);
            let mut qdd = vec![0.0; n];
            model.forward_dynamics_with(&args.at.q.0, &qd, &tau, &args.loads.loads(), &mut qdd)?;
            print_joint_values(&model, "qdd", &qdd, args.json);
        }
        Command::Payload(args) => {
            let client = connect(&cli)?;
            anyhow::ensure!(
                client.catalog().shared_payloads,
                "the server keeps each payload for the client handle that set it, and this \
                 command's handle ends with it: start torqued with --shared-payloads for a \
                 payload every client sees, or set it from the client that uses it \
                 (ModelHandle::set_payload)"
            );
            let model = client.model(&args.model)?;
            let version = if args.clear {
                model.clear_payload(&args.link)?
            } else {
                let com = args.com.as_ref().map_or(vec![0.0; 3], |v| v.0.clone());
                let inertia = args.inertia.as_ref().map_or(vec![0.0; 6], |v| v.0.clone());
                anyhow::ensure!(
                    com.len() == 3,
                    "--com needs 3 values (m), got {}",
                    com.len()
                );
                anyhow::ensure!(
                    inertia.len() == 6,
                    "--inertia needs 6 values (ixx,ixy,ixz,iyy,iyz,izz; kg·m²), got {}",
                    inertia.len()
                );
                model.set_payload(
                    &args.link,
                    Payload {
                        mass: args.mass.unwrap_or(0.0),
                        com: [com[0], com[1], com[2]],
                        inertia: [
                            inertia[0], inertia[1], inertia[2], inertia[3], inertia[4], inertia[5],
                        ],
                    },
                )?
            };
            crate::out!(
                "model {}: payload on {} {} (model version {version})",
                model.name(),
                args.link,
                if args.clear { "removed" } else { "set" }
            );
        }
        Command::Frames(args) => {
            let client = connect(&cli)?;
            let model = client.model(&args.at.model)?;
            let links: Vec<&str> = args.links.iter().map(String::as_str).collect();
            let query = model.frames_query(&links)?;
            let mut out = vec![0.0; query.output_stride(model.dof())];
            model.kinematics(&query, &args.at.q.0, &mut out)?;
            print_frames(model.info(), &links, &out, args.json);
        }
        Command::Jacobian(args) => {
            let client = connect(&cli)?;
            let model = client.model(&args.at.model)?;
            let n = model.dof();
            let reference = Reference::from(args.reference);
            let mut jacobian = vec![0.0; 6 * n];
            model.jacobian(&args.at.q.0, &args.link, reference, &mut jacobian)?;
            print_jacobian(model.info(), &args.link, reference, &jacobian, args.json);
        }
        Command::Com(args) => {
            let client = connect(&cli)?;
            let model = client.model(&args.at.model)?;
            let n = model.dof();
            let (mut com, mut jacobian) = (vec![0.0; 3], vec![0.0; 3 * n]);
            model.center_of_mass(&args.at.q.0, &mut com, &mut jacobian)?;
            print_com(model.info(), &[com, jacobian].concat(), args.json);
        }
        Command::Eval(EvalArgs { model, files: args }) => {
            let text =
                read_input(&args.input).with_context(|| format!("cannot read {}", args.input))?;
            let client = connect(&cli)?;
            let model = client.model(model)?;
            let n = model.dof();
            let joints: Vec<&str> = model.joint_names().collect();
            let root_joint: RootJoint = model.root_joint().parse().map_err(anyhow::Error::msg)?;
            if let Some(query) = eval_query(model.info(), args)? {
                // Kinematics reads q only, as gravity does.
                let op = Operation::Gravity;
                let batch =
                    parse_batch(&text, op, &joints, root_joint).map_err(anyhow::Error::msg)?;
                let mut request = model.kinematics_batch(&query, batch.count)?;
                batch.write_wire(op, model.nq(), n, request.values_mut());
                let response = request.send()?;
                return write_kinematics_eval(model.info(), &query, args, response.as_slice());
            }
            let op = args.op.dynamics().expect("a dynamics operation");
            let batch = parse_batch(&text, op, &joints, root_joint).map_err(anyhow::Error::msg)?;
            let mut request = model.batch(wire_operation(op), batch.count)?;
            // Written in place (the loan is zeroed first, then every value overwritten).
            batch.write_wire(op, model.nq(), n, request.values_mut());
            let response = request.send()?;
            let out = format_output(
                model.name(),
                joints,
                root_joint,
                op,
                response.as_slice(),
                batch.columns.as_deref(),
            );
            write_output(&args.output, &out)
                .with_context(|| format!("cannot write {}", args.output))?;
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use clap::CommandFactory;

    use super::Cli;

    /// Every argument of every subcommand says what it is.
    #[test]
    fn every_flag_of_every_subcommand_has_help() {
        let undocumented = torqued_tests::undocumented_arguments(&Cli::command());
        assert!(undocumented.is_empty(), "undocumented: {undocumented:?}");
    }

    /// Every example in a help text parses as the command line it shows.
    #[test]
    fn every_example_in_the_help_parses() {
        use clap::Parser;
        let examples = torqued_tests::help_examples(&Cli::command());
        assert!(examples.len() >= 10, "{examples:?}");
        for words in examples {
            if let Err(e) = Cli::try_parse_from(&words) {
                panic!("{}: {e}", words.join(" "));
            }
        }
    }
}
