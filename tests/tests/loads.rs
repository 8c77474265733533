//! Wrenches, the friction switch and payload changes through the real server, a client
//! library handle and torquectl, checked against Pinocchio's numbers
//! (`panda_loads.json`, made by `server/dynamics/tests/data/generators/panda_loads_pinocchio.py`).

use serde_json::Value;
use torqued_client::{Friction, Loads, Payload, Status, Wrench};
use torqued_tests::{reference, relative_error, run_torquectl, ServerProcess};

fn rows(value: &Value, key: &str) -> Vec<Vec<f64>> {
    serde_json::from_value(value["samples"][key].clone()).expect("rows of numbers")
}

fn payload_of(reference: &Value) -> (String, Payload) {
    let p = &reference["payload"];
    let inertia: Vec<Vec<f64>> = serde_json::from_value(p["inertia"].clone()).unwrap();
    let com: Vec<f64> = serde_json::from_value(p["com"].clone()).unwrap();
    (
        p["link"].as_str().unwrap().to_string(),
        Payload {
            mass: p["mass"].as_f64().unwrap(),
            com: [com[0], com[1], com[2]],
            inertia: [
                inertia[0][0],
                inertia[0][1],
                inertia[0][2],
                inertia[1][1],
                inertia[1][2],
                inertia[2][2],
            ],
        },
    )
}

