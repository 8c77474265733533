//! The real torqued server, queried from other processes: reference results, every bad input,
//! concurrency, crashes and shutdown.

use std::time::{Duration, Instant};

use iceoryx2::prelude::*;
use serde_json::{json, Value};
use torqued_client::{ClientError, Operation, Status};
use torqued_shared::attach::{AttachAnswer, AttachRequest};
use torqued_shared::protocol::{RequestHeader, ResponseHeader, PROTOCOL_VERSION};
use torqued_shared::services::{
    attach_service, attacher_wake_event_service, client_model_service_name, iceoryx_config,
    model_service, MAX_HANDLES_PER_CLIENT,
};
use torqued_tests::{
    assert_rows_match, reference, relative_error, run_torquectl, test_data_path, wait_bounded,
    ServerProcess,
};

fn rows(value: &Value, key: &str) -> Vec<Vec<f64>> {
    serde_json::from_value(value["samples"][key].clone()).expect("rows of numbers")
}

/// Panda's reference samples: (q, q̇, q̈, τ) rows.
#[allow(clippy::type_complexity)]
fn panda_reference() -> (Vec<Vec<f64>>, Vec<Vec<f64>>, Vec<Vec<f64>>, Vec<Vec<f64>>) {
    let data = reference("panda_arm.json");
    (
        rows(&data, "q_angle"),
        rows(&data, "v"),
        rows(&data, "a"),
        rows(&data, "tau"),
    )
}

fn tau_rows(output: &std::process::Output) -> Vec<Vec<f64>> {
    assert!(
        output.status.success(),
        "torquectl failed: {}",
        String::from_utf8_lossy(&output.stderr)
    );
    let value: Value = serde_json::from_slice(&output.stdout).expect("JSON output");
    serde_json::from_value(value["tau"].clone()).expect("tau rows")
}

#[test]
fn client_processes_get_reference_torques() {
    let server = ServerProcess::start("reference", &[]);
    for (model, file, q_key, tau_key) in [
        ("panda", "panda_arm.json", "q_angle", "tau"),
        ("ur5", "ur5.json", "q_angle", "tau"),
        ("solo12", "solo12_fixed.json", "q_angle", "tau"),
        ("double_pendulum", "double_pendulum.json", "q_angle", "tau"),
        ("puma560", "dh_puma560_mdh.json", "q", "tau_rigid"),
    ] {
        let data = reference(file);
        let input = json!({"q": data["samples"][q_key], "qd": data["samples"]["v"], "qdd": data["samples"]["a"]});
        // Inverse dynamics and gravity, each from its own torquectl process.
        let out = server.torquectl(
            &["eval", "--model", model, "--input", "-"],
            Some(&input.to_string()),
        );
        assert_rows_match(&tau_rows(&out), &rows(&data, tau_key), 1e-9, model);
        let out = server.torquectl(
            &["eval", "--model", model, "--op", "gravity", "--input", "-"],
            Some(&json!({"q": data["samples"][q_key]}).to_string()),
        );
        assert_rows_match(&tau_rows(&out), &rows(&data, "g"), 1e-9, model);
    }
    // The library from this (separate) process: single calls.
    let client = server.client();
    let panda = client.model("panda").unwrap();
    let (qs, vs, accs, taus) = panda_reference();
    let mut tau = [0.0; 7];
    for k in 0..qs.len() {
        panda
            .inverse_dynamics(&qs[k], &vs[k], &accs[k], &mut tau)
            .unwrap();
        assert!(relative_error(&tau, &taus[k]) <= 1e-9);
    }
}

#[test]
fn batches_are_written_and_read_in_shared_memory() {
    let server = ServerProcess::start(
        "batch",
        &["--model", "panda", "--workers", "2", "--mode", "spin"],
    );
    let client = server.client();
    let panda = client.model("panda").unwrap();
    let (qs, vs, accs, taus) = panda_reference();
    // 50 reference samples repeated to 1000 configurations, split over the workers.
    let count = 1000;
    let mut request = panda.batch(Operation::InverseDynamics, count).unwrap();
    for k in 0..count {
        let s = k % qs.len();
        let config = request.config_mut(k);
        config[..7].copy_from_slice(&qs[s]);
        config[7..14].copy_from_slice(&vs[s]);
        config[14..].copy_from_slice(&accs[s]);
    }
    let response = request.send().unwrap();
    assert_eq!(response.count(), count);
    for k in 0..count {
        assert!(
            relative_error(response.tau(k), &taus[k % qs.len()]) <= 1e-9,
            "config {k}"
        );
    }
}

/// A client that writes headers by hand, to send what the library would refuse to.
struct RawClient {
    node: Node<ipc::Service>,
    port: iceoryx2::port::client::Client<ipc::Service, [f64], RequestHeader, [f64], ResponseHeader>,
    _service: torqued_shared::services::ModelServiceFactory<ipc::Service>,
}

/// A client of the attach service that sends whatever bytes it is given, and wakes the
/// attacher after each request as clients do.
struct AttachClient {
    port: iceoryx2::port::client::Client<ipc::Service, [u8], (), [u8], ()>,
    wake: iceoryx2::port::notifier::Notifier<ipc::Service>,
}

impl AttachClient {
    fn open(node: &Node<ipc::Service>) -> AttachClient {
        let port = attach_service(node, None)
            .unwrap()
            .client_builder()
            .initial_max_slice_len(4096)
            .allocation_strategy(AllocationStrategy::Static)
            .create()
            .unwrap();
        let wake = attacher_wake_event_service(node, None)
            .unwrap()
            .notifier_builder()
            .create()
            .unwrap();
        AttachClient { port, wake }
    }

    /// Sends `request` and returns the server's answer (within 10 s).
    fn ask(&self, request: &[u8]) -> AttachAnswer {
        let pending = self
            .port
            .loan_slice_uninit(request.len())
            .unwrap()
            .write_from_slice(request)
            .send()
            .unwrap();
        self.wake.notify().unwrap();
        let deadline = Instant::now() + Duration::from_secs(10);
        loop {
            if let Some(answer) = pending.receive().unwrap() {
                return serde_json::from_slice(answer.payload()).unwrap();
            }
            assert!(Instant::now() < deadline, "no attach answer");
            std::thread::sleep(Duration::from_micros(50));
        }
    }
}

/// Asks the server to attach `service` as `model` (`dof` degrees of freedom); its answer.
fn attach(node: &Node<ipc::Service>, model: &str, dof: usize, service: &str) -> AttachAnswer {
    let request = serde_json::to_vec(&AttachRequest {
        model: model.to_string(),
        dof,
        nq: dof,
        service: service.to_string(),
    })
    .unwrap();
    AttachClient::open(node).ask(&request)
}

/// A proptest runner with a fixed seed: the same cases on every run.
fn deterministic_runner(cases: u32) -> proptest::test_runner::TestRunner {
    proptest::test_runner::TestRunner::new_with_rng(
        proptest::test_runner::Config {
            cases,
            failure_persistence: None,
            ..proptest::test_runner::Config::default()
        },
        proptest::test_runner::TestRng::deterministic_rng(
            proptest::test_runner::RngAlgorithm::ChaCha,
        ),
    )
}

