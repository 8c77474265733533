//! Server settings: command-line choices over an optional TOML file over defaults. Plain data:
//! the command line (clap) lives in the binary and hands its choices over as [`Overrides`].

use std::path::{Path, PathBuf};
use std::time::Duration;

use anyhow::Context;
use serde::Deserialize;
use torqued_dynamics::model::builtin::default_model_names;
use torqued_dynamics::model::source::LoadOptions;
use torqued_dynamics::model::urdf::UrdfOptions;
use torqued_dynamics::model::{BuildOptions, DofOrder, RootJoint, TriangleInequality};

/// Default largest batch a request may carry.
pub const DEFAULT_MAX_BATCH: usize = 1 << 20;

/// Default of `--max-shared-memory-mib`.
pub const DEFAULT_MAX_SHARED_MEMORY_MIB: u64 = 4096;
/// Largest `--max-clients`: each handle's response segment is sized for the largest batch
/// (sparse: only pages written are memory), and iceoryx2 walks every port of a service when a
/// client comes or goes.
pub const MAX_MAX_CLIENTS: usize = 1024;

/// Default of [`Settings::housekeeping_period`].
pub const DEFAULT_HOUSEKEEPING: Duration = Duration::from_millis(200);

/// How the server waits for requests.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Mode {
    /// Busy-poll for requests: lowest latency, one core at 100% even when idle (for control
    /// loops; ask for it).
    Spin,
    /// Sleep on iceoryx2 events between requests: ~0% CPU when idle, a wake-up per request.
    /// The default, so that a server left running takes no core from anything else.
    #[default]
    Wait,
}

impl Mode {
    /// `spin` or `wait`.
    pub fn name(self) -> &'static str {
        match self {
            Mode::Spin => "spin",
            Mode::Wait => "wait",
        }
    }
}

/// The dof order as the config file spells it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum DofOrderSetting {
    /// Pinocchio's order (the default).
    Pinocchio,
    /// The file's order.
    File,
}

impl From<DofOrderSetting> for DofOrder {
    fn from(setting: DofOrderSetting) -> DofOrder {
        match setting {
            DofOrderSetting::Pinocchio => DofOrder::Pinocchio,
            DofOrderSetting::File => DofOrder::File,
        }
    }
}

/// The config file's `models`: a list of specifications (built-in names, paths, NAME=PATH), or
/// a table of named models, `[models.NAME] path = "…"` with per-model settings.
#[derive(Debug, Deserialize)]
#[serde(untagged)]
pub enum ModelsSetting {
    /// `models = ["panda", "arm=/path/arm.urdf"]`.
    List(Vec<String>),
    /// `[models.NAME] path = "…", root_joint = "free-flyer"`.
    Table(std::collections::BTreeMap<String, ModelEntry>),
}

/// One model of the config file's `[models.NAME]` table.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ModelEntry {
    /// A built-in name or a model file.
    pub path: String,
    /// `fixed` (default) or `free-flyer`.
    pub root_joint: Option<String>,
}

/// A model to serve: its specification (built-in name, path or NAME=PATH) and its root joint
/// where one was chosen for it.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ModelChoice {
    /// Built-in name, path or NAME=PATH.
    pub spec: String,
    /// The root joint chosen for this model (`None`: fixed, unless `--root-joint` names it).
    pub root_joint: Option<RootJoint>,
}

