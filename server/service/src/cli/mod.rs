//! The `torqued` command line.

pub mod bench;
pub mod eval;
pub mod inspect;
pub mod stdout;

use clap::{Args, Parser, Subcommand};

use torqued_dynamics::model::source::{load_model, LoadOptions};
use torqued_dynamics::model::urdf::UrdfOptions;
use torqued_dynamics::model::{
    BuildOptions, DofOrder, Model, ModelError, RootJoint, TriangleInequality,
};
use torqued_dynamics::{KernelChoice, Operation};
use torqued_server::config::{Mode, Overrides, Settings};

pub const INSTANCE_ENV: &str = "TORQUED_INSTANCE";

/// torqued: a robot-dynamics server. Holds robot models in memory and answers inverse dynamics,
/// gravity, mass matrix, nonlinear effects and forward dynamics requests (one configuration or
/// batches) from other processes over iceoryx2 shared memory.
///
/// Run without a subcommand to serve every built-in model. Models are named by a built-in name
/// (`torqued models`), a file path (.urdf, DH table .toml/.json), or NAME=PATH.
///
/// Units are SI throughout: q in rad (revolute) or m (prismatic), q̇ in rad/s or m/s, q̈ in
/// rad/s² or m/s², τ in N·m (N for prismatic joints), masses in kg, lengths in m. The dofs of
/// a URDF model are in Pinocchio's order — depth-first over the tree, sibling joints sorted by
/// name byte-wise — unless --dof-order file is given. DH tables follow roboticstoolbox: a row's
/// offset is added to its joint variable (θ for R rows, d for P rows).
#[derive(Debug, Parser)]
#[command(
    name = "torqued",
    version,
    subcommand_negates_reqs = true,
    after_help = EXAMPLES
)]
pub struct Cli {
    /// Isolated iceoryx2 instance to serve on (services, shared memory and sockets are
    /// prefixed by it), so that several servers or test runs never collide. Its root
    /// directory is `$XDG_RUNTIME_DIR/torqued/<instance>`, or `/tmp/torqued-<uid>/<instance>`
    /// without XDG_RUNTIME_DIR (clients look in the same place); every directory on that path
    /// must be owned by root or this user, writable by no one else unless sticky, and no
    /// symbolic link, or the server refuses to start, naming it.
    #[arg(long, global = true, env = INSTANCE_ENV, default_value = "torqued")]
    pub instance: String,

    #[command(subcommand)]
    pub command: Option<Command>,

    #[command(flatten)]
    pub serve: ServeArgs,
}

const EXAMPLES: &str = "Examples:
  torqued                                    serve every built-in model (instance \"torqued\")
  torqued --model arm=examples/two_link_arm.urdf --mode spin   (a core busy, lowest latency)
  torqued inspect --model panda
  torqued eval --model panda --input examples/panda_rnea.json
  torqued bench --model panda --batch 4096 --kernel simd --threads 2";

#[derive(Debug, Subcommand)]
pub enum Command {
    /// Serve models to other processes (the default).
    #[command(
        after_help = "Examples:\n  torqued serve --model panda --model arm=examples/two_link_arm.urdf\n  torqued serve --mode spin --workers 2 --max-clients 16"
    )]
    Serve(ServeArgs),
    /// List the built-in models.
    #[command(after_help = "Example:\n  torqued models")]
    Models(ModelsArgs),
    /// Print a model's degrees of freedom, joints, limits and mass.
    #[command(
        after_help = "Examples:\n  torqued inspect --model panda\n  torqued inspect --model examples/two_link_arm.urdf --mimic-independent"
    )]
    Inspect(inspect::InspectArgs),
    /// Evaluate a JSON batch in this process (no server needed).
    #[command(
        after_help = "Examples:\n  torqued eval --model panda --input examples/panda_rnea.json\n  torqued eval --model examples/two_link_arm.urdf --op gravity --input examples/two_link_arm_named.json"
    )]
    Eval(eval::EvalArgs),
    /// Time the dynamics kernels in this process.
    #[command(
        after_help = "Examples:\n  torqued bench --model panda --op forward --batch 1 --threads 1\n  torqued bench --model panda --batch 4096 --kernel simd --threads 2 --json"
    )]
    Bench(bench::BenchArgs),
    /// Clean up what dead processes left on the instance (iceoryx2 nodes, shared memory, the
    /// root directory), and remove the instance's files if nothing uses it any more.
    #[command(
        after_help = "Example (after a server or clients were killed):\n  torqued --instance torqued cleanup"
    )]
    Cleanup,
    /// Print a shell completion script (bash, zsh, fish, elvish, powershell) to standard output.
    #[command(
        after_help = "Example:\n  torqued completions bash > ~/.local/share/bash-completion/completions/torqued"
    )]
    Completions {
        /// The shell to complete for.
        #[arg(value_enum)]
        shell: clap_complete::Shell,
    },
}

