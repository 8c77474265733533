//! torquectl: query and benchmark a running torqued server.

mod cli;
mod stdout;

use clap::Parser;

fn main() {
    let args = cli::Cli::parse();
    if let Err(error) = cli::run(args) {
        // `torquectl … | head` closing the pipe early is a normal end.
        if stdout::is_broken_pipe(error.as_ref()) {
            std::process::exit(0);
        }
        eprintln!("torquectl: {error:#}");
        std::process::exit(1);
    }
}