fn raw_node(instance: &str) -> Node<ipc::Service> {
    NodeBuilder::new()
        .config(&iceoryx_config(instance).unwrap())
        .signal_handling_mode(SignalHandlingMode::Disabled)
        .create::<ipc::Service>()
        .unwrap()
}

impl RawClient {
    /// Its own service and port, attached as `model` (7 dof: Panda).
    fn open(instance: &str, model: &str) -> RawClient {
        let node = raw_node(instance);
        let name = client_model_service_name(&format!("raw-{}", std::process::id()), 0);
        let service = model_service(&node, &name, true).unwrap();
        let port = service
            .client_builder()
            .initial_max_slice_len(64)
            .allocation_strategy(AllocationStrategy::PowerOfTwo)
            .create()
            .unwrap();
        let answer = attach(&node, model, 7, &name);
        assert!(answer.attached, "{answer:?}");
        RawClient {
            node,
            port,
            _service: service,
        }
    }

    fn send(&self, header: RequestHeader, payload: &[f64]) -> (ResponseHeader, Vec<f64>) {
        let mut request = self.port.loan_slice_uninit(payload.len()).unwrap();
        *request.user_header_mut() = header;
        let request = request.write_from_slice(payload);
        let pending = request.send().unwrap();
        let deadline = Instant::now() + Duration::from_secs(10);
        loop {
            if let Some(response) = pending.receive().unwrap() {
                return (*response.user_header(), response.payload().to_vec());
            }
            assert!(Instant::now() < deadline, "no response");
            std::thread::sleep(Duration::from_micros(50));
        }
    }
}

fn header(operation: u32, count: u32, dof: u32) -> RequestHeader {
    RequestHeader {
        operation,
        count,
        dof,
        request_id: 77,
        ..RequestHeader::default()
    }
}

#[test]
fn bad_requests_get_their_status_and_the_server_keeps_serving() {
    let server = ServerProcess::start("bad", &["--model", "panda", "--max-batch", "8"]);
    let raw = RawClient::open(&server.instance, "panda");
    let good = vec![0.1; 21];
    let rnea = Operation::InverseDynamics as u32;
    let status = |h: &ResponseHeader| Status::from_u32(h.status);

    let (h, _) = raw.send(header(rnea, 1, 6), &good[..18]);
    assert_eq!(
        (status(&h), h.detail_expected, h.request_id),
        (Status::DofMismatch, 7, 77)
    );
    let mut nan = good.clone();
    nan[7 + 2] = f64::NAN;
    let (h, _) = raw.send(header(rnea, 1, 7), &nan);
    assert_eq!(status(&h), Status::NonFiniteInput);
    assert_eq!((h.detail_config, h.detail_field, h.detail_index), (0, 1, 2));
    let (h, _) = raw.send(header(rnea, 0, 7), &[]);
    assert_eq!(status(&h), Status::EmptyBatch);
    let (h, _) = raw.send(header(99, 1, 7), &good);
    assert_eq!(status(&h), Status::UnknownOperation);
    let (h, _) = raw.send(header(rnea, 9, 7), &vec![0.0; 9 * 21]);
    assert_eq!((status(&h), h.detail_expected), (Status::BatchTooLarge, 8));
    let (h, _) = raw.send(header(rnea, 2, 7), &good);
    assert_eq!(status(&h), Status::PayloadSizeMismatch);
    let mut old = header(rnea, 1, 7);
    old.version = PROTOCOL_VERSION + 1;
    let (h, _) = raw.send(old, &good);
    assert_eq!(status(&h), Status::VersionMismatch);

    // Still serving, and right.
    let (h, tau) = raw.send(header(rnea, 1, 7), &good);
    assert_eq!(status(&h), Status::Ok);
    assert_eq!(tau.len(), 7);
    // Echo answers count · dof values without computing, never more than its request
    // carries.
    let (h, echoed) = raw.send(header(Operation::Echo as u32, 2, 7), &[1.5; 21]);
    assert_eq!(status(&h), Status::Ok);
    assert_eq!(echoed, vec![1.5; 14]);
    let (h, echoed) = raw.send(header(Operation::Echo as u32, 2, 7), &[1.0, 2.0, 3.0]);
    assert_eq!(status(&h), Status::PayloadSizeMismatch);
    assert_eq!((h.detail_expected, echoed.len()), (14, 0));

    // The library reports the same statuses as typed errors.
    let client = server.client();
    let panda = client.model("panda").unwrap();
    let mut out = [0.0; 7];
    let mut q = [0.0; 7];
    q[4] = f64::INFINITY;
    let err = panda.gravity(&q, &mut out).unwrap_err();
    assert_eq!(err.status(), Some(Status::NonFiniteInput), "{err}");
    assert!(matches!(
        panda.gravity(&[0.0; 6], &mut out),
        Err(ClientError::WrongLength {
            field: "q",
            expected: 7,
            got: 6,
            ..
        })
    ));
    assert!(matches!(
        panda.batch(Operation::Gravity, 0),
        Err(ClientError::BatchSize { .. })
    ));
    assert!(matches!(
        client.model("atlas"),
        Err(ClientError::ModelNotFound { .. })
    ));
    panda.gravity(&[0.0; 7], &mut out).unwrap();
    drop(raw.node);
}

/// Attach requests the server must refuse, each with its reason, while it keeps serving; and
/// lines of handles that were dropped are given back (more handles opened one after another
/// than the server serves at once).
#[test]
fn bad_attach_requests_are_refused_and_departed_handles_free_their_lines() {
    let server = ServerProcess::start("attach", &["--model", "panda"]);
    let node = raw_node(&server.instance);
    let name = client_model_service_name(&format!("attach-{}", std::process::id()), 0);
    let service = model_service(&node, &name, true).unwrap();
    // No client port on the service yet.
    let answer = attach(&node, "panda", 7, &name);
    assert!(!answer.attached);
    assert!(answer.reason.contains("no client port"), "{answer:?}");
    let _port = service
        .client_builder()
        .initial_max_slice_len(64)
        .create()
        .unwrap();
    for (model, dof, service, reason) in [
        ("atlas", 7, name.as_str(), "no model named 'atlas'"),
        (
            "panda",
            6,
            name.as_str(),
            "has 7 degrees of freedom and 7 configuration values here",
        ),
        ("panda", 7, "torqued/catalog", "is not a client's"),
        (
            "panda",
            7,
            "torqued/client/none/0",
            "cannot open the client's service",
        ),
    ] {
        let answer = attach(&node, model, dof, service);
        assert!(!answer.attached, "{model} {dof} {service}: {answer:?}");
        assert!(answer.reason.contains(reason), "{answer:?}");
    }
    // Not JSON at all.
    let answer = AttachClient::open(&node).ask(b"hello");
    assert!(
        answer.reason.contains("not an attach request"),
        "{answer:?}"
    );
    // The right request is served.
    assert!(attach(&node, "panda", 7, &name).attached);

    // 64 handles at most at once: 80 opened and dropped one after another all work.
    let client = server.client();
    let mut tau = [0.0; 7];
    for k in 0..80 {
        let panda = client
            .model("panda")
            .unwrap_or_else(|e| panic!("handle {k}: {e}"));
        panda.gravity(&[0.2; 7], &mut tau).unwrap();
        drop(panda);
        // Its line goes once the server has seen the handle's port leave.
        std::thread::sleep(Duration::from_millis(2));
    }
    assert!(tau.iter().any(|t| t.abs() > 1.0), "{tau:?}");
}

