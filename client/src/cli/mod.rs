pub mod bench;

use anyhow::Context;
use clap::{Args, Parser, Subcommand};
use torqued_client::{Client, ClientOptions};
use torqued_server::batch_json::{format_output, parse_batch, read_input, write_output, EvalFiles};

/// torquectl: talk to a running torqued server: list its models, ask for torques, evaluate
/// JSON batches, benchmark it.
#[derive(Debug, Parser)]
#[command(name = "torquectl", version)]
pub struct Cli {
    /// The torqued instance to talk to.
    #[arg(long, global = true, env = torqued_shared::INSTANCE_ENV, default_value = torqued_shared::DEFAULT_INSTANCE)]
    pub instance: String,
    /// Seconds to wait for any answer.
    #[arg(long, global = true, default_value_t = 5.0)]
    pub timeout: f64,
    #[command(subcommand)]
    pub command: Command,
}

#[derive(Debug, Subcommand)]
pub enum Command {
    /// List the models the server holds.
    Models {
        #[arg(long)]
        json: bool,
    },
    /// Inverse dynamics for one configuration.
    Rnea(RneaArgs),
    /// Gravity torques for one configuration.
    Gravity(GravityArgs),
    /// Evaluate a JSON batch on the server (same format as `torqued eval`).
    Eval(EvalFiles),
    /// Benchmark the server against same-run baselines.
    #[command(subcommand)]
    Bench(bench::BenchCommand),
}

/// A comma- or space-separated vector, e.g. `--q 0,0.1,0.2`.
#[derive(Debug, Clone)]
pub struct Vector(pub Vec<f64>);

fn parse_vector(text: &str) -> Result<Vector, String> {
    text.split(|c: char| c == ',' || c.is_whitespace())
        .filter(|s| !s.is_empty())
        .map(|s| s.parse::<f64>().map_err(|e| format!("'{s}': {e}")))
        .collect::<Result<Vec<f64>, String>>()
        .map(Vector)
}

#[derive(Debug, Args)]
pub struct RneaArgs {
    #[arg(long, value_name = "M")]
    pub model: String,
    /// Joint positions, comma-separated, in the model's joint order.
    #[arg(long, value_parser = parse_vector, allow_hyphen_values = true)]
    pub q: Vector,
    /// Joint velocities (default zeros).
    #[arg(long, value_parser = parse_vector, allow_hyphen_values = true)]
    pub qd: Option<Vector>,
    /// Joint accelerations (default zeros).
    #[arg(long, value_parser = parse_vector, allow_hyphen_values = true)]
    pub qdd: Option<Vector>,
    #[arg(long)]
    pub json: bool,
}

#[derive(Debug, Args)]
pub struct GravityArgs {
    #[arg(long, value_name = "M")]
    pub model: String,
    #[arg(long, value_parser = parse_vector, allow_hyphen_values = true)]
    pub q: Vector,
    #[arg(long)]
    pub json: bool,
}

/// The connection options the global flags ask for.
pub fn options(cli: &Cli) -> anyhow::Result<ClientOptions> {
    anyhow::ensure!(
        cli.timeout > 0.0 && cli.timeout.is_finite(),
        "--timeout must be positive"
    );
    Ok(ClientOptions {
        timeout: std::time::Duration::from_secs_f64(cli.timeout),
        ..ClientOptions::default()
    })
}

pub fn connect(cli: &Cli) -> anyhow::Result<Client> {
    Ok(Client::connect_with(&cli.instance, options(cli)?)?)
}

fn print_tau(names: Vec<&str>, tau: &[f64], json: bool) {
    if json {
        println!("{}", serde_json::json!({ "joints": names, "tau": tau }));
    } else {
        for (n, t) in names.iter().zip(tau) {
            println!("{n:<24} {t:>+.9e}");
        }
    }
}

pub fn run(cli: Cli) -> anyhow::Result<()> {
    match &cli.command {
        Command::Bench(command) => {
            bench::run(&cli.instance, options(&cli)?, command)?;
        }
        Command::Models { json } => {
            let client = connect(&cli)?;
            let catalog = client.catalog();
            if *json {
                println!("{}", serde_json::to_string_pretty(catalog)?);
            } else {
                println!(
                    "instance {} ({} mode, {} workers, max batch {})",
                    client.instance(),
                    catalog.mode,
                    catalog.workers,
                    catalog.max_batch
                );
                println!("{:<16} {:>4} {:>10}  service", "model", "dof", "mass [kg]");
                for m in &catalog.models {
                    println!(
                        "{:<16} {:>4} {:>10.4}  {}",
                        m.name, m.dof, m.total_mass, m.service
                    );
                }
            }
        }
        Command::Rnea(args) => {
            let client = connect(&cli)?;
            let model = client.model(&args.model)?;
            let n = model.dof();
            let zeros = vec![0.0; n];
            let qd = args
                .qd
                .clone()
                .map(|v| v.0)
                .unwrap_or_else(|| zeros.clone());
            let qdd = args
                .qdd
                .clone()
                .map(|v| v.0)
                .unwrap_or_else(|| zeros.clone());
            let mut tau = vec![0.0; n];
            model.inverse_dynamics(&args.q.0, &qd, &qdd, &mut tau)?;
            print_tau(model.joint_names().collect(), &tau, args.json);
        }
        Command::Gravity(args) => {
            let client = connect(&cli)?;
            let model = client.model(&args.model)?;
            let mut tau = vec![0.0; model.dof()];
            model.gravity(&args.q.0, &mut tau)?;
            print_tau(model.joint_names().collect(), &tau, args.json);
        }
        Command::Eval(args) => {
            let text =
                read_input(&args.input).with_context(|| format!("cannot read {}", args.input))?;
            let client = connect(&cli)?;
            let model = client.model(&args.model)?;
            let n = model.dof();
            let joints: Vec<&str> = model.joint_names().collect();
            let batch = parse_batch(&text, args.op, &joints).map_err(anyhow::Error::msg)?;
            let mut request = model.batch(args.op.into(), batch.count)?;
            let mut wire = vec![0.0; batch.count * request.stride()];
            batch.write_wire(args.op, n, &mut wire);
            request.write_all(&wire)?;
            let response = request.send()?;
            let out = format_output(
                model.name(),
                joints,
                response.as_slice(),
                batch.columns.as_deref(),
            );
            write_output(&args.output, &out)
                .with_context(|| format!("cannot write {}", args.output))?;
        }
    }
    Ok(())
}
