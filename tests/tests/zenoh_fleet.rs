//! Servers over Zenoh on loopback: reference rows through one server, a batch split across a
//! fleet of three that loses one of them mid-batch, and a client that is there before its
//! servers and outlives a restart. Every endpoint is 127.0.0.1; multicast scouting is off on
//! both sides (the server's default, `loopback_zenoh_session` and the client library's).

use std::time::{Duration, Instant};

use serde_json::{json, Value};
use torqued_client::{ClientOptions, Operation, ZenohClient};
use torqued_tests::{assert_rows_match, free_port, reference, relative_error, ServerProcess};

fn rows(value: &Value, key: &str) -> Vec<Vec<f64>> {
    serde_json::from_value(value["samples"][key].clone()).expect("rows of numbers")
}

fn endpoint(port: u16) -> String {
    format!("tcp/127.0.0.1:{port}")
}

/// A server of Panda on its own instance, also listening over Zenoh on `port`.
fn zenoh_server(tag: &str, port: u16, workers: &str) -> ServerProcess {
    ServerProcess::start(
        tag,
        &[
            "--model",
            "panda",
            "--workers",
            workers,
            "--zenoh-listen",
            &endpoint(port),
        ],
    )
}

fn options(start_wait: Duration) -> ClientOptions {
    ClientOptions {
        timeout: Duration::from_secs(10),
        start_wait,
        reattach_timeout: Duration::from_secs(10),
        ..ClientOptions::default()
    }
}

