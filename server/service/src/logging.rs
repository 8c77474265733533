//! The server's log: tracing to standard error, `RUST_LOG` filters (default `info`), colour
//! only on a terminal and without `NO_COLOR`.

use iceoryx2::prelude::*;

/// Installs the log subscriber (once; later calls do nothing).
pub fn init_logging() {
    let filter = tracing_subscriber::EnvFilter::try_from_default_env()
        .unwrap_or_else(|_| tracing_subscriber::EnvFilter::new("info"));
    let _ = tracing_subscriber::fmt()
        .with_env_filter(filter)
        .with_writer(std::io::stderr)
        .with_ansi(
            std::io::IsTerminal::is_terminal(&std::io::stderr())
                && std::env::var_os("NO_COLOR").is_none_or(|v| v.is_empty()),
        )
        .try_init();
    set_log_level(LogLevel::Error);
}