#[derive(Debug, Clone, Args, Default)]
pub struct ServeArgs {
    /// Model to serve (repeatable): built-in name, path, or NAME=PATH. Default: all built-ins.
    #[arg(long = "model", value_name = "M")]
    pub models: Vec<String>,
    /// TOML file with the same settings (`models = [..]`, `mode`, `workers`, ...); flags win.
    #[arg(long, value_name = "FILE")]
    pub config: Option<std::path::PathBuf>,
    /// wait (default): sleep on iceoryx2 events, ~0% CPU when idle, a wake-up per request;
    /// spin: busy-poll a core at 100%, idle or not, for the lowest latency (control loops).
    #[arg(long, value_enum)]
    pub mode: Option<ModeArg>,
    /// Threads that evaluate large batches, the service thread included (default: available
    /// cores). The service thread works on large batches in small chunks between requests
    /// (not under --realtime-priority: then the other threads evaluate them).
    #[arg(long, value_name = "N")]
    pub workers: Option<usize>,
    /// Largest batch (configurations per request) the server accepts (default 1048576).
    #[arg(long, value_name = "N")]
    pub max_batch: Option<usize>,
    /// Client handles served at once (default 64, at most 1024); one process may hold a
    /// quarter of them. Each handle costs the server a response segment of 16 slots of the
    /// largest response (`--max-batch` × the model's largest answer): address space in
    /// /dev/shm, of which only the pages written become memory. A client past the limit is
    /// refused with "instance full: N of N clients".
    #[arg(long, value_name = "N")]
    pub max_clients: Option<usize>,
    /// Pin the service thread to core 0 and worker w to core w.
    #[arg(long)]
    pub pin_cores: bool,
    /// Let this group (name or id) into the instance's root directory and the directory of
    /// instances above it (mode 770, see --instance); without it they are owner-only (700).
    #[arg(long, value_name = "GROUP")]
    pub group: Option<String>,
    /// Shared memory (MiB) the instance may hold in /dev/shm, every request, response and
    /// connection of every client together (default 4096). Above it, or when /dev/shm itself
    /// is nearly full, a large response is answered with status 10 (out of memory: retry
    /// later or with a smaller batch) instead of being written.
    #[arg(long, value_name = "MIB")]
    pub max_shared_memory_mib: Option<u64>,
    /// Run the service thread (not the workers) under SCHED_FIFO at this priority (1–99), and
    /// the attacher thread (clients coming and going) one below it, so that ordinary processes
    /// never keep them from a core: for control loops that run under SCHED_FIFO themselves.
    /// Needs root, CAP_SYS_NICE or `ulimit -r`. The workers (ordinary threads) then evaluate
    /// the large batches, never the service thread. With `--mode spin` it is refused unless
    /// the kernel's real-time throttling is off (`kernel.sched_rt_runtime_us = -1`): the
    /// kernel stops a real-time thread that never sleeps for the rest of every period (50 ms
    /// of every second by default).
    #[arg(long, value_name = "PRIORITY", value_parser = clap::value_parser!(u8).range(1..=99))]
    pub realtime_priority: Option<u8>,
    /// Let a payload change (a client's set-payload request, `torquectl payload`) apply to
    /// every client of the model: the served model is replaced and its version in the catalog
    /// bumped, and each change is logged with the client that made it. Without it (the
    /// default) a payload applies to the requests of the handle that set it only, and no
    /// other client's answers change. Config key `shared_payloads = true`.
    #[arg(long)]
    pub shared_payloads: bool,
    /// The root joint of the model served as NAME (repeatable): NAME=free-flyer floats its
    /// base (q = [x, y, z, qx, qy, qz, qw | joints], q̇ and τ with the base's 6 first, in
    /// Pinocchio's layout), NAME=fixed welds it (the default). Config key
    /// `[models.NAME] path = "…", root_joint = "free-flyer"`.
    #[arg(long = "root-joint", value_name = "NAME=KIND", value_parser = parse_named_root_joint)]
    pub root_joints: Vec<(String, RootJoint)>,
    /// Also serve over Zenoh, for clients on other hosts, listening on this endpoint
    /// (repeatable), e.g. `tcp/0.0.0.0:7447`. Off unless an endpoint or --zenoh-config is
    /// given: nothing listens otherwise. Multicast scouting stays off unless the Zenoh
    /// configuration turns it on. Config key `[zenoh] listen = ["tcp/…"]`
    #[arg(long = "zenoh-listen", value_name = "ENDPOINT")]
    pub zenoh_listen: Vec<String>,
    /// Join a Zenoh router or peer at this endpoint (repeatable). Config key
    /// `[zenoh] connect = [..]`
    #[arg(long = "zenoh-connect", value_name = "ENDPOINT")]
    pub zenoh_connect: Vec<String>,
    /// A Zenoh JSON5 configuration (TLS, access control, scouting), read first; the
    /// endpoints of --zenoh-listen and --zenoh-connect are set over it. Config key
    /// `[zenoh] config = "FILE"`
    #[arg(long = "zenoh-config", value_name = "FILE")]
    pub zenoh_config: Option<std::path::PathBuf>,
    /// The fleet this server joins over Zenoh (default `default`): clients of the same fleet
    /// split their batches across its servers, whatever their iceoryx2 --instance. Config
    /// key `[zenoh] fleet = "NAME"`
    #[arg(long = "zenoh-fleet", value_name = "NAME")]
    pub zenoh_fleet: Option<String>,
    #[command(flatten)]
    pub load: ModelLoadArgs,
}