/// Panda's reference samples through torquectl --zenoh (a separate process) and the library.
#[test]
fn one_server_over_zenoh_gives_the_reference_rows() {
    let port = free_port();
    let server = zenoh_server("zenoh-ref", port, "1");
    let data = reference("panda_arm.json");
    let input = json!({"q": data["samples"]["q_angle"], "qd": data["samples"]["v"], "qdd": data["samples"]["a"]});
    let zenoh = endpoint(port);
    for (op, key) in [("rnea", "tau"), ("gravity", "g"), ("nle", "nle")] {
        let out = server.torquectl(
            &[
                "--zenoh", &zenoh, "eval", "--model", "panda", "--op", op, "--input", "-",
            ],
            Some(&input.to_string()),
        );
        assert!(
            out.status.success(),
            "torquectl --zenoh eval --op {op}: {}",
            String::from_utf8_lossy(&out.stderr)
        );
        let value: Value = serde_json::from_slice(&out.stdout).expect("JSON");
        let got: Vec<Vec<f64>> = serde_json::from_value(value["tau"].clone()).expect("tau rows");
        assert_rows_match(&got, &rows(&data, key), 1e-9, op);
    }
    // One configuration from the command line, as the README shows it.
    let q: Vec<String> = rows(&data, "q_angle")[0]
        .iter()
        .map(f64::to_string)
        .collect();
    let out = server.torquectl(
        &[
            "--zenoh",
            &zenoh,
            "gravity",
            "--model",
            "panda",
            "--q",
            &q.join(","),
            "--json",
        ],
        None,
    );
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let value: Value = serde_json::from_slice(&out.stdout).expect("JSON");
    let tau: Vec<f64> = serde_json::from_value(value["tau"].clone()).unwrap();
    assert!(relative_error(&tau, &rows(&data, "g")[0]) <= 1e-9);

    // Kinematics and loads: the same answers over Zenoh as over shared memory.
    let q = q.join(",");
    for args in [
        vec!["frames", "--links", "panda_link7,panda_hand"],
        vec!["jacobian", "--link", "panda_hand", "--reference", "world"],
        vec!["com"],
        vec![
            "rnea",
            "--wrench",
            "panda_hand:0,0,-10,0,0.1,0",
            "--friction",
            "off",
        ],
    ] {
        let mut args: Vec<&str> = args;
        args.extend(["--model", "panda", "--q", &q, "--json"]);
        let local = server.torquectl(&args, None);
        let zenoh_args: Vec<&str> = ["--zenoh", zenoh.as_str()]
            .into_iter()
            .chain(args.iter().copied())
            .collect();
        let remote = server.torquectl(&zenoh_args, None);
        assert!(
            local.status.success() && remote.status.success(),
            "{args:?}: {}",
            String::from_utf8_lossy(&remote.stderr)
        );
        let (local, remote): (Value, Value) = (
            serde_json::from_slice(&local.stdout).unwrap(),
            serde_json::from_slice(&remote.stdout).unwrap(),
        );
        assert_eq!(local, remote, "{args:?}");
    }
    let out = server.torquectl(
        &[
            "--zenoh",
            &zenoh,
            "payload",
            "--model",
            "panda",
            "--link",
            "panda_hand",
            "--mass",
            "1",
        ],
        None,
    );
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("not offered over --zenoh"));

    // The library: single calls of every operation.
    let client = ZenohClient::connect_with(
        std::slice::from_ref(&zenoh),
        "default",
        options(Duration::ZERO),
    )
    .expect("a fleet of one");
    let panda = client.model("panda").unwrap();
    assert_eq!((panda.dof(), panda.nq()), (7, 7));
    let (qs, vs, accs) = (rows(&data, "q_angle"), rows(&data, "v"), rows(&data, "a"));
    for k in 0..qs.len() {
        let mut tau = [0.0; 7];
        panda
            .inverse_dynamics(&qs[k], &vs[k], &accs[k], &mut tau)
            .unwrap();
        assert!(
            relative_error(&tau, &rows(&data, "tau")[k]) <= 1e-9,
            "rnea {k}"
        );
        let mut mass = [0.0; 49];
        panda.mass_matrix(&qs[k], &mut mass).unwrap();
        let want: Vec<f64> =
            serde_json::from_value::<Vec<Vec<f64>>>(data["samples"]["M"][k].clone())
                .unwrap()
                .concat();
        assert!(relative_error(&mass, &want) <= 1e-9, "M {k}");
        let mut qdd = [0.0; 7];
        let tau_k = rows(&data, "tau")[k].clone();
        panda
            .forward_dynamics(&qs[k], &vs[k], &tau_k, &mut qdd)
            .unwrap();
        assert!(relative_error(&qdd, &accs[k]) <= 1e-8, "forward {k}");
    }
    // The calls with loads and the kinematics give what the local server gives.
    let local = server.client();
    let local = local.model("panda").unwrap();
    let loads = torqued_client::Loads {
        friction: torqued_client::Friction::Off,
        wrenches: vec![torqued_client::Wrench {
            link: "panda_hand".into(),
            force: [0.0, 0.0, -10.0],
            moment: [0.0, 0.1, 0.0],
        }],
    };
    let (mut over_zenoh, mut over_iceoryx2) = ([0.0; 7], [0.0; 7]);
    panda
        .inverse_dynamics_with(&qs[1], &vs[1], &accs[1], &loads, &mut over_zenoh)
        .unwrap();
    local
        .inverse_dynamics_with(&qs[1], &vs[1], &accs[1], &loads, &mut over_iceoryx2)
        .unwrap();
    assert_eq!(over_zenoh, over_iceoryx2);
    assert_eq!(
        panda.frame_placement(&qs[2], "panda_hand").unwrap(),
        local.frame_placement(&qs[2], "panda_hand").unwrap()
    );
    let (mut com, mut jcom) = ([0.0; 3], [0.0; 21]);
    let (mut com0, mut jcom0) = ([0.0; 3], [0.0; 21]);
    panda.center_of_mass(&qs[3], &mut com, &mut jcom).unwrap();
    local.center_of_mass(&qs[3], &mut com0, &mut jcom0).unwrap();
    assert_eq!((com, jcom), (com0, jcom0));
    assert!(panda
        .frame_placement(&qs[2], "no_such_link")
        .unwrap_err()
        .to_string()
        .contains("panda_hand"));
    // A rejection names the configuration, counted from the start of the batch.
    let mut batch: Vec<f64> = qs.iter().flatten().copied().collect();
    batch[7 * 3 + 2] = f64::NAN;
    let mut out = vec![0.0; batch.len()];
    let error = panda
        .evaluate(Operation::Gravity, &batch, &mut out)
        .unwrap_err();
    let message = error.to_string();
    assert!(message.contains("configuration 3"), "{message}");
    drop(server);
}

/// `count` deterministic Panda configurations within ±2 rad, [q | q̇ | q̈] each.
fn configurations(count: usize) -> Vec<f64> {
    (0..count * 21)
        .map(|i| ((i as u64 * 2_654_435_761) % 4001) as f64 / 1000.0 - 2.0)
        .collect()
}