/// One process holds at most `MAX_HANDLES_PER_CLIENT` model handles (a quarter of the default
/// `--max-clients`), however many connections it makes, so that a process opening handles in
/// a loop cannot take every line from the others: the next is refused with the reason, a
/// second connection of the same process too, another process still attaches, and a handle
/// dropped makes room at once.
#[test]
fn one_client_holds_at_most_its_share_of_handles_and_others_still_attach() {
    let server = ServerProcess::start("per-client", &["--model", "panda"]);
    let client = server.client();
    let mut tau = [0.0; 7];
    let mut handles: Vec<_> = (0..MAX_HANDLES_PER_CLIENT)
        .map(|k| {
            client
                .model("panda")
                .unwrap_or_else(|e| panic!("handle {k}: {e}"))
        })
        .collect();
    match client.model("panda") {
        Err(ClientError::AttachRefused { reason, .. }) => assert!(
            reason.contains(&format!("({MAX_HANDLES_PER_CLIENT})")),
            "{reason}"
        ),
        Err(other) => panic!("refused for another reason: {other}"),
        Ok(_) => panic!("handle {} was attached", MAX_HANDLES_PER_CLIENT + 1),
    }
    match server.client().model("panda") {
        Err(ClientError::AttachRefused { reason, .. }) => {
            assert!(reason.contains("one process may"), "{reason}")
        }
        Err(other) => panic!("refused for another reason: {other}"),
        Ok(_) => panic!("a second connection of the process got more handles"),
    }
    let other = server.torquectl(
        &["gravity", "--model", "panda", "--q", "0,0,0,0,0,0,0"],
        None,
    );
    assert!(
        other.status.success(),
        "{}",
        String::from_utf8_lossy(&other.stderr)
    );
    drop(handles.pop());
    let replacement = client
        .model("panda")
        .expect("a handle after one was dropped");
    replacement.gravity(&[0.3; 7], &mut tau).unwrap();
    for handle in &mut handles {
        handle.gravity(&[0.2; 7], &mut tau).unwrap();
    }
    assert!(tau.iter().any(|t| t.abs() > 1.0), "{tau:?}");
}

#[test]
fn non_finite_values_are_located_in_batches_of_every_size() {
    // Two pool threads, so that the large batch is shared by the service thread and a worker.
    let server = ServerProcess::start("nonfinite", &["--model", "panda", "--workers", "2"]);
    let raw = RawClient::open(&server.instance, "panda");
    let rnea = Operation::InverseDynamics as u32;
    let gravity = Operation::Gravity as u32;
    let status = |h: &ResponseHeader| Status::from_u32(h.status);
    // (operation, stride, configurations, bad configuration, field, index): a request for the
    // scalar kernel, two with a partial last lane block, a batch the service thread evaluates
    // alone (256–2047 configurations) and one shared with the pool (from 2048).
    let cases = [
        (rnea, 21, 1, 0, 2, 6),
        (rnea, 21, 20, 19, 0, 3),
        (gravity, 7, 20, 17, 0, 0),
        (rnea, 21, 1000, 700, 2, 5),
        (gravity, 7, 3000, 2999, 0, 6),
    ];
    for (operation, stride, count, config, field, index) in cases {
        let mut payload = vec![0.25; count * stride];
        for (k, value) in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY]
            .iter()
            .enumerate()
        {
            payload[config * stride + field * 7 + index] = *value;
            let (h, tau) = raw.send(header(operation, count as u32, 7), &payload);
            assert_eq!(status(&h), Status::NonFiniteInput, "case {count} {k}");
            assert_eq!(
                (h.detail_config, h.detail_field, h.detail_index),
                (config as u32, field as u32, index as u32)
            );
            assert!(tau.is_empty());
        }
        // The same batch made finite again is answered.
        payload[config * stride + field * 7 + index] = 0.5;
        let (h, tau) = raw.send(header(operation, count as u32, 7), &payload);
        assert_eq!(status(&h), Status::Ok);
        assert_eq!(tau.len(), count * 7);
        assert!(tau.iter().all(|t| t.is_finite()));
    }
    drop(raw.node);
}

#[test]
fn torquectl_reports_errors_in_one_line_with_nonzero_exit() {
    let server = ServerProcess::start("cli", &["--model", "panda"]);
    for args in [
        vec!["rnea", "--model", "atlas", "--q", "0"],
        vec!["gravity", "--model", "panda", "--q", "0,0,0"],
        vec!["gravity", "--model", "panda", "--q", "0,0,0,0,0,0,nan"],
    ] {
        let out = server.torquectl(&args, None);
        assert!(!out.status.success(), "{args:?} succeeded");
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(stderr.trim().lines().count(), 1, "{args:?}: {stderr}");
        assert!(stderr.starts_with("torquectl: "), "{stderr}");
    }
    let out = server.torquectl(
        &["eval", "--model", "panda", "--input", "-"],
        Some(r#"{"q": [[0,0,0,0,0,0,0]], "qd": [[0,0,0,0,0,0,0]], "qdd": [[0,0,0]]}"#),
    );
    assert!(!out.status.success());
    assert!(
        String::from_utf8_lossy(&out.stderr).contains("qdd[0]"),
        "names row and field"
    );
    let out = run_torquectl("e2e_nobody_here", &["models"], None);
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("no torqued server"));
}

#[test]
fn eight_concurrent_client_processes_get_correct_answers() {
    let server = ServerProcess::start("concurrent", &[]);
    let models = [
        "panda",
        "ur5",
        "solo12",
        "puma560",
        "panda",
        "ur5",
        "solo12",
        "double_pendulum",
    ];
    let files = [
        "panda_arm.json",
        "ur5.json",
        "solo12_fixed.json",
        "dh_puma560_mdh.json",
        "panda_arm.json",
        "ur5.json",
        "solo12_fixed.json",
        "double_pendulum.json",
    ];
    let children: Vec<_> = models
        .iter()
        .zip(files)
        .map(|(model, file)| {
            let data = reference(file);
            let q_key = if file.starts_with("dh_") {
                "q"
            } else {
                "q_angle"
            };
            let input = json!({"q": data["samples"][q_key]}).to_string();
            let path = std::env::temp_dir().join(format!(
                "{}_{model}_{}.json",
                server.instance,
                rand_suffix()
            ));
            std::fs::write(&path, input).unwrap();
            let child = std::process::Command::new(torqued_tests::binary("torquectl"))
                .args([
                    "--instance",
                    &server.instance,
                    // As `run_torquectl`: eight clients and the other tests' servers share two
                    // cores here, and the 5 s default was seen to run out.
                    "--timeout",
                    "60",
                    "eval",
                    "--model",
                    model,
                    "--op",
                    "gravity",
                    "--input",
                ])
                .arg(&path)
                .stdout(std::process::Stdio::piped())
                .stderr(std::process::Stdio::piped())
                .spawn()
                .unwrap();
            (child, data, path)
        })
        .collect();
    for (child, data, path) in children {
        let out = wait_bounded(child, Duration::from_secs(60));
        assert_rows_match(&tau_rows(&out), &rows(&data, "g"), 1e-9, "gravity");
        let _ = std::fs::remove_file(path);
    }
}