/// How the server waits for requests (`--mode`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum ModeArg {
    /// Busy-poll for requests: lowest latency, one core at 100%.
    Spin,
    /// Sleep on iceoryx2 events between requests: ~0% CPU when idle, a wake-up per request.
    Wait,
}

impl From<ModeArg> for Mode {
    fn from(arg: ModeArg) -> Mode {
        match arg {
            ModeArg::Spin => Mode::Spin,
            ModeArg::Wait => Mode::Wait,
        }
    }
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

impl From<ReferenceArg> for torqued_dynamics::algorithm::kinematics::Reference {
    fn from(arg: ReferenceArg) -> Self {
        use torqued_dynamics::algorithm::kinematics::Reference;
        match arg {
            ReferenceArg::World => Reference::World,
            ReferenceArg::Local => Reference::Local,
            ReferenceArg::LocalWorldAligned => Reference::LocalWorldAligned,
        }
    }
}

/// Which kernel evaluates a batch (`--kernel`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum KernelArg {
    /// One configuration at a time.
    Scalar,
    /// Lanes across configurations.
    Simd,
    /// SIMD for batches of at least one lane block, scalar otherwise.
    Auto,
}

impl From<KernelArg> for KernelChoice {
    fn from(arg: KernelArg) -> KernelChoice {
        match arg {
            KernelArg::Scalar => KernelChoice::Scalar,
            KernelArg::Simd => KernelChoice::Simd,
            KernelArg::Auto => KernelChoice::Auto,
        }
    }
}

/// The order of the degrees of freedom of URDF models (`--dof-order`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, clap::ValueEnum)]
pub enum DofOrderArg {
    /// Depth-first, sibling joints sorted by name byte-wise: Pinocchio's, KDL's and ROS
    /// tools' order.
    #[default]
    Pinocchio,
    /// Depth-first, sibling joints in the order the URDF file declares them.
    File,
}

impl From<DofOrderArg> for DofOrder {
    fn from(arg: DofOrderArg) -> DofOrder {
        match arg {
            DofOrderArg::Pinocchio => DofOrder::Pinocchio,
            DofOrderArg::File => DofOrder::File,
        }
    }
}

