//! A free-flyer root joint against Pinocchio's own free-flyer (`tests/data/*_floating.json`,
//! made by `generators/floating_kinematics_pinocchio.py` and, for solo12, by the reference
//! folder's generator): every operation, one configuration and every lane variant of the
//! processor, and the checks of the base's quaternion.

mod common;

use common::{data_path, load_json, relative_error, rows};
use nalgebra::DMatrix;
use torqued_dynamics::algorithm::{
    forward_dynamics, gravity, mass_matrix, nonlinear_effects, rnea, Data, InputError,
};
use torqued_dynamics::model::source::{load_model, LoadOptions};
use torqued_dynamics::model::urdf::UrdfOptions;
use torqued_dynamics::model::{BuildOptions, RootJoint};
use torqued_dynamics::simd::{evaluate_simd_on, Isa, SimdData};
use torqued_dynamics::{Model, Operation};

const TOLERANCE: f64 = 1e-9;

/// A free-flyer root joint; mimic joints as independent dofs (as Pinocchio loads them without
/// its mimic flag).
fn floating() -> LoadOptions {
    LoadOptions {
        build: BuildOptions {
            root_joint: RootJoint::FreeFlyer,
            ..BuildOptions::default()
        },
        urdf: UrdfOptions {
            mimic_as_independent: true,
        },
    }
}

fn floating_model(spec: &str) -> Model {
    load_model(spec, floating()).unwrap_or_else(|e| panic!("{spec}: {e}"))
}

/// Every operation of every sample of `reference`, one configuration at a time and in lanes.
fn check(model: &Model, reference: &serde_json::Value) {
    let name = reference["model"].as_str().unwrap_or("?");
    let (n, nq) = (model.dof(), model.nq());
    assert_eq!(n, reference["nv"].as_u64().unwrap() as usize, "{name}: nv");
    // Pinocchio's nq counts a continuous joint twice (cos, sin); `q_angle` gives its angle.
    assert_eq!(nq, rows(reference, "q_angle")[0].len(), "{name}: nq");
    let names: Vec<&str> = reference["joint_names"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_str().unwrap())
        .filter(|j| *j != "root_joint")
        .collect();
    assert_eq!(
        model.joint_names().collect::<Vec<_>>(),
        names,
        "{name}: dof order"
    );
    let q = rows(reference, "q_angle");
    let (v, a) = (rows(reference, "v"), rows(reference, "a"));
    let (tau, g, nle) = (
        rows(reference, "tau"),
        rows(reference, "gravity"),
        rows(reference, "nle"),
    );
    let (m, qdd) = (rows(reference, "M"), rows(reference, "qdd"));
    let mut data = Data::new(model);
    let mut out = vec![0.0; n];
    let mut matrix = DMatrix::zeros(n, n);
    let mut worst = 0.0f64;
    let mut expect = |what: &str, k: usize, got: &[f64], want: &[f64]| {
        let e = relative_error(got, want);
        assert!(
            e <= TOLERANCE,
            "{name} sample {k}: {what} {got:?} vs {want:?} (rel {e:e})"
        );
        worst = worst.max(e);
    };
    for k in 0..q.len() {
        rnea(model, &mut data, &q[k], &v[k], &a[k], &mut out).unwrap();
        expect("tau", k, &out, &tau[k]);
        gravity(model, &mut data, &q[k], &mut out).unwrap();
        expect("gravity", k, &out, &g[k]);
        nonlinear_effects(model, &mut data, &q[k], &v[k], &mut out).unwrap();
        expect("nle", k, &out, &nle[k]);
        mass_matrix(model, &mut data, &q[k], &mut matrix).unwrap();
        expect("M", k, matrix.as_slice(), &m[k]);
        forward_dynamics(model, &mut data, &q[k], &v[k], &tau[k], &mut out).unwrap();
        expect("qdd", k, &out, &qdd[k]);
    }
    eprintln!(
        "{name}: worst relative error {worst:e} over {} samples",
        q.len()
    );

    // The same samples as one batch per operation, on every lane variant this processor runs.
    let batch = |fields: &[&Vec<Vec<f64>>]| -> Vec<f64> {
        (0..q.len())
            .flat_map(|k| fields.iter().flat_map(move |f| f[k].iter().copied()))
            .collect()
    };
    let cases = [
        (Operation::InverseDynamics, batch(&[&q, &v, &a]), &tau),
        (Operation::Gravity, batch(&[&q]), &g),
        (Operation::NonlinearEffects, batch(&[&q, &v]), &nle),
        (Operation::MassMatrix, batch(&[&q]), &m),
        (Operation::ForwardDynamics, batch(&[&q, &v, &tau]), &qdd),
    ];
    let mut lanes = SimdData::new(model);
    for isa in [Isa::Portable, Isa::Avx2, Isa::Avx512] {
        if !isa.supported() {
            continue;
        }
        for (op, input, want) in &cases {
            let mut output = vec![0.0; q.len() * op.output_stride(n)];
            assert!(evaluate_simd_on(
                isa,
                model,
                &mut lanes,
                *op,
                input,
                &mut output
            ));
            for (k, row) in output.chunks(op.output_stride(n)).enumerate() {
                let e = relative_error(row, &want[k]);
                assert!(
                    e <= TOLERANCE,
                    "{name} {} {op} sample {k}: rel {e:e}",
                    isa.name()
                );
            }
        }
    }
}