/// The `--config` file. Unknown keys are errors that name them.
#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ConfigFile {
    /// Models to serve: built-in names, paths or NAME=PATH, or a `[models.NAME]` table.
    pub models: Option<ModelsSetting>,
    /// `spin` or `wait`.
    pub mode: Option<Mode>,
    /// Threads that evaluate large batches, the service thread included.
    pub workers: Option<usize>,
    /// Largest batch a request may carry.
    pub max_batch: Option<usize>,
    /// Client handles served at once.
    pub max_clients: Option<usize>,
    /// Treat URDF mimic joints as independent dofs.
    pub mimic_independent: Option<bool>,
    /// "pinocchio" (default) or "file": the order of URDF models' degrees of freedom.
    pub dof_order: Option<DofOrderSetting>,
    /// Load inertias that break the triangle inequality, with warnings.
    pub allow_nonphysical_inertia: Option<bool>,
    /// Include DH tables' armature (G²·Jm) in M and τ.
    pub armature: Option<bool>,
    /// Include joint friction in τ.
    pub friction: Option<bool>,
    /// How often the server cleans up after crashed clients, in milliseconds.
    pub housekeeping_ms: Option<u64>,
    /// Pin the service thread and the workers to cores.
    pub pin_cores: Option<bool>,
    /// A group (name or id) let into the instance's root directory.
    pub group: Option<String>,
    /// Shared memory (MiB) the instance may hold before large responses are refused.
    pub max_shared_memory_mib: Option<u64>,
    /// SCHED_FIFO priority (1–99) of the service thread.
    pub realtime_priority: Option<u8>,
    /// A payload change applies to every client, not only to the handle that made it.
    pub shared_payloads: Option<bool>,
    /// `[zenoh] listen = ["tcp/…"], connect = [..], config = "FILE", fleet = "NAME"`.
    pub zenoh: Option<ZenohFile>,
}

/// The config file's `[zenoh]` table: the keys of the `--zenoh-*` flags.
#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ZenohFile {
    /// Endpoints to listen on (`zenoh.listen`).
    pub listen: Option<Vec<String>>,
    /// Routers or peers to join (`zenoh.connect`).
    pub connect: Option<Vec<String>>,
    /// A Zenoh JSON5 configuration file (`zenoh.config`).
    pub config: Option<PathBuf>,
    /// The fleet (`zenoh.fleet`).
    pub fleet: Option<String>,
}

/// Serving over Zenoh as well as iceoryx2 (`None` in [`Settings::zenoh`]: not at all).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ZenohSettings {
    /// Endpoints to listen on, e.g. `tcp/127.0.0.1:7447`.
    pub listen: Vec<String>,
    /// Routers or peers to join.
    pub connect: Vec<String>,
    /// A Zenoh JSON5 configuration file, read first; the endpoints above are added to it.
    pub config: Option<PathBuf>,
    /// The fleet's name: the second segment of every key.
    pub fleet: String,
}

impl ConfigFile {
    /// Reads and parses a config file.
    pub fn read(path: &Path) -> anyhow::Result<ConfigFile> {
        let text = std::fs::read_to_string(path)
            .with_context(|| format!("cannot read config {}", path.display()))?;
        toml::from_str(&text).with_context(|| format!("config {}", path.display()))
    }
}

/// What the command line chose; `None`/`false`/empty leave the choice to the file or the
/// default.
#[derive(Debug, Clone, Default)]
pub struct Overrides {
    /// `--model` (repeatable).
    pub models: Vec<String>,
    /// `--root-joint NAME=KIND` (repeatable): the root joint of the model served as NAME.
    pub root_joints: Vec<(String, RootJoint)>,
    /// `--config`.
    pub config: Option<PathBuf>,
    /// `--mode`.
    pub mode: Option<Mode>,
    /// `--workers`.
    pub workers: Option<usize>,
    /// `--max-batch`.
    pub max_batch: Option<usize>,
    /// `--max-clients`.
    pub max_clients: Option<usize>,
    /// `--pin-cores`.
    pub pin_cores: bool,
    /// `--mimic-independent`.
    pub mimic_independent: bool,
    /// `--dof-order`.
    pub dof_order: Option<DofOrder>,
    /// `--allow-nonphysical-inertia`.
    pub allow_nonphysical_inertia: bool,
    /// `--armature`.
    pub armature: bool,
    /// `--friction`.
    pub friction: bool,
    /// `--group`.
    pub group: Option<String>,
    /// `--max-shared-memory-mib`.
    pub max_shared_memory_mib: Option<u64>,
    /// `--realtime-priority`.
    pub realtime_priority: Option<u8>,
    /// `--shared-payloads`.
    pub shared_payloads: bool,
    /// `--zenoh-listen` (repeatable).
    pub zenoh_listen: Vec<String>,
    /// `--zenoh-connect` (repeatable).
    pub zenoh_connect: Vec<String>,
    /// `--zenoh-config`.
    pub zenoh_config: Option<PathBuf>,
    /// `--zenoh-fleet`.
    pub zenoh_fleet: Option<String>,
}

