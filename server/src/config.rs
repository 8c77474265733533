//! Server settings: command-line flags over an optional TOML file over defaults.

use std::path::Path;

use anyhow::Context;
use serde::Deserialize;

use crate::cli::{DofOrderArg, ModelLoadArgs, ServeArgs};
use crate::model::builtin::default_model_names;

/// Default largest batch a request may carry.
pub const DEFAULT_MAX_BATCH: usize = 1 << 20;

/// How the server waits for requests.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Deserialize, clap::ValueEnum)]
#[serde(rename_all = "lowercase")]
pub enum Mode {
    /// Busy-poll for requests: lowest latency, one core at 100%.
    #[default]
    Spin,
    /// Sleep on iceoryx2 events between requests: ~0% CPU when idle, a wake-up per request.
    Wait,
}

impl Mode {
    pub fn name(self) -> &'static str {
        match self {
            Mode::Spin => "spin",
            Mode::Wait => "wait",
        }
    }
}

/// The `--config` file.
#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ConfigFile {
    pub models: Option<Vec<String>>,
    pub mode: Option<Mode>,
    pub workers: Option<usize>,
    pub max_batch: Option<usize>,
    pub mimic_independent: Option<bool>,
    /// "pinocchio" (default) or "file": the order of URDF models' degrees of freedom.
    pub dof_order: Option<DofOrderArg>,
    pub allow_nonphysical_inertia: Option<bool>,
    /// How often the server cleans up after crashed clients, in milliseconds.
    pub housekeeping_ms: Option<u64>,
    pub pin_cores: Option<bool>,
}

impl ConfigFile {
    pub fn read(path: &Path) -> anyhow::Result<ConfigFile> {
        let text = std::fs::read_to_string(path)
            .with_context(|| format!("cannot read config {}", path.display()))?;
        toml::from_str(&text).with_context(|| format!("config {}", path.display()))
    }
}

/// Resolved settings of `torqued serve`.
#[derive(Debug, Clone)]
pub struct Settings {
    pub models: Vec<String>,
    pub mode: Mode,
    pub workers: usize,
    pub max_batch: usize,
    pub load: ModelLoadArgs,
    /// How often the idle server cleans up resources of crashed clients.
    pub housekeeping_period: std::time::Duration,
    /// Pin the service thread and the workers to cores.
    pub pin_cores: bool,
}

/// Default of [`Settings::housekeeping_period`].
pub const DEFAULT_HOUSEKEEPING: std::time::Duration = std::time::Duration::from_millis(200);

impl Settings {
    pub fn resolve(args: &ServeArgs) -> anyhow::Result<Settings> {
        let file = match &args.config {
            Some(path) => ConfigFile::read(path)?,
            None => ConfigFile::default(),
        };
        let models = if !args.models.is_empty() {
            args.models.clone()
        } else if let Some(models) = file.models {
            models
        } else {
            default_model_names()
                .iter()
                .map(|s| s.to_string())
                .collect()
        };
        anyhow::ensure!(!models.is_empty(), "no model to serve");
        let workers = args.workers.or(file.workers).unwrap_or_else(|| {
            std::thread::available_parallelism()
                .map(|n| n.get())
                .unwrap_or(1)
        });
        anyhow::ensure!(workers >= 1, "--workers must be at least 1");
        let max_batch = args
            .max_batch
            .or(file.max_batch)
            .unwrap_or(DEFAULT_MAX_BATCH);
        anyhow::ensure!(
            (1..=u32::MAX as usize).contains(&max_batch),
            "--max-batch must be between 1 and {}",
            u32::MAX
        );
        Ok(Settings {
            models,
            mode: args.mode.or(file.mode).unwrap_or_default(),
            workers,
            max_batch,
            load: ModelLoadArgs {
                mimic_independent: args.load.mimic_independent
                    || file.mimic_independent.unwrap_or(false),
                dof_order: args.load.dof_order.or(file.dof_order),
                allow_nonphysical_inertia: args.load.allow_nonphysical_inertia
                    || file.allow_nonphysical_inertia.unwrap_or(false),
            },
            housekeeping_period: file
                .housekeeping_ms
                .map(std::time::Duration::from_millis)
                .unwrap_or(DEFAULT_HOUSEKEEPING),
            pin_cores: args.pin_cores || file.pin_cores.unwrap_or(false),
        })
    }
}
