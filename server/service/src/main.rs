//! `torqued`: serve robot models over iceoryx2 shared memory, or inspect, evaluate and time
//! them in this process.

mod cli;

use clap::Parser;
use cli::{Cli, Command};

fn main() {
    let cli = Cli::parse();
    let result = match &cli.command {
        None => cli::serve(&cli.instance, &cli.serve),
        Some(Command::Serve(args)) => cli::serve(&cli.instance, args),
        Some(Command::Models(args)) => cli::run_models(args),
        Some(Command::Inspect(args)) => cli::inspect::run(args),
        Some(Command::Eval(args)) => cli::eval::run(args),
        Some(Command::Bench(args)) => cli::bench::run(args),
        Some(Command::Cleanup) => cli::cleanup(&cli.instance),
        Some(Command::Completions { shell }) => {
            use clap::CommandFactory;
            let mut command = Cli::command();
            let mut script = Vec::new();
            clap_complete::generate(*shell, &mut command, "torqued", &mut script);
            use std::io::Write;
            let mut out = std::io::stdout().lock();
            if let Err(e) = out.write_all(&script).and_then(|_| out.flush()) {
                cli::stdout::exit_on_write_error(&e);
            }
            Ok(())
        }
    };
    if let Err(error) = result {
        if cli::stdout::is_broken_pipe(error.as_ref()) {
            std::process::exit(0);
        }
        eprintln!("torqued: {error:#}");
        std::process::exit(1);
    }
}
