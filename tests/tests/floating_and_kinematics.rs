//! A free-flyer model and kinematics through the real server, in another process: every
//! dynamics operation of a floating quadruped, frames, Jacobians in the three reference frames
//! and the centre of mass, single calls and batches of the client library, `torquectl` and
//! `torqued eval`, against Pinocchio's reference data (`solo12_floating.json`,
//! `panda_arm_kinematics.json`) to 1e-9 relative; and the refusals a floating model adds.

use serde_json::Value;
use torqued_client::{ClientError, KinematicsQuery, Operation, Reference, Status};
use torqued_tests::{
    assert_rows_match, reference, run_binary, test_data_path, unique_instance, ServerProcess,
};

const TOLERANCE: f64 = 1e-9;

fn rows(value: &Value, key: &str) -> Vec<Vec<f64>> {
    value["samples"][key]
        .as_array()
        .unwrap()
        .iter()
        .map(|row| {
            row.as_array()
                .unwrap()
                .iter()
                .map(|x| x.as_f64().unwrap())
                .collect()
        })
        .collect()
}

fn numbers(value: &Value) -> Vec<f64> {
    value
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_f64().unwrap())
        .collect()
}

#[test]
fn a_floating_quadruped_through_the_server_matches_pinocchio() {
    let server = ServerProcess::start(
        "floating",
        &["--model", "solo12", "--root-joint", "solo12=free-flyer"],
    );
    let data = reference("solo12_floating.json");
    let (q, v, a) = (rows(&data, "q_angle"), rows(&data, "v"), rows(&data, "a"));
    let (tau, g, nle) = (
        rows(&data, "tau"),
        rows(&data, "gravity"),
        rows(&data, "nle"),
    );
    let (m, qdd) = (rows(&data, "M"), rows(&data, "qdd"));
    let client = server.client();
    let solo = client.model("solo12").unwrap();
    assert_eq!(
        (solo.nq(), solo.dof(), solo.root_joint()),
        (19, 18, "free-flyer")
    );
    let mut out = vec![0.0; 18];
    let mut got = Vec::new();
    for k in 0..q.len() {
        solo.inverse_dynamics(&q[k], &v[k], &a[k], &mut out)
            .unwrap();
        got.push(out.clone());
    }
    assert_rows_match(&got, &tau, TOLERANCE, "rnea, single");

    // Every operation as one batch of all samples.
    let batch = |fields: &[&Vec<Vec<f64>>]| -> Vec<f64> {
        (0..q.len())
            .flat_map(|k| fields.iter().flat_map(move |f| f[k].iter().copied()))
            .collect()
    };
    for (op, input, want, what) in [
        (
            Operation::InverseDynamics,
            batch(&[&q, &v, &a]),
            &tau,
            "rnea",
        ),
        (Operation::Gravity, batch(&[&q]), &g, "gravity"),
        (Operation::NonlinearEffects, batch(&[&q, &v]), &nle, "nle"),
        (Operation::MassMatrix, batch(&[&q]), &m, "M"),
        (
            Operation::ForwardDynamics,
            batch(&[&q, &v, &tau]),
            &qdd,
            "forward",
        ),
    ] {
        let mut request = solo.batch(op, q.len()).unwrap();
        request.write_all(&input).unwrap();
        let response = request.send().unwrap();
        let stride = op.output_stride(18);
        let got: Vec<Vec<f64>> = response
            .as_slice()
            .chunks(stride)
            .map(<[f64]>::to_vec)
            .collect();
        assert_rows_match(&got, want, TOLERANCE, what);
    }

    // Kinematics of the floating base: frames, the three Jacobians, the centre of mass.
    let links: Vec<&str> = data["links"]
        .as_array()
        .unwrap()
        .iter()
        .map(|l| l.as_str().unwrap())
        .collect();
    let frames = &data["samples"]["frames"];
    for link in &links {
        for (reference, key) in [
            (Reference::World, "J_world"),
            (Reference::Local, "J_local"),
            (Reference::LocalWorldAligned, "J_local_world_aligned"),
        ] {
            let query = solo.jacobian_query(link, reference).unwrap();
            let mut request = solo.kinematics_batch(&query, q.len()).unwrap();
            request.write_all(&batch(&[&q])).unwrap();
            let response = request.send().unwrap();
            let got: Vec<Vec<f64>> = response
                .as_slice()
                .chunks(6 * 18)
                .map(<[f64]>::to_vec)
                .collect();
            let want: Vec<Vec<f64>> = (0..q.len())
                .map(|k| numbers(&frames[k][link][key]))
                .collect();
            assert_rows_match(&got, &want, TOLERANCE, &format!("J {link} {key}"));
        }
        let placement = solo.frame_placement(&q[3], link).unwrap();
        let want = [
            numbers(&frames[3][link]["R"]),
            numbers(&frames[3][link]["p"]),
        ]
        .concat();
        let got = [placement.rotation.to_vec(), placement.translation.to_vec()].concat();
        assert_rows_match(&[got], &[want], TOLERANCE, &format!("placement {link}"));
    }
    let (com, jcom) = (rows(&data, "com"), rows(&data, "Jcom"));
    let (mut c, mut j) = (vec![0.0; 3], vec![0.0; 3 * 18]);
    solo.center_of_mass(&q[5], &mut c, &mut j).unwrap();
    assert_rows_match(
        &[c, j],
        &[com[5].clone(), jcom[5].clone()],
        TOLERANCE,
        "com",
    );

    // A quaternion off unit is refused with the configuration named; q with nv values too.
    let mut bad = batch(&[&q]);
    bad[2 * 19 + 6] *= 1.01;
    let mut request = solo.batch(Operation::Gravity, q.len()).unwrap();
    request.write_all(&bad).unwrap();
    match request.send() {
        Err(ClientError::Rejected { status, header }) => {
            assert_eq!(status, Status::NotUnitQuaternion);
            assert_eq!(header.detail_config, 2);
        }
        other => panic!("{other:?}"),
    }
    let error = solo.gravity(&q[0][..18], &mut out).unwrap_err();
    assert!(
        matches!(error, ClientError::WrongConfigurationLength { nq: 19, .. }),
        "{error}"
    );
    assert!(error.to_string().contains("qx, qy, qz, qw"), "{error}");
    let query = KinematicsQuery::Frames(vec![99]);
    let error = solo.kinematics(&query, &q[0], &mut [0.0; 12]).unwrap_err();
    assert_eq!(error.status(), Some(Status::UnknownLink), "{error}");

    // torquectl: a subcommand and eval --op.
    let q0: Vec<String> = q[0].iter().map(|x| format!("{x:.17e}")).collect();
    let output = server.torquectl(
        &["com", "--model", "solo12", "--q", &q0.join(","), "--json"],
        None,
    );
    assert!(
        output.status.success(),
        "{}",
        String::from_utf8_lossy(&output.stderr)
    );
    let value: Value = serde_json::from_slice(&output.stdout).unwrap();
    assert_rows_match(
        &[numbers(&value["com"][0])],
        &[com[0].clone()],
        1e-12,
        "torquectl com",
    );
    let input = serde_json::json!({ "q": q }).to_string();
    let output = server.torquectl(
        &[
            "eval", "--model", "solo12", "--op", "frames", "--links", "FL_FOOT", "--input", "-",
        ],
        Some(&input),
    );
    assert!(
        output.status.success(),
        "{}",
        String::from_utf8_lossy(&output.stderr)
    );
    let value: Value = serde_json::from_slice(&output.stdout).unwrap();
    let got: Vec<Vec<f64>> = value["frames"]["FL_FOOT"]
        .as_array()
        .unwrap()
        .iter()
        .map(|f| [numbers(&f["R"]), numbers(&f["p"])].concat())
        .collect();
    let want: Vec<Vec<f64>> = (0..q.len())
        .map(|k| {
            [
                numbers(&frames[k]["FL_FOOT"]["R"]),
                numbers(&frames[k]["FL_FOOT"]["p"]),
            ]
            .concat()
        })
        .collect();
    assert_rows_match(&got, &want, TOLERANCE, "torquectl eval --op frames");
}