#[test]
fn solo12_with_a_free_flyer_matches_pinocchio() {
    let model = floating_model("solo12");
    assert_eq!(model.root_joint(), RootJoint::FreeFlyer);
    check(&model, &load_json("solo12_floating.json"));
}

#[test]
fn a_floating_humanoid_tree_matches_pinocchio() {
    let path = data_path("humanoid_unsorted.urdf");
    let model = floating_model(path.to_str().unwrap());
    check(&model, &load_json("humanoid_unsorted_floating.json"));
}

/// Talos (44 joints and a free-flyer) from the `example-robot-data` package, whose licence
/// (CC BY-NC-ND) keeps a copy out of this repository: `TORQUED_TALOS_URDF` names the file
/// (`.ci/run` installs the package and sets it). Without it the test says so and passes,
/// unless `TORQUED_REQUIRE_TALOS` is set.
#[test]
fn floating_talos_matches_pinocchio() {
    let Ok(path) = std::env::var("TORQUED_TALOS_URDF") else {
        assert!(
            std::env::var_os("TORQUED_REQUIRE_TALOS").is_none(),
            "TORQUED_REQUIRE_TALOS is set but TORQUED_TALOS_URDF is not"
        );
        eprintln!("TORQUED_TALOS_URDF is not set: floating Talos not checked");
        return;
    };
    // The reference names the file's sha256 (`source`); another version of it fails here on
    // its numbers.
    check(
        &floating_model(&format!("talos={path}")),
        &load_json("talos_floating.json"),
    );
}

#[test]
fn a_quaternion_off_unit_is_refused_and_one_within_the_tolerance_is_normalised() {
    let model = floating_model("solo12");
    let mut data = Data::new(&model);
    let (n, nq) = (model.dof(), model.nq());
    let mut q = vec![0.1; nq];
    q[3..7].copy_from_slice(&[0.0, 0.0, 0.0, 1.1]);
    let mut tau = vec![0.0; n];
    match gravity(&model, &mut data, &q, &mut tau) {
        Err(InputError::NotUnitQuaternion { norm }) => assert!((norm - 1.1).abs() < 1e-12),
        other => panic!("{other:?}"),
    }
    let message = gravity(&model, &mut data, &q, &mut tau)
        .unwrap_err()
        .to_string();
    assert!(
        message.contains("q[3..7]") && message.contains("norm 1.1"),
        "{message}"
    );

    let turn = 0.4f64;
    let unit = [0.0, (turn / 2.0).sin(), 0.0, (turn / 2.0).cos()];
    q[3..7].copy_from_slice(&unit);
    gravity(&model, &mut data, &q, &mut tau).unwrap();
    let want = tau.clone();
    for (k, c) in unit.iter().enumerate() {
        q[3 + k] = c * (1.0 + 5e-7);
    }
    gravity(&model, &mut data, &q, &mut tau).unwrap();
    assert!(relative_error(&tau, &want) < 1e-14, "{tau:?} vs {want:?}");
}

