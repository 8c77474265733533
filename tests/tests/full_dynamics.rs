//! Mass matrix, nonlinear effects and forward dynamics through the real server: single calls
//! and batches of the client library, and `torquectl eval --op`, against Pinocchio's reference
//! values for Panda (the committed copy), to 1e-9 relative.

use serde_json::Value;
use torqued_client::{ClientError, Operation, Status};
use torqued_tests::{assert_rows_match, reference, ServerProcess};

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
                .flat_map(|x| match x {
                    // M's rows are nested: flatten them row-major.
                    Value::Array(inner) => inner.iter().map(|v| v.as_f64().unwrap()).collect(),
                    v => vec![v.as_f64().unwrap()],
                })
                .collect()
        })
        .collect()
}

#[test]
fn the_server_answers_m_nle_and_forward_dynamics_like_pinocchio() {
    let server = ServerProcess::start("full", &["--model", "panda"]);
    let data = reference("panda_arm.json");
    let (qs, vs, taus) = (rows(&data, "q_angle"), rows(&data, "v"), rows(&data, "tau"));
    let (ms, nles, qdds) = (rows(&data, "M"), rows(&data, "nle"), rows(&data, "qdd"));
    let client = server.client();
    let panda = client.model("panda").unwrap();
    let (mut mass, mut nle, mut qdd) = (vec![0.0; 49], vec![0.0; 7], vec![0.0; 7]);
    let (mut got_m, mut got_nle, mut got_qdd) = (Vec::new(), Vec::new(), Vec::new());
    for k in 0..qs.len() {
        panda.mass_matrix(&qs[k], &mut mass).unwrap();
        panda.nonlinear_effects(&qs[k], &vs[k], &mut nle).unwrap();
        panda
            .forward_dynamics(&qs[k], &vs[k], &taus[k], &mut qdd)
            .unwrap();
        got_m.push(mass.clone());
        got_nle.push(nle.clone());
        got_qdd.push(qdd.clone());
    }
    assert_rows_match(&got_m, &ms, TOLERANCE, "M, single");
    assert_rows_match(&got_nle, &nles, TOLERANCE, "nle, single");
    assert_rows_match(&got_qdd, &qdds, TOLERANCE, "qdd, single");

    // The same 50 samples as one batch per operation (the server evaluates them at once).
    for (op, fields, want, what) in [
        (Operation::MassMatrix, vec![&qs], &ms, "M, batch"),
        (
            Operation::NonlinearEffects,
            vec![&qs, &vs],
            &nles,
            "nle, batch",
        ),
        (
            Operation::ForwardDynamics,
            vec![&qs, &vs, &taus],
            &qdds,
            "qdd, batch",
        ),
    ] {
        let mut request = panda.batch(op, qs.len()).unwrap();
        for k in 0..qs.len() {
            let config: Vec<f64> = fields.iter().flat_map(|f| f[k].iter().copied()).collect();
            request.push(&config).unwrap();
        }
        let response = request.send().unwrap();
        let got: Vec<Vec<f64>> = (0..qs.len()).map(|k| response.result(k).to_vec()).collect();
        assert_rows_match(&got, want, TOLERANCE, what);
    }

    // A large forward-dynamics batch goes through the pool: every configuration still right.
    let count = 3000;
    let mut request = panda.batch(Operation::ForwardDynamics, count).unwrap();
    for k in 0..count {
        let s = k % qs.len();
        let config: Vec<f64> = [&qs[s], &vs[s], &taus[s]]
            .iter()
            .flat_map(|f| f.iter().copied())
            .collect();
        request.push(&config).unwrap();
    }
    let response = request.send().unwrap();
    let got: Vec<Vec<f64>> = (0..count).map(|k| response.result(k).to_vec()).collect();
    let want: Vec<Vec<f64>> = (0..count).map(|k| qdds[k % qs.len()].clone()).collect();
    assert_rows_match(&got, &want, TOLERANCE, "qdd, 3000 configurations");

    // A non-finite τ is located in its field (protocol field 3, "tau").
    let mut bad = taus[0].clone();
    bad[2] = f64::NAN;
    let err = panda
        .forward_dynamics(&qs[0], &vs[0], &bad, &mut qdd)
        .unwrap_err();
    match &err {
        ClientError::Rejected { status, header } => {
            assert_eq!(*status, Status::NonFiniteInput);
            assert_eq!((header.detail_field, header.detail_index), (3, 2));
        }
        other => panic!("{other}"),
    }
    assert!(err.to_string().contains("tau[2]"), "{err}");
}

#[test]
fn torquectl_eval_takes_the_new_operations() {
    let server = ServerProcess::start("fulleval", &["--model", "double_pendulum"]);
    let input = r#"{"q": [[0.3, 0.2]], "qd": [[0.1, -0.4]], "tau": [[0.5, 0.1]]}"#;
    for (op, key) in [("mass-matrix", "M"), ("nle", "tau"), ("forward", "qdd")] {
        let output = server.torquectl(
            &[
                "eval",
                "--model",
                "double_pendulum",
                "--op",
                op,
                "--input",
                "-",
            ],
            Some(input),
        );
        assert!(
            output.status.success(),
            "{op}: {}",
            String::from_utf8_lossy(&output.stderr)
        );
        let value: Value = serde_json::from_slice(&output.stdout).unwrap();
        let rows = value[key].as_array().unwrap();
        assert_eq!(rows.len(), 1, "{op}");
        if op == "mass-matrix" {
            // One 2 × 2 matrix, symmetric.
            let m = rows[0].as_array().unwrap();
            assert_eq!(m.len(), 2);
            assert_eq!(m[0][1], m[1][0]);
        } else {
            assert_eq!(rows[0].as_array().unwrap().len(), 2, "{op}");
        }
    }
    // torqued eval (in process) gives the same numbers.
    for op in ["mass-matrix", "nle", "forward"] {
        let args = [
            "eval",
            "--model",
            "double_pendulum",
            "--op",
            op,
            "--input",
            "-",
        ];
        let local = torqued_tests::run_binary("torqued", &args, Some(input));
        let remote = server.torquectl(&args, Some(input));
        let parse =
            |o: &std::process::Output| -> Value { serde_json::from_slice(&o.stdout).unwrap() };
        assert_eq!(parse(&local), parse(&remote), "{op}");
    }
}