/// Inverse dynamics of `inputs` evaluated in this process by the engine.
fn in_process(inputs: &[f64]) -> Vec<f64> {
    let model =
        torqued_dynamics::model::source::load_model("panda", Default::default()).expect("panda");
    let mut data = torqued_dynamics::Data::new(&model);
    let mut tau = vec![0.0; inputs.len() / 3];
    for (config, out) in inputs.chunks_exact(21).zip(tau.chunks_exact_mut(7)) {
        torqued_dynamics::algorithm::rnea::rnea_unchecked(
            &model,
            &mut data,
            &config[..7],
            &config[7..14],
            &config[14..],
            out,
        );
    }
    tau
}

/// A batch of 20 000 through a fleet of three equals the engine in process; one server killed
/// while batches run loses no configuration; the two left answer on.
#[test]
fn a_fleet_splits_a_batch_and_survives_losing_a_server() {
    let ports = [free_port(), free_port(), free_port()];
    let mut servers: Vec<Option<ServerProcess>> = ports
        .iter()
        .enumerate()
        .map(|(k, &port)| Some(zenoh_server(&format!("fleet{k}"), port, "1")))
        .collect();
    let endpoints: Vec<String> = ports.iter().map(|&p| endpoint(p)).collect();
    let client = ZenohClient::connect_with(&endpoints, "default", options(Duration::from_secs(10)))
        .expect("the fleet");
    let panda = client.model("panda").unwrap();
    let deadline = Instant::now() + Duration::from_secs(20);
    while panda.servers().len() < 3 {
        assert!(
            Instant::now() < deadline,
            "three servers never seen: {:?}",
            panda.servers()
        );
        std::thread::sleep(Duration::from_millis(50));
    }
    let inputs = configurations(20_000);
    let want = in_process(&inputs);
    let mut tau = vec![0.0; want.len()];
    panda
        .evaluate(Operation::InverseDynamics, &inputs, &mut tau)
        .unwrap();
    assert!(
        relative_error(&tau, &want) <= 1e-12,
        "{}",
        relative_error(&tau, &want)
    );

    // Kill one while a long run of batches goes on.
    let victim = servers[1].take().expect("server 1");
    let killer = std::thread::spawn(move || {
        std::thread::sleep(Duration::from_millis(300));
        let mut victim = victim;
        victim.stop_with("KILL");
    });
    let started = Instant::now();
    let mut batches = 0;
    while started.elapsed() < Duration::from_secs(2) || batches < 3 {
        tau.iter_mut().for_each(|t| *t = f64::NAN);
        panda
            .evaluate(Operation::InverseDynamics, &inputs, &mut tau)
            .unwrap_or_else(|e| panic!("batch {batches}: {e}"));
        let error = relative_error(&tau, &want);
        assert!(error <= 1e-12, "batch {batches}: {error}");
        batches += 1;
    }
    killer.join().unwrap();
    let deadline = Instant::now() + Duration::from_secs(20);
    while panda.servers().len() != 2 {
        assert!(Instant::now() < deadline, "{:?}", panda.servers());
        std::thread::sleep(Duration::from_millis(50));
    }
    panda
        .evaluate(Operation::InverseDynamics, &inputs, &mut tau)
        .unwrap();
    assert!(relative_error(&tau, &want) <= 1e-12);
    drop(servers);
}

/// A client started before any server finds it when it comes, and the server started again
/// after a kill.
#[test]
fn a_client_finds_servers_that_come_later_and_come_back() {
    let port = free_port();
    let starter = std::thread::spawn(move || {
        std::thread::sleep(Duration::from_millis(500));
        zenoh_server("zenoh-late", port, "1")
    });
    let client = ZenohClient::connect_with(
        &[endpoint(port)],
        "default",
        options(Duration::from_secs(30)),
    )
    .expect("the server that came late");
    let mut server = starter.join().unwrap();
    let panda = client.model("panda").unwrap();
    let mut tau = [0.0; 7];
    panda.gravity(&[0.3; 7], &mut tau).unwrap();
    let first = tau;
    assert!(tau.iter().any(|t| t.abs() > 1.0), "{tau:?}");
    server.stop_with("KILL");
    let mut again = zenoh_server("zenoh-again", port, "1");
    tau = [0.0; 7];
    panda
        .gravity(&[0.3; 7], &mut tau)
        .expect("the server started again");
    assert_eq!(tau, first);
    again.stop_with("TERM");
}

