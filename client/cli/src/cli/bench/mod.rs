//! `torquectl bench`: latency, throughput and sweeps against a running server, each with its
//! baselines measured in the same run.

pub mod latency;
pub mod local_model;
pub mod machine;
pub mod plot;
pub mod stats;
pub mod throughput;
pub mod uds;

use clap::Subcommand;

#[derive(Debug, Subcommand)]
pub enum BenchCommand {
    /// Single-configuration round trips: torqued vs echo vs Unix socket vs in-process.
    #[command(after_help = "Example:\n  torquectl bench latency --model panda --n 20000")]
    Latency(latency::LatencyArgs),
    /// Batches in flight: configurations per second and bytes per second.
    #[command(
        after_help = "Example:\n  torquectl bench throughput --model panda --batch 4096 --in-flight 2 --seconds 3"
    )]
    Throughput(throughput::ThroughputArgs),
    /// Throughput over batch sizes × in-flight counts × models.
    Sweep(throughput::SweepArgs),
    /// (internal) the Unix-socket peer of `bench latency`.
    #[command(hide = true)]
    UdsServer {
        /// Path of the Unix-domain socket to listen on.
        #[arg(long, value_name = "PATH")]
        socket: std::path::PathBuf,
        /// Model to compute with, in this process: a built-in name or a model file.
        #[arg(long, value_name = "M")]
        model: String,
    },
}

pub fn run(
    instance: &str,
    options: torqued_client::ClientOptions,
    command: &BenchCommand,
) -> anyhow::Result<()> {
    match command {
        BenchCommand::Latency(args) => latency::run(instance, options, args),
        BenchCommand::Throughput(args) => throughput::run_throughput(instance, options, args),
        BenchCommand::Sweep(args) => throughput::run_sweep(instance, options, args),
        BenchCommand::UdsServer { socket, model } => uds::serve(socket, model),
    }
}
