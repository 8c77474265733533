//! torquectl: query and benchmark a running torqued server.

mod cli;

use clap::Parser;

fn main() {
    let args = cli::Cli::parse();
    if let Err(error) = cli::run(args) {
        eprintln!("torquectl: {error:#}");
        std::process::exit(1);
    }
}