fn rand_suffix() -> u128 {
    std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .unwrap()
        .as_nanos()
}

#[test]
fn a_crashing_client_does_not_take_the_server_down() {
    use std::io::BufRead;
    let server = ServerProcess::start("crash", &["--model", "panda", "--workers", "2"]);
    for count in [20_000, 300_000, 1_000] {
        // A client killed right after its batch was submitted, before it read the answer.
        let mut child = std::process::Command::new(torqued_tests::binary("crash_client"))
            .args([&server.instance, "panda", &count.to_string()])
            .stdout(std::process::Stdio::piped())
            .spawn()
            .unwrap();
        let mut line = String::new();
        std::io::BufReader::new(child.stdout.take().unwrap())
            .read_line(&mut line)
            .unwrap();
        assert_eq!(
            line.trim(),
            "submitted",
            "the client did not submit its batch"
        );
        child.kill().unwrap();
        let _ = child.wait();
    }
    let client = server.client();
    let panda = client.model("panda").unwrap();
    let mut tau = [0.0; 7];
    panda.gravity(&[0.0; 7], &mut tau).unwrap();
    assert!(tau.iter().any(|t| *t != 0.0), "a real answer: {tau:?}");
}

#[test]
fn sigterm_stops_the_server_cleanly_and_removes_its_services() {
    let mut server = ServerProcess::start("sigterm", &["--model", "panda", "--mode", "wait"]);
    {
        let client = server.client();
        let panda = client.model("panda").unwrap();
        let mut tau = [0.0; 7];
        panda.gravity(&[0.0; 7], &mut tau).unwrap();
    }
    let config = iceoryx_config(&server.instance).unwrap();
    let services = |config: &iceoryx2::config::Config| {
        let mut names = Vec::new();
        <ipc::Service as iceoryx2::service::Service>::list(config, |details| {
            names.push(details.static_details.name().to_string());
            CallbackProgression::Continue
        })
        .unwrap();
        names
    };
    assert!(
        services(&config).iter().any(|n| n == "torqued/attach"),
        "the running server's services are listed: {:?}",
        services(&config)
    );
    let status = server.stop_with("TERM").expect("exited");
    assert!(status.success(), "exit status {status}");
    assert_eq!(
        services(&config),
        Vec::<String>::new(),
        "services left behind"
    );
    let err = torqued_client::Client::connect(&server.instance).unwrap_err();
    assert!(
        matches!(err, ClientError::ServerUnavailable { .. }),
        "{err}"
    );
}

#[test]
fn a_killed_server_is_reported_not_waited_for_forever() {
    let mut server = ServerProcess::start("killed", &["--model", "panda"]);
    let client = torqued_client::Client::connect_with(
        &server.instance,
        torqued_client::ClientOptions {
            timeout: Duration::from_secs(20),
            ..Default::default()
        },
    )
    .unwrap();
    let panda = client.model("panda").unwrap();
    server.stop_with("KILL");
    let started = Instant::now();
    let mut tau = [0.0; 7];
    let err = panda.gravity(&[0.0; 7], &mut tau).unwrap_err();
    assert!(
        matches!(
            err,
            ClientError::ServerGone { .. } | ClientError::Transport(_)
        ),
        "{err}"
    );
    // Reported long before the 20 s timeout would have fired.
    let took = started.elapsed();
    eprintln!("a killed server was reported after {took:?}");
    assert!(took < Duration::from_secs(2), "{took:?}");
}

/// A tree whose sibling joints are declared out of name order, served from its URDF: columns in
/// Pinocchio's order by default, or mapped by name with "joints"; the output names its joints.
#[test]
fn eval_maps_columns_by_joint_name_in_pinocchio_order() {
    let urdf = test_data_path("humanoid_unsorted.urdf");
    let spec = format!("humanoid={}", urdf.display());
    let server = ServerProcess::start("joints", &["--model", &spec]);
    let data = reference("humanoid_unsorted.json");
    let names = |key: &str| -> Vec<String> { serde_json::from_value(data[key].clone()).unwrap() };
    let (pinocchio_order, file_order) = (names("joint_names"), names("file_order"));
    let samples = |key: &str| rows(&data, key);
    let (q, qd, qdd, tau) = (
        samples("q_angle"),
        samples("v"),
        samples("a"),
        samples("tau"),
    );

    // Default: Pinocchio's order, and the output says so.
    let input = json!({"q": q, "qd": qd, "qdd": qdd}).to_string();
    let out = server.torquectl(
        &["eval", "--model", "humanoid", "--input", "-"],
        Some(&input),
    );
    let value: Value = serde_json::from_slice(&out.stdout).expect("JSON output");
    let joints: Vec<String> = serde_json::from_value(value["joints"].clone()).unwrap();
    assert_eq!(joints, pinocchio_order);
    assert_rows_match(&tau_rows(&out), &tau, 1e-9, "humanoid, Pinocchio order");

    // Columns in file order, named: mapped by name, answered in the same order.
    let position: Vec<usize> = file_order
        .iter()
        .map(|name| pinocchio_order.iter().position(|p| p == name).unwrap())
        .collect();
    let permute = |rows: &[Vec<f64>]| -> Vec<Vec<f64>> {
        rows.iter()
            .map(|row| position.iter().map(|&p| row[p]).collect())
            .collect()
    };
    let input = json!({
        "joints": file_order,
        "q": permute(&q),
        "qd": permute(&qd),
        "qdd": permute(&qdd),
    })
    .to_string();
    let out = server.torquectl(
        &["eval", "--model", "humanoid", "--input", "-"],
        Some(&input),
    );
    let value: Value = serde_json::from_slice(&out.stdout).expect("JSON output");
    let joints: Vec<String> = serde_json::from_value(value["joints"].clone()).unwrap();
    assert_eq!(joints, file_order);
    assert_rows_match(
        &tau_rows(&out),
        &permute(&tau),
        1e-9,
        "humanoid, named columns",
    );

    // The in-process evaluation agrees, column for column.
    let local = torqued_tests::run_binary(
        "torqued",
        &["eval", "--model", &spec, "--input", "-"],
        Some(&input),
    );
    assert_rows_match(
        &tau_rows(&local),
        &permute(&tau),
        1e-9,
        "torqued eval, named columns",
    );

    // A name the model lacks, a missing one, a duplicate: errors that say which.
    let mut wrong = file_order.clone();
    wrong[3] = "no_such_joint".into();
    let mut missing = file_order.clone();
    missing.pop();
    let mut twice = file_order.clone();
    twice[1] = twice[0].clone();
    for (joints, says) in [
        (wrong, "no_such_joint"),
        (missing, "missing"),
        (twice, "twice"),
    ] {
        let input = json!({"joints": joints, "q": [vec![0.0; 14]], "qd": [vec![0.0; 14]], "qdd": [vec![0.0; 14]]});
        let out = server.torquectl(
            &["eval", "--model", "humanoid", "--input", "-"],
            Some(&input.to_string()),
        );
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert!(!out.status.success() && stderr.contains(says), "{stderr}");
    }
}

