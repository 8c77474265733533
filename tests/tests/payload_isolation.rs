//! Payloads through the real server: a payload belongs to the client handle that set it, and
//! changes no other client's answers (nor their model version) unless the server was started
//! with `--shared-payloads`; implausible payloads are refused with the bound they break, and
//! leave the model as it was.

use torqued_client::{ClientError, ModelHandle, Operation, Payload, Status};
use torqued_dynamics::model::source::load_model;
use torqued_dynamics::model::Inertial;
use torqued_tests::{relative_error, run_torquectl, ServerProcess};

/// A pose in which the hand's weight loads joint 2 (the shoulder).
const Q: [f64; 7] = [0.0, -0.3, 0.0, -2.2, 0.0, 2.0, 0.8];

/// 50 kg, 10 cm out along the hand's z axis, a solid cube of 20 cm.
fn fifty_kg() -> Payload {
    let moment = 50.0 * (0.2f64 * 0.2 + 0.2 * 0.2) / 12.0;
    Payload {
        mass: 50.0,
        com: [0.0, 0.0, 0.1],
        inertia: [moment, 0.0, 0.0, moment, 0.0, moment],
    }
}

fn gravity(handle: &ModelHandle) -> [f64; 7] {
    let mut tau = [0.0; 7];
    handle.gravity(&Q, &mut tau).unwrap();
    tau
}

/// The in-process engine's gravity torques of the Panda with `payload` on its hand.
fn engine_gravity(payload: Option<Payload>) -> [f64; 7] {
    let mut model = load_model("panda", Default::default()).unwrap();
    if let Some(p) = payload {
        let i = p.inertia;
        let inertial = Inertial {
            mass: p.mass,
            com: glam::DVec3::from_array(p.com),
            inertia_about_com: glam::DMat3::from_cols_array(&[
                i[0], i[1], i[2], i[1], i[3], i[4], i[2], i[4], i[5],
            ]),
        };
        model = model.with_payload("panda_hand", Some(inertial)).unwrap();
    }
    let mut tau = [0.0; 7];
    torqued_dynamics::gravity(
        &model,
        &mut torqued_dynamics::Data::new(&model),
        &Q,
        &mut tau,
    )
    .unwrap();
    tau
}

/// A batch of `count` gravity requests at [`Q`]: every answer, and the batch's model version.
fn gravity_batch(handle: &ModelHandle, count: usize) -> (Vec<[f64; 7]>, u32) {
    let mut batch = handle.batch(Operation::Gravity, count).unwrap();
    for _ in 0..count {
        batch.push(&Q).unwrap();
    }
    let answer = batch.send().unwrap();
    let results = (0..count)
        .map(|k| answer.result(k).try_into().unwrap())
        .collect();
    (results, answer.model_version())
}

#[test]
fn a_payload_changes_only_the_answers_of_the_handle_that_set_it() {
    let server = ServerProcess::start("pl_own", &["--model", "panda"]);
    let (a_client, b_client) = (server.client(), server.client());
    let (a, b) = (
        a_client.model("panda").unwrap(),
        b_client.model("panda").unwrap(),
    );
    // A second handle of A's own client: a payload belongs to a handle, not to a client.
    let a_other = a_client.model("panda").unwrap();
    assert!(!a_client.catalog().shared_payloads);
    let rigid = gravity(&b);
    assert_eq!(gravity(&a), rigid);
    assert!(relative_error(&rigid, &engine_gravity(None)) <= 1e-12);
    assert_eq!((a.model_version(), b.model_version()), (0, 0));

    assert_eq!(a.set_payload("panda_hand", fifty_kg()).unwrap(), 1);
    // A's answers are the model with the payload, under version 1.
    let loaded = gravity(&a);
    assert_eq!(a.model_version(), 1);
    assert!(relative_error(&loaded, &engine_gravity(Some(fifty_kg()))) <= 1e-12);
    assert!(
        (loaded[1] - rigid[1]).abs() > 10.0,
        "joint 2: {} → {}",
        rigid[1],
        loaded[1]
    );
    // B's (and A's other handle's) are the model as loaded, bit for bit, under version 0.
    for (name, handle) in [("B", &b), ("A's other handle", &a_other)] {
        assert_eq!(gravity(handle), rigid, "{name}");
        assert_eq!(handle.model_version(), 0, "{name}");
    }
    // Batches too: on the service thread (64) and shared with the workers (4096).
    for count in [64, 4096] {
        let (results, version) = gravity_batch(&b, count);
        assert_eq!(version, 0, "B's batch of {count}");
        for (k, tau) in results.iter().enumerate() {
            assert!(
                relative_error(tau, &rigid) <= 1e-12,
                "B's batch of {count}, configuration {k}: {tau:?}"
            );
        }
        let (results, version) = gravity_batch(&a, count);
        assert_eq!(version, 1, "A's batch of {count}");
        for (k, tau) in results.iter().enumerate() {
            assert!(
                relative_error(tau, &loaded) <= 1e-12,
                "A's batch of {count}, configuration {k}: {tau:?}"
            );
        }
    }
    // A client that comes later sees the model as loaded, and the catalog lists no payload.
    let c_client = server.client();
    let c = c_client.model("panda").unwrap();
    assert_eq!(gravity(&c), rigid);
    assert_eq!(c.model_version(), 0);
    let listed = c.info();
    assert_eq!((listed.version, listed.payloads.len()), (0, 0));

    // A batch of A's in progress when A changes its payload again finishes with the version it
    // started with; A's answers after it carry the new one.
    const COUNT: usize = 100_000;
    let mut batch = a.batch(Operation::Gravity, COUNT).unwrap();
    for _ in 0..COUNT {
        batch.push(&Q).unwrap();
    }
    let pending = batch.submit().unwrap();
    assert_eq!(a.clear_payload("panda_hand").unwrap(), 2);
    let answer = pending.wait().unwrap();
    assert_eq!(answer.model_version(), 1);
    for k in [0, 1, COUNT / 2, COUNT - 1] {
        assert!(
            relative_error(answer.result(k), &loaded) <= 1e-12,
            "configuration {k} of the batch in progress: {:?}",
            answer.result(k)
        );
    }
    // Removed: A is back to the model as loaded, exactly.
    assert_eq!(gravity(&a), rigid);
    assert_eq!(a.model_version(), 2);
    assert_eq!(gravity(&b), rigid);
    assert_eq!(b.model_version(), 0);
}