/// Resolved settings of `torqued serve`.
#[derive(Debug, Clone)]
pub struct Settings {
    /// The models: specifications (built-in names, paths or NAME=PATH) and root joints.
    pub models: Vec<ModelChoice>,
    /// `--root-joint NAME=KIND`: root joints by served name, over the config file's.
    pub root_joints: Vec<(String, RootJoint)>,
    /// How the server waits for requests.
    pub mode: Mode,
    /// Threads that evaluate large batches, the service thread included.
    pub workers: usize,
    /// Largest batch a request may carry.
    pub max_batch: usize,
    /// Client handles served at once, and the sizes of the services that follow.
    pub capacity: torqued_shared::services::Capacity,
    /// How model files are read and built.
    pub load: LoadOptions,
    /// How often the idle server cleans up resources of crashed clients.
    pub housekeeping_period: Duration,
    /// Pin the service thread and the workers to cores.
    pub pin_cores: bool,
    /// The group id let into the instance's root directory (owner only without).
    pub group: Option<u32>,
    /// Shared memory (bytes, resident in /dev/shm, every file of the instance together) above
    /// which a large response is answered `OutOfMemory` instead of written.
    pub max_shared_memory: u64,
    /// SCHED_FIFO priority of the service thread (ordinary scheduling without).
    pub realtime_priority: Option<u8>,
    /// Whether a payload change applies to every client of the model (replacing the served
    /// model and bumping its version) instead of to the handle that made it only.
    pub shared_payloads: bool,
    /// Serving over Zenoh as well (`None`: iceoryx2 only, nothing listens).
    pub zenoh: Option<ZenohSettings>,
}