#[test]
fn a_q_with_nv_values_gets_the_layout_spelled_out() {
    let model = floating_model("solo12");
    let mut data = Data::new(&model);
    let q = vec![0.0; model.dof()];
    let mut tau = vec![0.0; model.dof()];
    let message = gravity(&model, &mut data, &q, &mut tau)
        .unwrap_err()
        .to_string();
    assert!(
        message.contains("nq = 19")
            && message.contains("qx, qy, qz, qw")
            && message.contains("nv = 18"),
        "{message}"
    );
}

#[test]
fn a_fixed_model_is_unchanged_by_the_free_flyer_code() {
    // The same robot welded to the world: its joints' torques are the floating model's at a
    // base that neither moves nor turns (identity quaternion, zero base velocity and
    // acceleration); only the base's own six entries are new.
    let fixed = common::builtin("solo12");
    let floating = floating_model("solo12");
    let joints = fixed.dof();
    let (mut fixed_data, mut floating_data) = (Data::new(&fixed), Data::new(&floating));
    let q: Vec<f64> = (0..joints).map(|i| 0.2 * i as f64 - 1.0).collect();
    let qd: Vec<f64> = (0..joints).map(|i| 0.1 * i as f64 - 0.5).collect();
    let qdd: Vec<f64> = (0..joints).map(|i| 1.0 - 0.15 * i as f64).collect();
    let base_q = [0.3, -0.2, 0.5, 0.0, 0.0, 0.0, 1.0];
    let with_base = |base: &[f64], joint: &[f64]| [base, joint].concat();
    let mut tau = vec![0.0; joints];
    let mut tau_floating = vec![0.0; joints + 6];
    rnea(&fixed, &mut fixed_data, &q, &qd, &qdd, &mut tau).unwrap();
    rnea(
        &floating,
        &mut floating_data,
        &with_base(&base_q, &q),
        &with_base(&[0.0; 6], &qd),
        &with_base(&[0.0; 6], &qdd),
        &mut tau_floating,
    )
    .unwrap();
    assert!(relative_error(&tau_floating[6..], &tau) < 1e-13);
}

/// An unactuated floating robot in free fall: forward dynamics with no wrench on the base
/// (τ[0:6] = 0, any joint torques), then inverse dynamics of that motion, gives back a base
/// wrench of zero and the joint torques.
#[test]
fn the_base_wrench_of_a_free_fall_is_zero() {
    for spec in [
        "solo12",
        data_path("humanoid_unsorted.urdf").to_str().unwrap(),
    ] {
        let model = floating_model(spec);
        let (n, nq) = (model.dof(), model.nq());
        let mut data = Data::new(&model);
        let mut q: Vec<f64> = (0..nq).map(|i| 0.4 * (0.7 * i as f64).cos()).collect();
        let norm = q[3..7].iter().map(|v| v * v).sum::<f64>().sqrt();
        q[3..7].iter_mut().for_each(|v| *v /= norm);
        let qd: Vec<f64> = (0..n).map(|i| 0.5 * (1.1 * i as f64).sin()).collect();
        let mut tau: Vec<f64> = (0..n).map(|i| (0.9 * i as f64).cos()).collect();
        tau[..6].fill(0.0);
        let mut qdd = vec![0.0; n];
        forward_dynamics(&model, &mut data, &q, &qd, &tau, &mut qdd).unwrap();
        let mut back = vec![0.0; n];
        rnea(&model, &mut data, &q, &qd, &qdd, &mut back).unwrap();
        let scale = back.iter().fold(1.0f64, |m, v| m.max(v.abs()));
        for (k, (got, want)) in back.iter().zip(&tau).enumerate() {
            assert!(
                (got - want).abs() <= 1e-10 * scale,
                "{spec} dof {k}: {got} vs {want}"
            );
        }
    }
}