/// `torqued eval` (in process) and `torquectl eval` (through the server) refuse an empty batch
/// with the same message.
#[test]
fn both_evals_treat_an_empty_batch_the_same_way() {
    let server = ServerProcess::start("empty", &["--model", "panda"]);
    let input = json!({"q": [], "qd": [], "qdd": []}).to_string();
    let remote = server.torquectl(&["eval", "--model", "panda", "--input", "-"], Some(&input));
    let local = torqued_tests::run_binary(
        "torqued",
        &["eval", "--model", "panda", "--input", "-"],
        Some(&input),
    );
    for out in [&remote, &local] {
        assert!(!out.status.success());
        assert!(String::from_utf8_lossy(&out.stderr).contains("no configuration"));
    }
}

/// A batch is sent only when every value was written by its writer: a partly written loan is
/// refused before it leaves the process, and `values_mut` never shows unwritten memory.
#[test]
fn a_batch_with_unwritten_values_is_never_sent() {
    let server = ServerProcess::start("unwritten", &["--model", "panda"]);
    let client = server.client();
    let panda = client.model("panda").unwrap();
    let config = [0.2; 21];
    let mut request = panda.batch(Operation::InverseDynamics, 3).unwrap();
    request.push(&config).unwrap();
    request.push(&config).unwrap();
    assert!(matches!(
        request.push(&config[..20]),
        Err(ClientError::WrongBatchLength { .. })
    ));
    assert_eq!(request.configs_written(), 2);
    let err = request.submit().unwrap_err();
    assert!(
        matches!(
            err,
            ClientError::Unwritten {
                written: 2,
                count: 3
            }
        ),
        "{err}"
    );
    // Pushed in full: sent, and every answer is the same configuration's.
    let mut request = panda.batch(Operation::InverseDynamics, 3).unwrap();
    for _ in 0..3 {
        request.push(&config).unwrap();
    }
    assert!(matches!(
        request.push(&config),
        Err(ClientError::BatchFull { count: 3 })
    ));
    let response = request.send().unwrap();
    assert_eq!(response.count(), 3);
    assert_eq!(response.tau(0), response.tau(2));
    // values_mut initialises what was not written: a fresh loan reads as zeros, whatever an
    // earlier request left in the shared memory.
    let mut request = panda.batch(Operation::InverseDynamics, 3).unwrap();
    request.push(&config).unwrap();
    let values = request.values_mut();
    assert_eq!(&values[..21], &config);
    assert!(values[21..].iter().all(|v| *v == 0.0));
}

/// A server that is there but stopped (SIGSTOP) is reported as such, not as "no server".
#[test]
fn a_stopped_server_is_reported_as_not_answering() {
    let mut server = ServerProcess::start("stopped", &["--model", "panda"]);
    let pid = server.pid().to_string();
    let signal = |name: &str| {
        let status = std::process::Command::new("kill")
            .args([name, &pid])
            .status()
            .unwrap();
        assert!(status.success());
    };
    signal("-STOP");
    let out = std::process::Command::new(torqued_tests::binary("torquectl"))
        .args(["--instance", &server.instance, "--timeout", "0.5", "models"])
        .output()
        .unwrap();
    signal("-CONT");
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success());
    assert!(
        stderr.contains("exists") && stderr.contains("did not answer within 500 ms"),
        "{stderr}"
    );
    assert!(!stderr.contains("no torqued server"), "{stderr}");
    server.stop_with("TERM");
}

/// `torquectl bench` works on a served model that is not a built-in: through the server from
/// the catalog alone, and with its in-process baselines when given the file.
#[test]
fn bench_works_on_any_served_model() {
    let urdf = test_data_path("humanoid_unsorted.urdf");
    let spec = format!("humanoid={}", urdf.display());
    let server = ServerProcess::start("benchany", &["--model", &spec]);
    let path = urdf.display().to_string();
    let throughput = |extra: &[&str]| -> Value {
        let mut args = vec![
            "bench",
            "throughput",
            "--model",
            "humanoid",
            "--batch",
            "64",
            "--seconds",
            "0.2",
            "--json",
        ];
        args.extend_from_slice(extra);
        let out = server.torquectl(&args, None);
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        serde_json::from_slice(&out.stdout).unwrap()
    };
    let without = throughput(&[]);
    assert!(without["configs_per_s"].as_f64().unwrap() > 0.0);
    assert!(without["in_process_configs_per_s"].is_null());
    let with = throughput(&["--model-file", &path]);
    assert!(with["in_process_configs_per_s"].as_f64().unwrap() > 0.0);
    let out = server.torquectl(
        &[
            "bench",
            "latency",
            "--model",
            "humanoid",
            "--n",
            "300",
            "--warmup",
            "50",
            "--model-file",
            &path,
            "--json",
        ],
        None,
    );
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let latency: Value = serde_json::from_slice(&out.stdout).unwrap();
    assert!(latency["in_process"]["p50_us"].as_f64().unwrap() > 0.0);
    // A file that is not the served model is refused.
    let other = test_data_path("../../models/ur5.urdf");
    let out = server.torquectl(
        &[
            "bench",
            "throughput",
            "--model",
            "humanoid",
            "--batch",
            "64",
            "--seconds",
            "0.2",
            "--model-file",
            &other.display().to_string(),
        ],
        None,
    );
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("is not the served model"));
}