#[test]
fn torqued_eval_computes_a_fixed_arms_jacobian_and_a_floating_models_dynamics() {
    let data = reference("panda_arm_kinematics.json");
    let q = rows(&data, "q_angle");
    let input = serde_json::json!({ "q": q }).to_string();
    let output = run_binary(
        "torqued",
        &[
            "eval",
            "--model",
            "panda",
            "--op",
            "jacobian",
            "--link",
            "panda_hand",
            "--reference",
            "world",
            "--input",
            "-",
        ],
        Some(&input),
    );
    assert!(
        output.status.success(),
        "{}",
        String::from_utf8_lossy(&output.stderr)
    );
    let value: Value = serde_json::from_slice(&output.stdout).unwrap();
    let got: Vec<Vec<f64>> = value["J"].as_array().unwrap().iter().map(numbers).collect();
    let frames = &data["samples"]["frames"];
    let want: Vec<Vec<f64>> = (0..q.len())
        .map(|k| numbers(&frames[k]["panda_hand"]["J_world"]))
        .collect();
    assert_rows_match(&got, &want, TOLERANCE, "torqued eval --op jacobian");

    let floating = reference("humanoid_unsorted_floating.json");
    let (q, v, a) = (
        rows(&floating, "q_angle"),
        rows(&floating, "v"),
        rows(&floating, "a"),
    );
    let input = serde_json::json!({ "q": q, "qd": v, "qdd": a }).to_string();
    let urdf = test_data_path("humanoid_unsorted.urdf");
    let output = run_binary(
        "torqued",
        &[
            "eval",
            "--model",
            urdf.to_str().unwrap(),
            "--root-joint",
            "free-flyer",
            "--input",
            "-",
        ],
        Some(&input),
    );
    assert!(
        output.status.success(),
        "{}",
        String::from_utf8_lossy(&output.stderr)
    );
    let value: Value = serde_json::from_slice(&output.stdout).unwrap();
    assert_eq!(value["root_joint"], "free-flyer");
    let got: Vec<Vec<f64>> = value["tau"]
        .as_array()
        .unwrap()
        .iter()
        .map(numbers)
        .collect();
    assert_rows_match(
        &got,
        &rows(&floating, "tau"),
        TOLERANCE,
        "torqued eval floating rnea",
    );

    // q rows of nv values: the layout is spelled out.
    let short: Vec<Vec<f64>> = q.iter().map(|r| r[..r.len() - 1].to_vec()).collect();
    let input = serde_json::json!({ "q": short, "qd": v, "qdd": a }).to_string();
    let output = run_binary(
        "torqued",
        &[
            "eval",
            "--model",
            urdf.to_str().unwrap(),
            "--root-joint",
            "free-flyer",
            "--input",
            "-",
        ],
        Some(&input),
    );
    assert!(!output.status.success());
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert!(stderr.contains("qx, qy, qz, qw"), "{stderr}");
}

#[test]
fn a_root_joint_for_a_model_not_served_is_refused_with_the_served_names() {
    let instance = unique_instance("root-joint");
    let output = run_binary(
        "torqued",
        &[
            "--instance",
            &instance,
            "serve",
            "--model",
            "panda",
            "--root-joint",
            "pand=free-flyer",
        ],
        None,
    );
    assert!(!output.status.success());
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert!(
        stderr.contains("no model is served as 'pand'") && stderr.contains("panda"),
        "{stderr}"
    );
}