#[test]
fn with_shared_payloads_a_payload_changes_every_clients_answers() {
    let server = ServerProcess::start("pl_shared", &["--model", "panda", "--shared-payloads"]);
    let (a_client, b_client) = (server.client(), server.client());
    let (a, b) = (
        a_client.model("panda").unwrap(),
        b_client.model("panda").unwrap(),
    );
    assert!(a_client.catalog().shared_payloads);
    let rigid = gravity(&b);
    assert_eq!(a.set_payload("panda_hand", fifty_kg()).unwrap(), 1);
    let loaded = gravity(&a);
    assert!(relative_error(&loaded, &engine_gravity(Some(fifty_kg()))) <= 1e-12);
    assert!((loaded[1] - rigid[1]).abs() > 10.0);
    assert_eq!(gravity(&b), loaded);
    assert_eq!(b.model_version(), 1);
    let (results, version) = gravity_batch(&b, 4096);
    assert_eq!(version, 1);
    assert!(relative_error(&results[4095], &loaded) <= 1e-12);
    // The catalog lists it for clients that come later.
    let listed = server.client().model("panda").unwrap().info().clone();
    assert_eq!(
        (
            listed.version,
            listed.payloads.len(),
            listed.payloads[0].mass
        ),
        (1, 1, 50.0)
    );
    assert_eq!(b.clear_payload("panda_hand").unwrap(), 2);
    assert_eq!(gravity(&a), rigid);
    assert_eq!(a.model_version(), 2);
}

/// The refusal of `payload` set through `handle`: its status and message.
fn refusal(handle: &ModelHandle, payload: Payload) -> (Status, String) {
    let error: ClientError = handle
        .set_payload("panda_hand", payload)
        .expect_err("an implausible payload is refused");
    (error.status().expect("a server refusal"), error.to_string())
}

