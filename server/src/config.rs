//! Server settings: command-line flags over an optional TOML file over defaults.

use serde::Deserialize;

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