impl Settings {
    /// The command line's choices over the config file's over the defaults.
    pub fn resolve(choices: &Overrides) -> anyhow::Result<Settings> {
        let file = match &choices.config {
            Some(path) => ConfigFile::read(path)?,
            None => ConfigFile::default(),
        };
        let listed = |specs: Vec<String>| -> Vec<ModelChoice> {
            specs
                .into_iter()
                .map(|spec| ModelChoice {
                    spec,
                    root_joint: None,
                })
                .collect()
        };
        let models = if !choices.models.is_empty() {
            listed(choices.models.clone())
        } else {
            match file.models {
                Some(ModelsSetting::List(specs)) => listed(specs),
                Some(ModelsSetting::Table(table)) => table
                    .into_iter()
                    .map(|(name, entry)| {
                        let root_joint = entry
                            .root_joint
                            .map(|kind| kind.parse::<RootJoint>())
                            .transpose()
                            .map_err(|e| anyhow::anyhow!("[models.{name}] root_joint: {e}"))?;
                        Ok(ModelChoice {
                            spec: format!("{name}={}", entry.path),
                            root_joint,
                        })
                    })
                    .collect::<anyhow::Result<_>>()?,
                None => listed(
                    default_model_names()
                        .iter()
                        .map(|s| s.to_string())
                        .collect(),
                ),
            }
        };
        anyhow::ensure!(!models.is_empty(), "no model to serve");
        let workers = choices.workers.or(file.workers).unwrap_or_else(|| {
            std::thread::available_parallelism()
                .map(|n| n.get())
                .unwrap_or(1)
        });
        anyhow::ensure!(workers >= 1, "--workers must be at least 1");
        let max_batch = choices
            .max_batch
            .or(file.max_batch)
            .unwrap_or(DEFAULT_MAX_BATCH);
        anyhow::ensure!(
            (1..=u32::MAX as usize).contains(&max_batch),
            "--max-batch must be between 1 and {}",
            u32::MAX
        );
        let max_clients = choices
            .max_clients
            .or(file.max_clients)
            .unwrap_or(torqued_shared::services::DEFAULT_MAX_CLIENTS);
        anyhow::ensure!(
            (1..=MAX_MAX_CLIENTS).contains(&max_clients),
            "--max-clients must be between 1 and {MAX_MAX_CLIENTS} (got {max_clients})"
        );
        let max_shared_memory_mib = choices
            .max_shared_memory_mib
            .or(file.max_shared_memory_mib)
            .unwrap_or(DEFAULT_MAX_SHARED_MEMORY_MIB);
        anyhow::ensure!(
            (64..=1 << 30).contains(&max_shared_memory_mib),
            "--max-shared-memory-mib must be between 64 and {} (got {max_shared_memory_mib})",
            1u64 << 30
        );
        let allow_nonphysical =
            choices.allow_nonphysical_inertia || file.allow_nonphysical_inertia.unwrap_or(false);
        Ok(Settings {
            models,
            root_joints: choices.root_joints.clone(),
            mode: choices.mode.or(file.mode).unwrap_or_default(),
            workers,
            max_batch,
            capacity: torqued_shared::services::Capacity { max_clients },
            load: LoadOptions {
                urdf: UrdfOptions {
                    mimic_as_independent: choices.mimic_independent
                        || file.mimic_independent.unwrap_or(false),
                },
                build: BuildOptions {
                    dof_order: choices
                        .dof_order
                        .or(file.dof_order.map(DofOrder::from))
                        .unwrap_or_default(),
                    triangle_inequality: if allow_nonphysical {
                        TriangleInequality::Warn
                    } else {
                        TriangleInequality::Enforce
                    },
                    armature: choices.armature || file.armature.unwrap_or(false),
                    friction: choices.friction || file.friction.unwrap_or(false),
                    root_joint: RootJoint::Fixed,
                },
            },
            housekeeping_period: file
                .housekeeping_ms
                .map(Duration::from_millis)
                .unwrap_or(DEFAULT_HOUSEKEEPING),
            pin_cores: choices.pin_cores || file.pin_cores.unwrap_or(false),
            group: choices
                .group
                .clone()
                .or(file.group)
                .map(|g| crate::root_dir::group_id(&g))
                .transpose()?,
            max_shared_memory: max_shared_memory_mib << 20,
            realtime_priority: choices.realtime_priority.or(file.realtime_priority),
            shared_payloads: choices.shared_payloads || file.shared_payloads.unwrap_or(false),
            zenoh: zenoh_settings(choices, file.zenoh.unwrap_or_default())?,
        })
    }
}

/// Zenoh is on when an endpoint or a Zenoh configuration is given (flags over the file's
/// `[zenoh]` table); a fleet alone turns nothing on.
fn zenoh_settings(choices: &Overrides, file: ZenohFile) -> anyhow::Result<Option<ZenohSettings>> {
    let pick = |flag: &Vec<String>, key: Option<Vec<String>>| {
        if flag.is_empty() {
            key.unwrap_or_default()
        } else {
            flag.clone()
        }
    };
    let settings = ZenohSettings {
        listen: pick(&choices.zenoh_listen, file.listen),
        connect: pick(&choices.zenoh_connect, file.connect),
        config: choices.zenoh_config.clone().or(file.config),
        fleet: choices
            .zenoh_fleet
            .clone()
            .or(file.fleet)
            .unwrap_or_else(|| torqued_shared::zenoh_wire::DEFAULT_FLEET.to_string()),
    };
    torqued_shared::zenoh_wire::validate_fleet(&settings.fleet)
        .map_err(|e| anyhow::anyhow!("--zenoh-fleet: {e}"))?;
    let on =
        !settings.listen.is_empty() || !settings.connect.is_empty() || settings.config.is_some();
    Ok(on.then_some(settings))
}