/// Finite inputs that overflow (q̇ = 1e200) are a status naming configuration and dof, never
/// an ok answer full of NaN — for a single request and inside batches of every route.
#[test]
fn an_overflowing_result_is_a_status_not_an_answer() {
    let server = ServerProcess::start("overflow", &["--model", "panda", "--workers", "2"]);
    let client = server.client();
    let panda = client.model("panda").unwrap();
    let mut tau = [0.0; 7];
    let err = panda
        .inverse_dynamics(&[0.1; 7], &[1e200; 7], &[0.0; 7], &mut tau)
        .unwrap_err();
    match err {
        ClientError::Rejected { status, header } => {
            assert_eq!(status, Status::NonFiniteResult);
            assert_eq!(header.detail_config, 0);
        }
        other => panic!("{other}"),
    }
    for (count, bad) in [(5, 3), (300, 123), (4096, 4000)] {
        let mut request = panda.batch(Operation::InverseDynamics, count).unwrap();
        for k in 0..count {
            let mut config = [0.1; 21];
            if k == bad {
                config[7 + 2] = 1e200; // q̇ of joint 2
            }
            request.push(&config).unwrap();
        }
        match request.send().unwrap_err() {
            ClientError::Rejected { status, header } => {
                assert_eq!(status, Status::NonFiniteResult, "{count}");
                assert_eq!(header.detail_config as usize, bad, "{count}");
            }
            other => panic!("{count}: {other}"),
        }
    }
    // The server still answers.
    panda.gravity(&[0.0; 7], &mut tau).unwrap();
}

/// A duplicate or over-long model name is refused at start-up with a message that says so.
#[test]
fn duplicate_and_overlong_model_names_are_refused_truthfully() {
    let long = format!("{}=panda", "x".repeat(65));
    for (args, says) in [
        (vec!["--model", "panda", "--model", "panda"], "served twice"),
        (vec!["--model", long.as_str()], "too long"),
    ] {
        let out = std::process::Command::new(torqued_tests::binary("torqued"))
            .args([
                "--instance",
                &torqued_tests::unique_instance("names"),
                "serve",
            ])
            .args(&args)
            .output()
            .unwrap();
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert!(!out.status.success() && stderr.contains(says), "{stderr}");
        assert!(!stderr.contains("another torqued"), "{stderr}");
    }
}

/// The instance's root directory is private: created owner-only, and one that exists open to
/// others or owned by another user is refused with a message saying why.
#[test]
fn the_root_directory_is_private_and_foreign_ones_are_refused() {
    use std::os::unix::fs::{MetadataExt, PermissionsExt};
    let server = ServerProcess::start("private", &["--model", "double_pendulum"]);
    let dir = torqued_shared::services::root_dir(&server.instance);
    let meta = std::fs::metadata(&dir).unwrap();
    assert_eq!(meta.mode() & 0o777, 0o700, "{dir}");
    drop(server);

    let start = |instance: &str| {
        std::process::Command::new(torqued_tests::binary("torqued"))
            .args([
                "--instance",
                instance,
                "serve",
                "--model",
                "double_pendulum",
            ])
            .output()
            .unwrap()
    };
    // Open to others.
    let loose = torqued_tests::unique_instance("loose");
    let loose_dir = torqued_shared::services::root_dir(&loose);
    std::fs::create_dir_all(&loose_dir).unwrap();
    std::fs::set_permissions(&loose_dir, std::fs::Permissions::from_mode(0o777)).unwrap();
    let out = start(&loose);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        !out.status.success() && stderr.contains("mode 777"),
        "{stderr}"
    );
    let _ = std::fs::remove_dir_all(&loose_dir);
    // Owned by someone else (needs the right to give a directory away: root).
    let foreign = torqued_tests::unique_instance("foreign");
    let foreign_dir = torqued_shared::services::root_dir(&foreign);
    std::fs::create_dir_all(&foreign_dir).unwrap();
    std::fs::set_permissions(&foreign_dir, std::fs::Permissions::from_mode(0o700)).unwrap();
    match std::os::unix::fs::chown(&foreign_dir, Some(65534), None) {
        Ok(()) => {
            let out = start(&foreign);
            let stderr = String::from_utf8_lossy(&out.stderr);
            assert!(
                !out.status.success() && stderr.contains("owned by uid 65534"),
                "{stderr}"
            );
        }
        Err(e) => eprintln!(
            "NOTE: the foreign-owner case was not checked here: cannot chown ({e}); run as root"
        ),
    }
    let _ = std::fs::remove_dir_all(&foreign_dir);
}

/// What an instance leaves: nothing after a clean exit; after a SIGKILL, `torqued cleanup`
/// removes what the dead server left.
#[test]
fn a_clean_exit_leaves_nothing_and_cleanup_removes_a_dead_servers_leftovers() {
    let leftovers = |instance: &str| -> Vec<String> {
        let mut found: Vec<String> = std::fs::read_dir("/dev/shm")
            .unwrap()
            .filter_map(|e| e.ok()?.file_name().into_string().ok())
            .filter(|n| n.starts_with(&format!("tqd_{instance}_")))
            .collect();
        let dir = torqued_shared::services::root_dir(instance);
        if std::path::Path::new(&dir).exists() {
            found.push(dir);
        }
        found
    };
    let mut server = ServerProcess::start("leftovers", &["--model", "double_pendulum"]);
    let instance = server.instance.clone();
    {
        let client = server.client();
        let pendulum = client.model("double_pendulum").unwrap();
        let mut tau = [0.0; 2];
        pendulum.gravity(&[0.1, 0.2], &mut tau).unwrap();
    }
    assert!(
        !leftovers(&instance).is_empty(),
        "a running instance has files"
    );
    assert!(server.stop_with("TERM").expect("exited").success());
    assert_eq!(
        leftovers(&instance),
        Vec::<String>::new(),
        "after a clean exit"
    );

    let mut server = ServerProcess::start("leftovers", &["--model", "double_pendulum"]);
    let instance = server.instance.clone();
    server.stop_with("KILL");
    assert!(
        !leftovers(&instance).is_empty(),
        "a killed server leaves files"
    );
    let out = std::process::Command::new(torqued_tests::binary("torqued"))
        .args(["--instance", &instance, "cleanup"])
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert_eq!(
        leftovers(&instance),
        Vec::<String>::new(),
        "after torqued cleanup"
    );
}