/// Runs `openssl` with `args` in `dir` (the TLS test's certificates).
fn openssl(dir: &std::path::Path, args: &[&str]) {
    let out = std::process::Command::new("openssl")
        .args(args)
        .current_dir(dir)
        .output()
        .expect("openssl (the TLS test makes its certificates with it)");
    assert!(
        out.status.success(),
        "openssl {args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
}

/// Over TLS, configured by the Zenoh configuration files of both sides (`--zenoh-config`): a
/// test CA, a certificate for localhost signed by it, the server listening on tls/localhost,
/// the client trusting the CA.
#[test]
fn requests_travel_over_tls_when_the_zenoh_configuration_asks_for_it() {
    let dir = std::env::temp_dir().join(format!("torqued_tls_{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    openssl(
        &dir,
        &[
            "req",
            "-x509",
            "-newkey",
            "rsa:2048",
            "-nodes",
            "-keyout",
            "ca.key",
            "-out",
            "ca.pem",
            "-days",
            "2",
            "-subj",
            "/CN=torqued test CA",
        ],
    );
    openssl(
        &dir,
        &[
            "req",
            "-newkey",
            "rsa:2048",
            "-nodes",
            "-keyout",
            "server.key",
            "-out",
            "server.csr",
            "-subj",
            "/CN=localhost",
        ],
    );
    std::fs::write(dir.join("san.ext"), "subjectAltName=DNS:localhost\n").unwrap();
    openssl(
        &dir,
        &[
            "x509",
            "-req",
            "-in",
            "server.csr",
            "-CA",
            "ca.pem",
            "-CAkey",
            "ca.key",
            "-CAcreateserial",
            "-out",
            "server.pem",
            "-days",
            "2",
            "-extfile",
            "san.ext",
        ],
    );
    let path = |name: &str| dir.join(name).display().to_string();
    let server_config = dir.join("server.json5");
    std::fs::write(
        &server_config,
        format!(
            r#"{{ mode: "peer", scouting: {{ multicast: {{ enabled: false }} }},
                transport: {{ link: {{ tls: {{ listen_private_key: "{}", listen_certificate: "{}" }} }} }} }}"#,
            path("server.key"),
            path("server.pem")
        ),
    )
    .unwrap();
    let client_config = dir.join("client.json5");
    std::fs::write(
        &client_config,
        format!(
            r#"{{ mode: "peer", listen: {{ endpoints: [] }}, scouting: {{ multicast: {{ enabled: false }} }},
                transport: {{ link: {{ tls: {{ root_ca_certificate: "{}" }} }} }} }}"#,
            path("ca.pem")
        ),
    )
    .unwrap();
    let endpoint = format!("tls/localhost:{}", free_port());
    let server = ServerProcess::start(
        "zenoh-tls",
        &[
            "--model",
            "panda",
            "--zenoh-listen",
            &endpoint,
            "--zenoh-config",
            server_config.to_str().unwrap(),
        ],
    );
    let client = ZenohClient::connect_with_config(
        std::slice::from_ref(&endpoint),
        "default",
        Some(&client_config),
        options(Duration::from_secs(10)),
    )
    .expect("the server over TLS");
    let mut tau = [0.0; 7];
    client
        .model("panda")
        .unwrap()
        .gravity(&[0.3; 7], &mut tau)
        .unwrap();
    let mut want = [0.0; 7];
    server
        .client()
        .model("panda")
        .unwrap()
        .gravity(&[0.3; 7], &mut want)
        .unwrap();
    assert_eq!(tau, want);
    // Without the CA the client trusts nothing there.
    let untrusting = dir.join("untrusting.json5");
    std::fs::write(&untrusting, r#"{ mode: "peer", listen: { endpoints: [] }, scouting: { multicast: { enabled: false } } }"#).unwrap();
    let refused = ZenohClient::connect_with_config(
        std::slice::from_ref(&endpoint),
        "default",
        Some(&untrusting),
        options(Duration::ZERO),
    );
    assert!(
        refused.is_err(),
        "a client without the CA reached the server"
    );
    drop(server);
    let _ = std::fs::remove_dir_all(&dir);
}