#[derive(Debug, Clone, Copy, Args, Default)]
pub struct ModelLoadArgs {
    /// Treat URDF `<mimic>` joints as independent degrees of freedom instead of refusing them.
    #[arg(long)]
    pub mimic_independent: bool,
    /// Order of the degrees of freedom of URDF models, i.e. of every q, q̇, q̈ and τ vector.
    /// The default is Pinocchio's: depth-first over the tree, sibling joints sorted by name.
    #[arg(long, value_enum, value_name = "ORDER")]
    pub dof_order: Option<DofOrderArg>,
    /// Load links whose inertia breaks the triangle inequality (Ixx + Iyy ≥ Izz, … on the
    /// principal moments) with a warning instead of refusing them.
    #[arg(long)]
    pub allow_nonphysical_inertia: bool,
    /// Include each joint's armature (reflected rotor inertia G²·Jm from a DH table's `Jm`
    /// and `G` columns): added to the mass matrix's diagonal and, times q̈, to τ. Off by
    /// default (rigid bodies only).
    #[arg(long)]
    pub armature: bool,
    /// Include joint friction (URDF `<dynamics damping friction>`; a DH table's `B` and `Tc`,
    /// referred to the joint as G²·B and |G|·Tc): τ gains viscous · q̇ plus the Coulomb term
    /// of q̇'s sign (none at rest), the torque that overcomes it. Off by default; a request
    /// can switch it on or off for itself (protocol `friction`, torquectl `--friction`).
    #[arg(long)]
    pub friction: bool,
}

/// `--root-joint` of the commands that load one model in this process (`eval`, `inspect`,
/// `bench`).
#[derive(Debug, Clone, Copy, Args, Default)]
pub struct RootJointArgs {
    /// How the root link is joined to the world. fixed (default): welded. free-flyer: a
    /// floating base in Pinocchio's layout: q = [x, y, z, qx, qy, qz, qw | joints] (base
    /// position in the world, m; unit quaternion world_from_base, scalar last), q̇, q̈ and τ
    /// = [linear, angular of the base in the base frame (m/s, rad/s; N, N·m) | joints].
    #[arg(long, value_enum, value_name = "KIND", default_value = "fixed")]
    pub root_joint: RootJointArg,
}

/// A root joint on the command line.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, clap::ValueEnum)]
pub enum RootJointArg {
    /// The root link welded to the world.
    #[default]
    Fixed,
    /// A floating base (Pinocchio's JointModelFreeFlyer).
    FreeFlyer,
}

impl From<RootJointArg> for RootJoint {
    fn from(arg: RootJointArg) -> RootJoint {
        match arg {
            RootJointArg::Fixed => RootJoint::Fixed,
            RootJointArg::FreeFlyer => RootJoint::FreeFlyer,
        }
    }
}

/// `--root-joint NAME=KIND` of `serve`.
fn parse_named_root_joint(text: &str) -> Result<(String, RootJoint), String> {
    let (name, kind) = text.split_once('=').ok_or_else(|| {
        format!("'{text}': expected NAME=KIND (e.g. solo12=free-flyer), KIND fixed or free-flyer")
    })?;
    if name.is_empty() {
        return Err(format!("'{text}': the model name is empty"));
    }
    Ok((name.to_string(), kind.parse()?))
}

impl ModelLoadArgs {
    /// Loads `spec` (a built-in name, a model file or NAME=PATH) with these options and the
    /// root joint `root_joint`.
    pub fn load_as(self, spec: &str, root_joint: RootJointArgs) -> Result<Model, ModelError> {
        let mut options = self.options();
        options.build.root_joint = root_joint.root_joint.into();
        load_model(spec, options)
    }

    pub fn options(self) -> LoadOptions {
        LoadOptions {
            urdf: UrdfOptions {
                mimic_as_independent: self.mimic_independent,
            },
            build: BuildOptions {
                dof_order: self.dof_order.unwrap_or_default().into(),
                triangle_inequality: if self.allow_nonphysical_inertia {
                    TriangleInequality::Warn
                } else {
                    TriangleInequality::Enforce
                },
                armature: self.armature,
                friction: self.friction,
                root_joint: RootJoint::Fixed,
            },
        }
    }
}

