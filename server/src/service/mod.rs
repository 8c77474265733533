//! The iceoryx2 service loop.

use crate::cli::ServeArgs;

pub fn run(_instance: &str, _args: &ServeArgs) -> anyhow::Result<()> {
    anyhow::bail!("serving is not built yet")
}