/// The protocol's rules, restated here (not taken from the server): the status a request
/// must get from a server of a 7-dof model with a batch limit of `max_batch`, for payloads of
/// finite values in ±1e3 (no overflow) unless `non_finite` is true.
fn expected_status(
    header: &RequestHeader,
    payload: &[f64],
    links: usize,
    max_batch: u32,
    set_payload_offered: bool,
) -> Status {
    let (count, dof) = (header.count as usize, 7usize);
    if header.version != PROTOCOL_VERSION {
        return Status::VersionMismatch;
    }
    // Inverse dynamics, gravity, echo, mass matrix, nonlinear effects, forward dynamics,
    // set-payload, frames, Jacobian, centre of mass.
    let stride = match header.operation {
        1 | 6 => Some(3 * dof),
        2 | 4 | 8 | 9 | 10 => Some(dof),
        3 | 7 => None,
        5 => Some(2 * dof),
        _ => return Status::UnknownOperation,
    };
    if header.dof as usize != dof {
        return Status::DofMismatch;
    }
    if count == 0 {
        return Status::EmptyBatch;
    }
    // Kinematics names its links after the configurations: frames at least one, a Jacobian
    // one (and a known reference frame), everything else none.
    let named = header.links as usize;
    let query_fits = match header.operation {
        8 => named >= 1,
        9 => named == 1 && header.reference <= 2,
        _ => named == 0,
    };
    if !query_fits {
        return Status::InvalidQuery;
    }
    // A response slot holds max(max_batch, dof) · dof values; M has dof² per configuration,
    // frames 12 per link, a Jacobian 6 · dof, the centre of mass 3 + 3 · dof.
    let out_stride = match header.operation {
        4 => dof * dof,
        8 => 12 * named,
        9 => 6 * dof,
        10 => 3 + 3 * dof,
        _ => dof,
    };
    let limit = if out_stride > dof {
        (max_batch.max(dof as u32) as usize * dof / out_stride) as u32
    } else {
        max_batch
    };
    if header.count > limit {
        return Status::BatchTooLarge;
    }
    let takes_loads = matches!(header.operation, 1 | 5 | 6);
    let named_links = &payload[payload.len().saturating_sub(named)..];
    if header.friction > 2 || (!takes_loads && (header.friction != 0 || header.wrench_count != 0)) {
        return Status::InvalidLoads;
    }
    let configs_len = match (header.operation, stride) {
        (7, _) if count != 1 => return Status::BatchTooLarge,
        (7, _) => 11,
        (_, Some(stride)) => count * stride,
        (_, None) if payload.len() < count * dof => return Status::PayloadSizeMismatch,
        (_, None) => payload.len(),
    };
    if payload.len() != configs_len + 7 * header.wrench_count as usize + named {
        return Status::PayloadSizeMismatch;
    }
    let is_link = |v: f64| v >= 0.0 && v.fract() == 0.0 && v < links as f64;
    if header.operation == 7 && !set_payload_offered {
        return Status::Unsupported; // over Zenoh: a payload belongs to a client handle
    }
    if header.operation == 7 {
        // Checked values first, then the link; these payloads never name a link with valid
        // mass properties (value 0 is −1).
        return if payload.iter().any(|v| !v.is_finite()) {
            Status::NonFiniteInput
        } else if !is_link(payload[0]) {
            Status::UnknownLink
        } else {
            Status::InvalidPayload
        };
    }
    for wrench in payload[configs_len..payload.len() - named].chunks(7) {
        if wrench.iter().any(|v| !v.is_finite()) {
            return Status::NonFiniteInput;
        }
        if !is_link(wrench[0]) {
            return Status::UnknownLink;
        }
    }
    if header.operation == 3 {
        return Status::Ok; // echo computes nothing, checks no value
    }
    if named_links.iter().any(|&v| !is_link(v)) {
        return Status::UnknownLink;
    }
    if payload[..configs_len].iter().any(|v| !v.is_finite()) {
        Status::NonFiniteInput
    } else {
        Status::Ok
    }
}