/// `torqued serve`: the command line's choices resolved into settings, then the service.
pub fn serve(instance: &str, args: &ServeArgs) -> anyhow::Result<()> {
    let settings = Settings::resolve(&Overrides {
        models: args.models.clone(),
        root_joints: args.root_joints.clone(),
        config: args.config.clone(),
        mode: args.mode.map(Mode::from),
        workers: args.workers,
        max_batch: args.max_batch,
        max_clients: args.max_clients,
        pin_cores: args.pin_cores,
        mimic_independent: args.load.mimic_independent,
        dof_order: args.load.dof_order.map(DofOrder::from),
        allow_nonphysical_inertia: args.load.allow_nonphysical_inertia,
        armature: args.load.armature,
        friction: args.load.friction,
        group: args.group.clone(),
        max_shared_memory_mib: args.max_shared_memory_mib,
        realtime_priority: args.realtime_priority,
        shared_payloads: args.shared_payloads,
        zenoh_listen: args.zenoh_listen.clone(),
        zenoh_connect: args.zenoh_connect.clone(),
        zenoh_config: args.zenoh_config.clone(),
        zenoh_fleet: args.zenoh_fleet.clone(),
    })?;
    torqued_server::service::run(instance, &settings)
}

/// `torqued cleanup`.
pub fn cleanup(instance: &str) -> anyhow::Result<()> {
    // Bounded: iceoryx2's clean-up of a dead node can wait on a half-made file, which the
    // sweeper removes within about 1.2 s; past 4 s what is left is reported, never waited on.
    let removal = torqued_server::leftovers::cleanup(instance, std::time::Duration::from_secs(4))?;
    if removal.live_nodes > 0 {
        crate::out!(
            "instance '{instance}': {} live process(es) use it; dead ones cleaned up, nothing removed",
            removal.live_nodes
        );
    } else if removal.removed.is_empty() {
        crate::out!("instance '{instance}': nothing to clean up");
    } else {
        crate::out!("instance '{instance}': removed");
        for path in &removal.removed {
            crate::out!("  {path}");
        }
    }
    Ok(())
}

#[derive(Debug, Args)]
pub struct ModelsArgs {
    /// Print JSON instead of a table.
    #[arg(long)]
    pub json: bool,
}

/// `torqued models`.
pub fn run_models(args: &ModelsArgs) -> anyhow::Result<()> {
    use torqued_dynamics::model::builtin::{builtin, default_model_names};
    use torqued_dynamics::model::info::ModelSummary;
    let mut summaries = Vec::new();
    for name in default_model_names() {
        let model = builtin(name, BuildOptions::default()).expect("listed built-in exists")?;
        summaries.push(ModelSummary::of(&model));
    }
    if args.json {
        let list: Vec<serde_json::Value> = summaries
            .iter()
            .map(|s| {
                serde_json::json!({
                    "name": s.name,
                    "dof": s.dof,
                    "total_mass": s.total_mass,
                    "joints": s.joints.iter().map(|j| j.name.as_str()).collect::<Vec<_>>(),
                })
            })
            .collect();
        crate::out!("{}", serde_json::to_string_pretty(&list)?);
    } else {
        crate::out!("{:<16} {:>4} {:>10}", "model", "dof", "mass [kg]");
        for s in &summaries {
            crate::out!("{:<16} {:>4} {:>10.4}", s.name, s.dof, s.total_mass);
        }
        crate::out!(
            "{:<16} {:>4}  synthetic N-link revolute chain, N = 1..{}",
            "chain<N>",
            "N",
            torqued_dynamics::model::builtin::MAX_CHAIN_LINKS
        );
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

    /// A subcommand lists the flags it reads, not those of loading models.
    #[test]
    fn cleanup_takes_no_model_flags_and_the_loading_subcommands_do() {
        let mut command = Cli::command();
        let cleanup = command.find_subcommand_mut("cleanup").unwrap();
        let help = cleanup.render_long_help().to_string();
        for flag in [
            "--armature",
            "--friction",
            "--mimic-independent",
            "--dof-order",
        ] {
            assert!(!help.contains(flag), "cleanup --help lists {flag}:\n{help}");
        }
        for name in ["serve", "inspect", "eval", "bench"] {
            let sub = command.find_subcommand_mut(name).unwrap();
            let help = sub.render_long_help().to_string();
            assert!(help.contains("--mimic-independent"), "{name}: {help}");
        }
        let help = command.render_long_help().to_string();
        assert!(help.contains("--armature"), "{help}");
    }
}