#[test]
fn wrenches_and_payloads_through_the_server_match_pinocchio() {
    let urdf = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../server/dynamics/models/panda_arm.urdf"
    );
    let spec = format!("panda={urdf}");
    let server = ServerProcess::start("loads", &["--model", &spec]);
    let data = reference("panda_loads.json");
    let links: Vec<String> = serde_json::from_value(data["wrench_links"].clone()).unwrap();
    let (qs, vs, accs, taus) = (
        rows(&data, "q"),
        rows(&data, "v"),
        rows(&data, "a"),
        rows(&data, "tau"),
    );
    let wrenches = rows(&data, "wrenches");
    let client = server.client();
    let panda = client.model("panda").unwrap();
    let other = server.client();
    let watcher = other.model("panda").unwrap();
    assert_eq!((panda.model_version(), watcher.model_version()), (0, 0));
    let mut out = [0.0; 7];
    for k in 0..10 {
        let loads = Loads {
            friction: Friction::ServerDefault,
            wrenches: links
                .iter()
                .enumerate()
                .map(|(j, link)| {
                    let w = &wrenches[k][6 * j..6 * j + 6];
                    Wrench {
                        link: link.clone(),
                        force: [w[0], w[1], w[2]],
                        moment: [w[3], w[4], w[5]],
                    }
                })
                .collect(),
        };
        panda
            .inverse_dynamics_with(&qs[k], &vs[k], &accs[k], &loads, &mut out)
            .unwrap();
        let e = relative_error(&out, &rows(&data, "tau_wrench")[k]);
        assert!(e <= 1e-9, "sample {k}: tau with wrenches rel {e:e}");
        panda
            .nonlinear_effects_with(&qs[k], &vs[k], &loads, &mut out)
            .unwrap();
        let e = relative_error(&out, &rows(&data, "nle_wrench")[k]);
        assert!(e <= 1e-9, "sample {k}: nle with wrenches rel {e:e}");
        panda
            .forward_dynamics_with(&qs[k], &vs[k], &taus[k], &loads, &mut out)
            .unwrap();
        let e = relative_error(&out, &rows(&data, "qdd_wrench")[k]);
        assert!(e <= 1e-9, "sample {k}: qdd with wrenches rel {e:e}");
    }
    // A batch carries one set of loads for all its configurations: sample 0's wrenches on 300
    // configurations (samples repeated), each checked against Pinocchio where the sample is 0
    // and against the in-process engine with the same loads elsewhere.
    let loads = Loads {
        friction: Friction::ServerDefault,
        wrenches: links
            .iter()
            .enumerate()
            .map(|(j, link)| Wrench {
                link: link.clone(),
                force: [
                    wrenches[0][6 * j],
                    wrenches[0][6 * j + 1],
                    wrenches[0][6 * j + 2],
                ],
                moment: [
                    wrenches[0][6 * j + 3],
                    wrenches[0][6 * j + 4],
                    wrenches[0][6 * j + 5],
                ],
            })
            .collect(),
    };
    let mut batch = panda
        .batch_with(torqued_client::Operation::InverseDynamics, 300, &loads)
        .unwrap();
    for k in 0..300 {
        let s = k % qs.len();
        batch.push_fields(&[&qs[s], &vs[s], &accs[s]]).unwrap();
    }
    let answer = batch.send().unwrap();
    let e = relative_error(answer.result(0), &rows(&data, "tau_wrench")[0]);
    assert!(e <= 1e-9, "batch with wrenches, configuration 0: rel {e:e}");
    let engine = torqued_dynamics::model::source::load_model(urdf, Default::default()).unwrap();
    let mut engine_loads = torqued_dynamics::loads::Loads::default();
    for (j, link) in links.iter().enumerate() {
        let w = &wrenches[0][6 * j..6 * j + 6];
        engine_loads
            .add_link_wrench(
                &engine,
                engine.link_index(link).unwrap(),
                glam::DVec3::new(w[0], w[1], w[2]),
                glam::DVec3::new(w[3], w[4], w[5]),
            )
            .unwrap();
    }
    let mut engine_data = torqued_dynamics::Data::new(&engine);
    for k in [1, 17, 299] {
        let s = k % qs.len();
        torqued_dynamics::algorithm::rnea::rnea_with_loads(
            &engine,
            &mut engine_data,
            &qs[s],
            &vs[s],
            &accs[s],
            &engine_loads,
            &mut out,
        )
        .unwrap();
        let e = relative_error(answer.result(k), &out);
        assert!(
            e <= 1e-12,
            "batch with wrenches, configuration {k}: rel {e:e}"
        );
    }
    // A tool change: the handle that made it sees the new model and its version from its
    // next answer; the other client's answers and version stay as they were.
    let (link, payload) = payload_of(&data);
    assert_eq!(panda.set_payload(&link, payload).unwrap(), 1);
    let mut mass = [0.0; 49];
    let mut rigid = [0.0; 7];
    for k in 0..10 {
        panda
            .inverse_dynamics(&qs[k], &vs[k], &accs[k], &mut out)
            .unwrap();
        assert_eq!(panda.model_version(), 1);
        let e = relative_error(&out, &rows(&data, "tau_payload")[k]);
        assert!(e <= 1e-9, "sample {k}: tau with payload rel {e:e}");
        panda.mass_matrix(&qs[k], &mut mass).unwrap();
        let e = relative_error(&mass, &rows(&data, "M_payload")[k]);
        assert!(e <= 1e-9, "sample {k}: M with payload rel {e:e}");
        panda
            .forward_dynamics(&qs[k], &vs[k], &taus[k], &mut out)
            .unwrap();
        let e = relative_error(&out, &rows(&data, "qdd_payload")[k]);
        assert!(e <= 1e-9, "sample {k}: qdd with payload rel {e:e}");
        watcher
            .inverse_dynamics(&qs[k], &vs[k], &accs[k], &mut rigid)
            .unwrap();
        assert_eq!(watcher.model_version(), 0);
        let e = relative_error(&rigid, &rows(&data, "tau_payload")[k]);
        assert!(e > 1e-6, "sample {k}: the other client sees the payload");
    }
    // A batch says its version too; the catalog lists no handle's own payload.
    let mut batch = panda
        .batch(torqued_client::Operation::InverseDynamics, 300)
        .unwrap();
    for k in 0..300 {
        let s = k % qs.len();
        batch.push_fields(&[&qs[s], &vs[s], &accs[s]]).unwrap();
    }
    let answer = batch.send().unwrap();
    assert_eq!(answer.model_version(), 1);
    let e = relative_error(answer.result(7), &rows(&data, "tau_payload")[7]);
    assert!(e <= 1e-9, "batch with payload rel {e:e}");
    let listed = server.client().model("panda").unwrap().info().clone();
    assert_eq!((listed.version, listed.payloads.len()), (0, 0));
    // A refused payload changes nothing.
    let negative = Payload {
        mass: -1.0,
        ..payload
    };
    let error = panda.set_payload(&link, negative).unwrap_err();
    assert_eq!(error.status(), Some(Status::InvalidPayload), "{error}");
    assert!(panda.set_payload("no_such_link", payload).is_err());
    panda
        .inverse_dynamics(&qs[0], &vs[0], &accs[0], &mut out)
        .unwrap();
    assert_eq!(panda.model_version(), 1);
    assert!(relative_error(&out, &rows(&data, "tau_payload")[0]) <= 1e-9);
    // Removing it restores the model as loaded (version 2).
    assert_eq!(panda.clear_payload(&link).unwrap(), 2);
    panda
        .inverse_dynamics(&qs[0], &vs[0], &accs[0], &mut out)
        .unwrap();
    let mut expected = [0.0; 7];
    torqued_dynamics::rnea(
        &engine,
        &mut torqued_dynamics::Data::new(&engine),
        &qs[0],
        &vs[0],
        &accs[0],
        &mut expected,
    )
    .unwrap();
    assert!(relative_error(&out, &expected) <= 1e-12);
}

