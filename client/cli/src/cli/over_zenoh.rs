//! The subcommands with `--zenoh ENDPOINT`: the same requests to a fleet of servers on other
//! hosts (`torqued serve --zenoh-listen …`), batches split across every server of the model.
//! Over Zenoh: `models`, `wait`, `rnea`, `gravity`, `mass-matrix`, `nle`, `forward` and `eval`
//! of the dynamics; the others (wrenches, friction switches, payloads, kinematics, benchmarks)
//! say that they need the local server.

use anyhow::Context;
use torqued_client::{Operation as WireOperation, ZenohClient, ZenohModel};
use torqued_dynamics::batch_json::{format_output, parse_batch, read_input, write_output};
use torqued_dynamics::model::RootJoint;

use super::{
    options, or_zeros, print_values_of, wire_operation, Cli, Command, FrictionArg, LoadArgs,
};

/// Runs `cli.command` over Zenoh through `cli.zenoh`.
pub fn run(cli: &Cli) -> anyhow::Result<()> {
    let connect = |start_wait: Option<f64>| -> anyhow::Result<ZenohClient> {
        let mut options = options(cli)?;
        if let Some(seconds) = start_wait {
            options.start_wait = std::time::Duration::from_secs_f64(seconds);
        }
        Ok(ZenohClient::connect_with_config(
            &cli.zenoh,
            &cli.zenoh_fleet,
            cli.zenoh_config.as_deref(),
            options,
        )?)
    };
    let open = |client: &ZenohClient, name: &str| -> anyhow::Result<ZenohModel> {
        let model = client.model(name)?;
        for mismatch in model.mismatched() {
            eprintln!("torquectl: not using server {mismatch}");
        }
        Ok(model)
    };
    match &cli.command {
        Command::Wait { seconds } => {
            let client = connect(Some(*seconds))?;
            crate::out!(
                "fleet {}: {} server(s) serving {}",
                client.fleet(),
                client.servers().len(),
                served_names(&client).join(", ")
            );
        }
        Command::Models { json } => {
            let client = connect(None)?;
            let servers = client.servers();
            if *json {
                let document: serde_json::Map<String, serde_json::Value> = servers
                    .iter()
                    .map(|(id, catalog)| (id.clone(), serde_json::to_value(catalog).expect("json")))
                    .collect();
                crate::out!("{}", serde_json::to_string_pretty(&document)?);
            } else {
                for (id, catalog) in &servers {
                    crate::out!(
                        "server {id} ({} mode, {} workers, max batch {})",
                        catalog.mode,
                        catalog.workers,
                        catalog.max_batch
                    );
                    for m in &catalog.models {
                        let joints: Vec<&str> = m.joints.iter().map(|j| j.name.as_str()).collect();
                        crate::out!("  {:<16} {:>4}  {}", m.name, m.dof, joints.join(" "));
                    }
                }
            }
        }
        Command::Rnea(args) => {
            local_loads_only(&args.loads)?;
            let client = connect(None)?;
            let model = open(&client, &args.at.model)?;
            let n = model.dof();
            let mut tau = vec![0.0; n];
            model.inverse_dynamics(
                &args.at.q.0,
                &or_zeros(&args.velocities.qd, n),
                &or_zeros(&args.qdd, n),
                &mut tau,
            )?;
            print_values_of(model.info(), model.model_version(), "tau", &tau, args.json);
        }
        Command::Gravity(args) => {
            let client = connect(None)?;
            let model = open(&client, &args.at.model)?;
            let mut tau = vec![0.0; model.dof()];
            model.gravity(&args.at.q.0, &mut tau)?;
            print_values_of(model.info(), model.model_version(), "tau", &tau, args.json);
        }
        Command::MassMatrix(args) => {
            let client = connect(None)?;
            let model = open(&client, &args.at.model)?;
            let n = model.dof();
            let mut mass = vec![0.0; n * n];
            model.mass_matrix(&args.at.q.0, &mut mass)?;
            let names: Vec<&str> = model.joint_names().collect();
            let rows: Vec<&[f64]> = mass.chunks(n.max(1)).collect();
            if args.json {
                crate::out!("{}", serde_json::json!({ "joints": names, "M": rows }));
            } else {
                crate::out!(
                    "M(q) of {} (kg·m², kg·m, kg), rows and columns in dof order:",
                    model.name()
                );
                for row in rows {
                    crate::out!("  {}", super::row_text(row));
                }
            }
        }
        Command::Nle(args) => {
            local_loads_only(&args.loads)?;
            let client = connect(None)?;
            let model = open(&client, &args.at.model)?;
            let n = model.dof();
            let mut tau = vec![0.0; n];
            model.nonlinear_effects(&args.at.q.0, &or_zeros(&args.velocities.qd, n), &mut tau)?;
            print_values_of(model.info(), model.model_version(), "tau", &tau, args.json);
        }
        Command::Forward(args) => {
            local_loads_only(&args.loads)?;
            let client = connect(None)?;
            let model = open(&client, &args.at.model)?;
            let n = model.dof();
            let mut qdd = vec![0.0; n];
            model.forward_dynamics(
                &args.at.q.0,
                &or_zeros(&args.velocities.qd, n),
                &or_zeros(&args.tau, n),
                &mut qdd,
            )?;
            print_values_of(model.info(), model.model_version(), "qdd", &qdd, args.json);
        }
        Command::Eval(super::EvalArgs { model, files: args }) => {
            let Some(op) = args.op.dynamics() else {
                anyhow::bail!("eval --op frames|jacobian|com is not offered over --zenoh yet: ask the local server");
            };
            let text =
                read_input(&args.input).with_context(|| format!("cannot read {}", args.input))?;
            let client = connect(None)?;
            let model = open(&client, model)?;
            let (n, nq) = (model.dof(), model.nq());
            let joints: Vec<&str> = model.joint_names().collect();
            let root_joint: RootJoint = model.root_joint().parse().map_err(anyhow::Error::msg)?;
            let batch = parse_batch(&text, op, &joints, root_joint).map_err(anyhow::Error::msg)?;
            let wire: WireOperation = wire_operation(op);
            let mut inputs = vec![0.0; batch.count * op.input_stride(nq, n)];
            batch.write_wire(op, nq, n, &mut inputs);
            let mut values = vec![0.0; batch.count * op.output_stride(n)];
            model.evaluate(wire, &inputs, &mut values)?;
            let out = format_output(
                model.name(),
                joints,
                root_joint,
                op,
                &values,
                batch.columns.as_deref(),
            );
            write_output(&args.output, &out)
                .with_context(|| format!("cannot write {}", args.output))?;
        }
        _ => anyhow::bail!(
            "this subcommand is not offered over --zenoh: over Zenoh torquectl has models, wait, \
             rnea, gravity, mass-matrix, nle, forward and eval (dynamics); ask the local server \
             (without --zenoh) for the others"
        ),
    }
    Ok(())
}

/// Wrenches and friction switches do not travel over Zenoh yet.
fn local_loads_only(loads: &LoadArgs) -> anyhow::Result<()> {
    anyhow::ensure!(
        loads.wrench.is_empty() && loads.friction == FrictionArg::Default,
        "--wrench and --friction are not offered over --zenoh yet: ask the local server"
    );
    Ok(())
}

/// Every model name the fleet serves, once.
fn served_names(client: &ZenohClient) -> Vec<String> {
    let mut names: Vec<String> = client
        .servers()
        .iter()
        .flat_map(|(_, c)| c.models.iter().map(|m| m.name.clone()))
        .collect();
    names.sort();
    names.dedup();
    names
}
