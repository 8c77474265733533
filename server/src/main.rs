use clap::Parser;
use torqued_server::cli::{self, Cli, Command};

fn main() {
    let cli = Cli::parse();
    let result = match &cli.command {
        None => torqued_server::service::run(&cli.instance, &cli.serve),
        Some(Command::Serve(args)) => torqued_server::service::run(&cli.instance, args),
        Some(Command::Models(args)) => cli::run_models(args),
        Some(Command::Inspect(args)) => cli::inspect::run(args),
        Some(Command::Eval(args)) => cli::eval::run(args),
        Some(Command::Bench(args)) => cli::bench::run(args),
    };
    if let Err(error) = result {
        eprintln!("torqued: {error:#}");
        std::process::exit(1);
    }
}