/// torquectl's `--wrench`, `--friction` and `payload` (on a server with `--shared-payloads`),
/// and a wrench on a link the model lacks refused in one line (loads on operations that take
/// none: the hostile-request test).
#[test]
fn torquectl_sends_wrenches_and_changes_payloads() {
    // `torquectl payload` changes every client's model: a server decision.
    let server = ServerProcess::start("loads_cli", &["--model", "panda", "--shared-payloads"]);
    let q = "0,0.1,0,-1,0,1,0";
    let json = |args: &[&str]| -> Value {
        let output = run_torquectl(&server.instance, args, None);
        assert!(
            output.status.success(),
            "{args:?}: {}",
            String::from_utf8_lossy(&output.stderr)
        );
        serde_json::from_slice(&output.stdout).unwrap()
    };
    let rigid = json(&["rnea", "--model", "panda", "--q", q, "--json"]);
    let pushed = json(&[
        "rnea",
        "--model",
        "panda",
        "--q",
        q,
        "--wrench",
        "panda_hand:0,0,-10,0,0,0",
        "--json",
    ]);
    assert_ne!(rigid["tau"], pushed["tau"]);
    // Friction on a model file without any: the same torques.
    let on = json(&[
        "rnea",
        "--model",
        "panda",
        "--q",
        q,
        "--friction",
        "on",
        "--json",
    ]);
    assert_eq!(rigid["tau"], on["tau"]);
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
    assert!(output.status.success());
    assert!(String::from_utf8_lossy(&output.stdout).contains("model version 1"));
    let listed = run_torquectl(&server.instance, &["models"], None);
    assert!(
        String::from_utf8_lossy(&listed.stdout)
            .contains("payload on panda_hand: 2.0000 kg (model version 1)"),
        "{}",
        String::from_utf8_lossy(&listed.stdout)
    );
    let heavier = json(&["rnea", "--model", "panda", "--q", q, "--json"]);
    assert_eq!(heavier["model_version"], 1);
    assert_ne!(heavier["tau"], rigid["tau"]);
    let output = run_torquectl(
        &server.instance,
        &[
            "rnea",
            "--model",
            "panda",
            "--q",
            q,
            "--wrench",
            "nowhere:1,0,0,0,0,0",
        ],
        None,
    );
    assert!(!output.status.success());
    assert!(String::from_utf8_lossy(&output.stderr).contains("no link 'nowhere'"));
}

/// A payload change for every client (`--shared-payloads`) while a large batch is in
/// progress: the batch's answer says which version it was computed with, and its values are
/// that version's (never a mix); later answers carry the new version.
#[test]
fn a_batch_in_progress_during_a_payload_change_is_one_version() {
    let urdf = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../server/dynamics/models/panda_arm.urdf"
    );
    let spec = format!("panda={urdf}");
    let server = ServerProcess::start("loads_race", &["--model", &spec, "--shared-payloads"]);
    let data = reference("panda_loads.json");
    let (qs, vs, accs) = (rows(&data, "q"), rows(&data, "v"), rows(&data, "a"));
    let (link, payload) = payload_of(&data);
    let rigid = torqued_dynamics::model::source::load_model(urdf, Default::default()).unwrap();
    let engine_payload = torqued_dynamics::model::Inertial {
        mass: payload.mass,
        com: glam::DVec3::from_array(payload.com),
        inertia_about_com: {
            let i = payload.inertia;
            glam::DMat3::from_cols_array(&[i[0], i[1], i[2], i[1], i[3], i[4], i[2], i[4], i[5]])
        },
    };
    let loaded = rigid.with_payload(&link, Some(engine_payload)).unwrap();
    let batcher = server.client();
    let batch_handle = batcher.model("panda").unwrap();
    let changer = server.client();
    let change_handle = changer.model("panda").unwrap();
    const COUNT: usize = 200_000;
    let mut batch = batch_handle
        .batch(torqued_client::Operation::InverseDynamics, COUNT)
        .unwrap();
    for k in 0..COUNT {
        let s = k % qs.len();
        batch.push_fields(&[&qs[s], &vs[s], &accs[s]]).unwrap();
    }
    let pending = batch.submit().unwrap();
    assert_eq!(change_handle.set_payload(&link, payload).unwrap(), 1);
    let answer = pending.wait().unwrap();
    let version = answer.model_version();
    let model = match version {
        0 => &rigid,
        1 => &loaded,
        other => panic!("version {other}"),
    };
    let mut engine_data = torqued_dynamics::Data::new(model);
    let mut expected = [0.0; 7];
    for k in [0, 1, 99_999, COUNT - 1] {
        let s = k % qs.len();
        torqued_dynamics::rnea(
            model,
            &mut engine_data,
            &qs[s],
            &vs[s],
            &accs[s],
            &mut expected,
        )
        .unwrap();
        let e = relative_error(answer.result(k), &expected);
        assert!(
            e <= 1e-12,
            "version {version}, configuration {k}: rel {e:e}"
        );
    }
    let mut out = [0.0; 7];
    batch_handle
        .inverse_dynamics(&qs[0], &vs[0], &accs[0], &mut out)
        .unwrap();
    assert_eq!(batch_handle.model_version(), 1);
}