#[test]
fn implausible_payloads_are_refused_with_their_bound_and_change_nothing() {
    let server = ServerProcess::start("pl_bounds", &["--model", "panda"]);
    let (a_client, b_client) = (server.client(), server.client());
    let (a, b) = (
        a_client.model("panda").unwrap(),
        b_client.model("panda").unwrap(),
    );
    let (qd, tau) = ([0.1; 7], [1.0; 7]);
    let forward = |handle: &ModelHandle| {
        let mut qdd = [0.0; 7];
        handle.forward_dynamics(&Q, &qd, &tau, &mut qdd).unwrap();
        qdd
    };
    let rigid = forward(&a);
    let bound = 100.0 * a.info().total_mass;
    assert!(bound < 1e4);
    let point = |mass: f64, com: [f64; 3]| Payload {
        mass,
        com,
        inertia: [0.0; 6],
    };
    let near = [0.0, 0.0, 0.1];
    let cases: Vec<(&str, Payload, Status, Vec<String>)> = vec![
        (
            "1e300 kg",
            point(1e300, near),
            Status::InvalidPayload,
            vec![
                "above the bound".into(),
                format!("{} kg", (bound * 1e3).floor() / 1e3),
            ],
        ),
        (
            "NaN kg",
            point(f64::NAN, near),
            Status::NonFiniteInput,
            vec!["value 1 of payload".into()],
        ),
        (
            "an infinite centre of mass",
            point(1.0, [0.0, f64::INFINITY, 0.0]),
            Status::NonFiniteInput,
            vec!["value 3 of payload".into()],
        ),
        (
            "1% above 100 × the robot's mass",
            point(bound * 1.01, near),
            Status::InvalidPayload,
            vec!["above the bound".into(), "100 × the model's mass".into()],
        ),
        (
            "no mass",
            point(0.0, near),
            Status::InvalidPayload,
            vec!["not positive".into()],
        ),
        (
            "a negative mass",
            point(-1.0, near),
            Status::InvalidPayload,
            vec!["not positive".into()],
        ),
        (
            "a centre of mass 11 m away",
            point(1.0, [0.0, 0.0, 11.0]),
            Status::InvalidPayload,
            vec!["centre of mass".into(), "10 m".into()],
        ),
        (
            "moments 0.01 + 0.01 < 0.03",
            Payload {
                inertia: [0.01, 0.0, 0.0, 0.01, 0.0, 0.03],
                ..point(1.0, near)
            },
            Status::InvalidPayload,
            vec!["triangle inequality".into()],
        ),
        (
            "an indefinite inertia",
            Payload {
                inertia: [0.01, 0.02, 0.0, 0.01, 0.0, 0.01],
                ..point(1.0, near)
            },
            Status::InvalidPayload,
            vec!["positive semi-definite".into()],
        ),
    ];
    for (what, payload, status, words) in cases {
        let (got, message) = refusal(&a, payload);
        assert_eq!(got, status, "{what}: {message}");
        for word in words {
            assert!(
                message.contains(&word),
                "{what}: '{word}' not in '{message}'"
            );
        }
        // Nothing changed, for the client that sent it or any other; forward dynamics works.
        for (name, handle) in [("A", &a), ("B", &b)] {
            assert_eq!(forward(handle), rigid, "{name} after {what}");
            assert_eq!(handle.model_version(), 0, "{name} after {what}");
        }
    }
    // Just below the bound is accepted (a heavy load on a small arm, but a plausible one).
    assert_eq!(
        a.set_payload("panda_hand", point(bound * 0.99, near))
            .unwrap(),
        1
    );
    let heavy = forward(&a);
    assert!(heavy.iter().all(|v| v.is_finite()) && heavy != rigid);
    assert_eq!(forward(&b), rigid);
}

/// `torquectl payload` would set a payload for its own handle, which ends with it: on a server
/// without `--shared-payloads` it refuses, saying so.
#[test]
fn torquectl_payload_needs_shared_payloads() {
    let server = ServerProcess::start("pl_cli", &["--model", "panda"]);
    let output = run_torquectl(
        &server.instance,
        &[
            "payload",
            "--model",
            "panda",
            "--link",
            "panda_hand",
            "--mass",
            "2",
        ],
        None,
    );
    assert!(!output.status.success());
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert!(stderr.contains("--shared-payloads"), "{stderr}");
}

/// A handle's payload outlives a server: a server started again on the instance gets it from
/// the handle before the handle's next request, whose answer is the model with the payload
/// (never the model without it under status ok), and a cleared payload is not sent again.
#[test]
fn a_handle_sets_its_payloads_again_on_a_restarted_server() {
    let mut first = ServerProcess::start("pl_restart", &["--model", "panda"]);
    let instance = first.instance.clone();
    let client = torqued_client::Client::connect_with(
        &instance,
        torqued_client::ClientOptions {
            // A restart under load can take seconds: the handle waits for it.
            reattach_timeout: std::time::Duration::from_secs(30),
            timeout: std::time::Duration::from_secs(30),
            ..torqued_client::ClientOptions::default()
        },
    )
    .unwrap();
    let handle = client.model("panda").unwrap();
    let rigid = gravity(&handle);
    assert_eq!(handle.set_payload("panda_hand", fifty_kg()).unwrap(), 1);
    let loaded = gravity(&handle);
    assert!(relative_error(&loaded, &engine_gravity(Some(fifty_kg()))) <= 1e-12);

    for signal in ["KILL", "TERM"] {
        first.stop_with(signal);
        first = ServerProcess::start_on(&instance, &["--model", "panda"]);
        // The call that finds the old server gone may fail; the next is the new server's.
        let mut probe = [0.0; 7];
        let _ = handle.gravity(&Q, &mut probe);
        let after = gravity(&handle);
        assert!(
            relative_error(&after, &loaded) <= 1e-12,
            "after SIG{signal}: {after:?}, with the payload {loaded:?}, without {rigid:?}"
        );
        // The new server's own version (0) plus the handle's change it was sent again.
        assert_eq!(handle.model_version(), 1, "after SIG{signal}");
    }

    // Cleared, it is not sent to the next server.
    handle.clear_payload("panda_hand").unwrap();
    first.stop_with("TERM");
    let _third = ServerProcess::start_on(&instance, &["--model", "panda"]);
    let mut probe = [0.0; 7];
    let _ = handle.gravity(&Q, &mut probe);
    assert_eq!(gravity(&handle), rigid);
    assert_eq!(handle.model_version(), 0);
}