/// Randomised attach requests (any bytes, and JSON with any model, dof and service name) are
/// each answered with a refusal and its reason; the server keeps attaching real clients.
#[test]
fn randomised_attach_requests_are_refused_with_a_reason() {
    use proptest::prelude::*;
    let server = ServerProcess::start("attach-fuzz", &["--model", "panda"]);
    let node = raw_node(&server.instance);
    let client = AttachClient::open(&node);
    let name = prop_oneof![
        Just("panda".to_string()),
        Just("atlas".to_string()),
        Just(String::new()),
        "[a-z/]{0,20}",
        ".{0,80}",
    ];
    let service = prop_oneof![
        Just("torqued/catalog".to_string()),
        Just("torqued/attach".to_string()),
        Just("torqued/client/".to_string()),
        "torqued/client/[a-z0-9-]{0,20}/[0-9]{1,3}",
        ".{0,900}",
    ];
    let json = (name, 0usize..20, service).prop_map(|(model, dof, service)| {
        serde_json::to_vec(&AttachRequest {
            model,
            dof,
            nq: dof,
            service,
        })
        .unwrap()
    });
    let strategy = prop_oneof![
        json,
        proptest::collection::vec(any::<u8>(), 0..1500),
        Just(b"{}".to_vec()),
        Just(br#"{"model": "panda", "dof": 7}"#.to_vec()),
    ];
    deterministic_runner(200)
        .run(&strategy, |request| {
            let answer = client.ask(&request);
            prop_assert!(!answer.attached, "{:?}", answer);
            prop_assert!(!answer.reason.is_empty());
            Ok(())
        })
        .unwrap();
    let mut tau = [0.0; 7];
    server
        .client()
        .model("panda")
        .unwrap()
        .gravity(&[0.3; 7], &mut tau)
        .unwrap();
    assert!(tau.iter().any(|t| t.abs() > 1.0), "{tau:?}");
}

/// Randomised hostile requests against a live server: every header field and payload length
/// gets the status the protocol prescribes, the request id comes back, an ok answer has
/// count · dof values and an error none, and the server keeps serving.
#[test]
fn randomised_hostile_requests_get_the_prescribed_status() {
    let server = ServerProcess::start("fuzz", &["--model", "panda", "--max-batch", "4"]);
    let raw = RawClient::open(&server.instance, "panda");
    hostile_requests_get_the_prescribed_status(&server, &|h, p| raw.send(h, p), true);
}

/// The same requests over Zenoh get the same statuses (set-payload aside: not offered there).
#[test]
fn randomised_hostile_requests_over_zenoh_get_the_prescribed_status() {
    let port = torqued_tests::free_port();
    let endpoint = format!("tcp/127.0.0.1:{port}");
    let server = ServerProcess::start(
        "fuzz-zenoh",
        &[
            "--model",
            "panda",
            "--max-batch",
            "4",
            "--zenoh-listen",
            &endpoint,
        ],
    );
    let raw = torqued_tests::RawZenohClient::open(&endpoint, "panda");
    hostile_requests_get_the_prescribed_status(&server, &|h, p| raw.send(h, p), false);
    // Queries that are not requests: no header, a header of the wrong length, values that are
    // not whole f64.
    let status = |attachment: Option<Vec<u8>>, payload: Vec<u8>| {
        Status::from_u32(raw.send_bytes(attachment, payload).status)
    };
    assert_eq!(status(None, vec![0; 8]), Status::VersionMismatch);
    assert_eq!(
        status(Some(vec![1, 2, 3]), vec![0; 8]),
        Status::VersionMismatch
    );
    let header = RequestHeader {
        operation: 2,
        count: 1,
        dof: 7,
        ..RequestHeader::default()
    };
    assert_eq!(
        status(Some(header.to_le_bytes().to_vec()), vec![0; 13]),
        Status::PayloadSizeMismatch
    );
    // Still serving over both transports.
    let (got, values) = raw.send(header, &[0.1; 7]);
    assert_eq!(Status::from_u32(got.status), Status::Ok);
    assert_eq!(values.len(), 7);
}

/// A transport's way of sending one request and waiting for its answer.
type Send<'a> = &'a dyn Fn(RequestHeader, &[f64]) -> (ResponseHeader, Vec<f64>);

/// Sends 600 randomised requests through `send` and checks each answer against
/// [`expected_status`].
fn hostile_requests_get_the_prescribed_status(
    server: &ServerProcess,
    send: Send<'_>,
    set_payload_offered: bool,
) {
    use proptest::prelude::*;
    const MAX_BATCH: u32 = 4;
    let links = torqued_dynamics::model::source::load_model("panda", Default::default())
        .unwrap()
        .link_names()
        .len();
    let field = prop_oneof![
        Just(0u32),
        Just(1),
        Just(2),
        Just(3),
        Just(4),
        Just(7),
        Just(MAX_BATCH + 1),
        Just(u32::MAX),
        0u32..30,
    ];
    // Weighted towards valid fields, so that each check is reached with the others passing.
    let strategy = (
        prop_oneof![8 => Just(PROTOCOL_VERSION), 1 => Just(0u32), 1 => Just(PROTOCOL_VERSION + 1)],
        prop_oneof![4 => 1u32..=10, 1 => field.clone()],
        prop_oneof![3 => 1u32..=MAX_BATCH, 1 => field.clone()],
        prop_oneof![4 => Just(7u32), 1 => field],
        any::<u64>(),
        // Any length, and the lengths that fit a count of 1 to 4 and up to two wrenches (so
        // that ok answers and non-finite values are reached too).
        prop_oneof![
            0usize..90,
            (1usize..5, 0usize..3).prop_map(|(c, w)| 21 * c + 7 * w),
            (1usize..5, 0usize..3).prop_map(|(c, w)| 14 * c + 7 * w),
            (1usize..5, 0usize..3).prop_map(|(c, w)| 7 * c + 7 * w),
            Just(11usize)
        ],
        proptest::option::of(0usize..90),
        (
            prop_oneof![6 => Just(0u32), 1 => 1u32..=2, 1 => Just(3u32), 1 => any::<u32>()],
            prop_oneof![6 => Just(0u32), 2 => 1u32..=2, 1 => any::<u32>()],
            // The link the first wrench names (others follow the payload's pattern).
            prop_oneof![
                Just(-1.0f64),
                Just(0.0),
                Just(7.0),
                Just(12.0),
                Just(2.5),
                Just(1e9)
            ],
        ),
    );
    let seen = std::cell::RefCell::new(std::collections::BTreeMap::<u32, usize>::new());
    // A fixed seed: the same 600 cases on every run (the check that every status was reached
    // must not depend on luck).
    let mut runner = deterministic_runner(600);
    runner
        .run(
            &strategy,
            |(
                version,
                operation,
                count,
                dof,
                request_id,
                len,
                bad_at,
                (friction, wrench_count, link),
            )| {
                let header = RequestHeader {
                    version,
                    operation,
                    count,
                    dof,
                    request_id,
                    friction,
                    wrench_count,
                    // Kinematics requests: the centre of mass names no link; frames and a
                    // Jacobian without one are refused.
                    ..RequestHeader::default()
                };
                let mut payload: Vec<f64> = (0..len)
                    .map(|i| ((i * 37) % 200) as f64 / 100.0 - 1.0)
                    .collect();
                // Where the wrenches would start, if this is a well-formed loaded request.
                let wrenches_at = len.checked_sub(7 * wrench_count.min(1000) as usize);
                if let Some(at) = wrenches_at.filter(|&at| at < len && operation != 7) {
                    payload[at] = link;
                }
                if let Some(at) = bad_at.filter(|&at| at < len) {
                    payload[at] = f64::NAN;
                }
                let want =
                    expected_status(&header, &payload, links, MAX_BATCH, set_payload_offered);
                let (got, values) = send(header, &payload);
                *seen.borrow_mut().entry(got.status).or_default() += 1;
                prop_assert_eq!(got.request_id, request_id);
                prop_assert_eq!(
                    Status::from_u32(got.status),
                    want,
                    "{:?} len {}",
                    header,
                    len
                );
                let want_len = if want == Status::Ok {
                    count as usize
                        * match operation {
                            4 => 49,
                            10 => 24,
                            _ => 7,
                        }
                } else {
                    0
                };
                prop_assert_eq!(values.len(), want_len);
                if operation == 3 {
                    // Echo sends back the request's first count · dof values, as they were.
                    let sent = &payload[..values.len()];
                    prop_assert!(values
                        .iter()
                        .zip(sent)
                        .all(|(a, b)| a.to_bits() == b.to_bits()));
                } else {
                    prop_assert!(values.iter().all(|v| v.is_finite()));
                }
                Ok(())
            },
        )
        .unwrap();
    // A wrench on a link the model does not have (the randomised cases reach it mostly
    // through set-payload requests, which Zenoh does not offer).
    let header = RequestHeader {
        operation: 1,
        count: 1,
        dof: 7,
        request_id: 77,
        wrench_count: 1,
        ..RequestHeader::default()
    };
    let mut payload = vec![0.1; 21];
    payload.extend([1e9, 0.0, 0.0, -10.0, 0.0, 0.0, 0.0]);
    let want = expected_status(&header, &payload, links, MAX_BATCH, set_payload_offered);
    assert_eq!(want, Status::UnknownLink);
    let (got, values) = send(header, &payload);
    assert_eq!(Status::from_u32(got.status), want);
    assert!(values.is_empty());
    seen.borrow_mut().insert(got.status, 1);
    // A set-payload request of a negative mass: refused by the model, or not offered.
    let header = RequestHeader {
        operation: 7,
        count: 1,
        dof: 7,
        request_id: 78,
        ..RequestHeader::default()
    };
    let payload = [0.0, -1.0, 0.0, 0.0, 0.0, 0.01, 0.0, 0.0, 0.01, 0.0, 0.01];
    let want = expected_status(&header, &payload, links, MAX_BATCH, set_payload_offered);
    let (got, _) = send(header, &payload);
    assert_eq!(Status::from_u32(got.status), want);
    seen.borrow_mut().insert(got.status, 1);
    // The cases reached every status a client can cause here.
    let seen = seen.into_inner();
    let set_payload_status = if set_payload_offered {
        Status::InvalidPayload
    } else {
        Status::Unsupported
    };
    for status in [
        Status::Ok,
        Status::DofMismatch,
        Status::NonFiniteInput,
        Status::UnknownOperation,
        Status::BatchTooLarge,
        Status::VersionMismatch,
        Status::PayloadSizeMismatch,
        Status::EmptyBatch,
        Status::UnknownLink,
        Status::InvalidLoads,
        Status::InvalidQuery,
        set_payload_status,
    ] {
        assert!(
            seen.contains_key(&(status as u32)),
            "{status:?} never reached: {seen:?}"
        );
    }
    // Still serving, and right.
    let client = server.client();
    let panda = client.model("panda").unwrap();
    let (qs, vs, accs, taus) = panda_reference();
    let mut tau = [0.0; 7];
    panda
        .inverse_dynamics(&qs[0], &vs[0], &accs[0], &mut tau)
        .unwrap();
    assert!(relative_error(&tau, &taus[0]) <= 1e-9);
}
