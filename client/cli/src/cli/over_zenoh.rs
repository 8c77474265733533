//! The subcommands with `--zenoh ENDPOINT`: the same requests to a fleet of servers on other
//! hosts (`torqued serve --zenoh-listen …`), batches split across every server of the model.
//! Over Zenoh: `models`, `wait`, `rnea`, `gravity`, `mass-matrix`, `nle`, `forward` (with
//! wrenches and friction switches), `frames`, `jacobian`, `com` and `eval`; `payload` and
//! `bench` say that they need the local server.

use anyhow::Context;
use torqued_client::{Operation as WireOperation, Reference, ZenohClient, ZenohModel};
use torqued_dynamics::batch_json::{format_output, parse_batch, read_input, write_output};
use torqued_dynamics::model::RootJoint;
use torqued_dynamics::Operation;

use super::{options, or_zeros, print_values_of, wire_operation, Cli, Command};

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
            let client = connect(None)?;
            let model = open(&client, &args.at.model)?;
            let n = model.dof();
            let (qd, qdd) = (or_zeros(&args.velocities.qd, n), or_zeros(&args.qdd, n));
            let mut tau = vec![0.0; n];
            model.inverse_dynamics_with(&args.at.q.0, &qd, &qdd, &args.loads.loads(), &mut tau)?;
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
            let mut mass = vec![0.0; model.dof() * model.dof()];
            model.mass_matrix(&args.at.q.0, &mut mass)?;
            super::print_mass_matrix(model.info(), &mass, args.json);
        }
        Command::Nle(args) => {
            let client = connect(None)?;
            let model = open(&client, &args.at.model)?;
            let n = model.dof();
            let qd = or_zeros(&args.velocities.qd, n);
            let mut tau = vec![0.0; n];
            model.nonlinear_effects_with(&args.at.q.0, &qd, &args.loads.loads(), &mut tau)?;
            print_values_of(model.info(), model.model_version(), "tau", &tau, args.json);
        }
        Command::Forward(args) => {
            let client = connect(None)?;
            let model = open(&client, &args.at.model)?;
            let n = model.dof();
            let (qd, tau) = (or_zeros(&args.velocities.qd, n), or_zeros(&args.tau, n));
            let mut qdd = vec![0.0; n];
            model.forward_dynamics_with(&args.at.q.0, &qd, &tau, &args.loads.loads(), &mut qdd)?;
            print_values_of(model.info(), model.model_version(), "qdd", &qdd, args.json);
        }
        Command::Frames(args) => {
            let client = connect(None)?;
            let model = open(&client, &args.at.model)?;
            let links: Vec<&str> = args.links.iter().map(String::as_str).collect();
            let query = model.frames_query(&links)?;
            let mut out = vec![0.0; query.output_stride(model.dof())];
            model.kinematics(&query, &args.at.q.0, &mut out)?;
            super::print_frames(model.info(), &links, &out, args.json);
        }
        Command::Jacobian(args) => {
            let client = connect(None)?;
            let model = open(&client, &args.at.model)?;
            let reference = Reference::from(args.reference);
            let mut jacobian = vec![0.0; 6 * model.dof()];
            model.jacobian(&args.at.q.0, &args.link, reference, &mut jacobian)?;
            super::print_jacobian(model.info(), &args.link, reference, &jacobian, args.json);
        }
        Command::Com(args) => {
            let client = connect(None)?;
            let model = open(&client, &args.at.model)?;
            let n = model.dof();
            let (mut com, mut jacobian) = (vec![0.0; 3], vec![0.0; 3 * n]);
            model.center_of_mass(&args.at.q.0, &mut com, &mut jacobian)?;
            super::print_com(model.info(), &[com, jacobian].concat(), args.json);
        }
        Command::Eval(super::EvalArgs { model, files: args }) => {
            let text =
                read_input(&args.input).with_context(|| format!("cannot read {}", args.input))?;
            let client = connect(None)?;
            let model = open(&client, model)?;
            let (n, nq) = (model.dof(), model.nq());
            let joints: Vec<&str> = model.joint_names().collect();
            let root_joint: RootJoint = model.root_joint().parse().map_err(anyhow::Error::msg)?;
            if let Some(query) = super::eval_query(model.info(), args)? {
                // Kinematics reads q only, as gravity does.
                let op = Operation::Gravity;
                let batch =
                    parse_batch(&text, op, &joints, root_joint).map_err(anyhow::Error::msg)?;
                let mut qs = vec![0.0; batch.count * nq];
                batch.write_wire(op, nq, n, &mut qs);
                let mut values = vec![0.0; batch.count * query.output_stride(n)];
                model.evaluate_kinematics(&query, &qs, &mut values)?;
                return super::write_kinematics_eval(model.info(), &query, args, &values);
            }
            let op = args.op.dynamics().expect("a dynamics operation");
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
        Command::Payload(_) => anyhow::bail!(
            "payload is not offered over --zenoh: a payload belongs to a client handle of the \
             local server (torquectl payload without --zenoh, on a server with \
             --shared-payloads)"
        ),
        Command::Bench(_) => anyhow::bail!(
            "bench is not offered over --zenoh: bench/zenoh.sh measures Zenoh against iceoryx2"
        ),
        Command::Completions { .. } => unreachable!("answered without a connection"),
    }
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
