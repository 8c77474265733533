//! Mass matrix, nonlinear effects and forward dynamics against the reference data (Pinocchio
//! for URDF models, roboticstoolbox-python for DH tables), to 1e-9 relative, and the identities
//! that tie them to inverse dynamics: M symmetric positive definite, nle(q, 0) = g(q),
//! ID(q, q̇, q̈) = M q̈ + nle, FD(q, q̇, ID(q, q̇, q̈)) = q̈.

mod common;

use common::{builtin, load_file, load_json, nonphysical_allowed, relative_error, rows};
use nalgebra::{DMatrix, DVector};
use serde_json::Value;
use torqued_dynamics::inputs::random_wire_batch;
use torqued_dynamics::model::source::LoadOptions;
use torqued_dynamics::model::BuildOptions;
use torqued_dynamics::{
    forward_dynamics, gravity, mass_matrix, nonlinear_effects, rnea, Data, InputError, Model,
    Operation,
};

const TOLERANCE: f64 = 1e-9;

/// `samples.M` row by row: a list of n rows, or n·n values row-major.
fn matrices(reference: &Value, n: usize) -> Vec<Vec<f64>> {
    reference["samples"]["M"]
        .as_array()
        .expect("samples.M")
        .iter()
        .map(|sample| {
            let values: Vec<f64> = match sample.as_array().expect("M sample").first() {
                Some(Value::Array(_)) => sample
                    .as_array()
                    .unwrap()
                    .iter()
                    .flat_map(|row| row.as_array().unwrap().iter().map(|x| x.as_f64().unwrap()))
                    .collect(),
                _ => sample
                    .as_array()
                    .unwrap()
                    .iter()
                    .map(|x| x.as_f64().unwrap())
                    .collect(),
            };
            assert_eq!(values.len(), n * n, "M of {n} dof");
            values
        })
        .collect()
}

/// M, nle (where the file has it) and q̈ for every sample.
fn check(model: &Model, file: &str, q_key: &str, tau_key: &str) {
    let reference = load_json(file);
    let n = model.dof();
    let (qs, vs, accs, taus) = (
        rows(&reference, q_key),
        rows(&reference, "v"),
        rows(&reference, "a"),
        rows(&reference, tau_key),
    );
    let (ms, qdds) = (matrices(&reference, n), rows(&reference, "qdd"));
    let nles = reference["samples"]
        .get("nle")
        .map(|_| rows(&reference, "nle"));
    assert_eq!(qs.len(), 50, "{file}: sample count");
    let mut data = Data::new(model);
    let mut mass = DMatrix::zeros(n, n);
    let (mut nle, mut qdd) = (vec![0.0; n], vec![0.0; n]);
    let mut worst = [0.0f64; 3];
    for k in 0..qs.len() {
        mass_matrix(model, &mut data, &qs[k], &mut mass).unwrap();
        // Row-major from nalgebra's column-major storage.
        let got: Vec<f64> = (0..n)
            .flat_map(|r| (0..n).map(move |c| (r, c)))
            .map(|(r, c)| mass[(r, c)])
            .collect();
        let e = relative_error(&got, &ms[k]);
        assert!(e <= TOLERANCE, "{file} sample {k}: M rel {e:e}");
        worst[0] = worst[0].max(e);
        if let Some(nles) = &nles {
            nonlinear_effects(model, &mut data, &qs[k], &vs[k], &mut nle).unwrap();
            let e = relative_error(&nle, &nles[k]);
            assert!(e <= TOLERANCE, "{file} sample {k}: nle rel {e:e}");
            worst[1] = worst[1].max(e);
        }
        forward_dynamics(model, &mut data, &qs[k], &vs[k], &taus[k], &mut qdd).unwrap();
        let e = relative_error(&qdd, &qdds[k]);
        assert!(e <= TOLERANCE, "{file} sample {k}: qdd rel {e:e}");
        worst[2] = worst[2].max(e);
        let e = relative_error(&qdd, &accs[k]);
        assert!(e <= 1e-8, "{file} sample {k}: FD(ID) vs a rel {e:e}");
    }
    eprintln!(
        "{file}: worst relative error M {:e}, nle {:e}, qdd {:e}",
        worst[0], worst[1], worst[2]
    );
}

#[test]
fn urdf_models_match_pinocchio() {
    for (name, file) in [
        ("panda", "panda_arm.json"),
        ("ur5", "ur5.json"),
        ("solo12", "solo12_fixed.json"),
        ("double_pendulum", "double_pendulum.json"),
    ] {
        check(&builtin(name), file, "q_angle", "tau");
    }
    let humanoid = load_file("humanoid_unsorted.urdf", LoadOptions::default());
    check(&humanoid, "humanoid_unsorted.json", "q_angle", "tau");
}

#[test]
fn dh_tables_match_roboticstoolbox() {
    for file in [
        "dh_panda_mdh.json",
        "dh_twolink_mdh.json",
        "dh_twolink_std.json",
        "dh_prismatic_mdh.json",
    ] {
        check(
            &load_file(file, LoadOptions::default()),
            file,
            "q",
            "tau_rigid",
        );
    }
    for file in ["dh_puma560_mdh.json", "dh_stanford_std.json"] {
        check(
            &load_file(file, nonphysical_allowed()),
            file,
            "q",
            "tau_rigid",
        );
    }
}

/// The identities on random configurations of every built-in model.
#[test]
fn mass_matrix_nle_and_forward_dynamics_agree_with_inverse_dynamics() {
    for name in ["panda", "ur5", "solo12", "double_pendulum", "puma560"] {
        let model = builtin(name);
        let n = model.dof();
        let mut data = Data::new(&model);
        let batch = random_wire_batch(&model, Operation::InverseDynamics, 20, 7);
        let mut mass = DMatrix::zeros(n, n);
        let (mut tau, mut nle, mut g, mut qdd) =
            (vec![0.0; n], vec![0.0; n], vec![0.0; n], vec![0.0; n]);
        for config in batch.chunks_exact(3 * n) {
            let (q, rest) = config.split_at(n);
            let (qd, acc) = rest.split_at(n);
            mass_matrix(&model, &mut data, q, &mut mass).unwrap();
            assert!(
                relative_error(mass.as_slice(), mass.transpose().as_slice()) == 0.0,
                "{name}: M symmetric"
            );
            assert!(
                mass.clone().cholesky().is_some(),
                "{name}: M positive definite"
            );
            nonlinear_effects(&model, &mut data, q, &vec![0.0; n], &mut nle).unwrap();
            gravity(&model, &mut data, q, &mut g).unwrap();
            assert!(
                relative_error(&nle, &g) <= 1e-12,
                "{name}: nle(q, 0) = g(q)"
            );
            rnea(&model, &mut data, q, qd, acc, &mut tau).unwrap();
            nonlinear_effects(&model, &mut data, q, qd, &mut nle).unwrap();
            let m_qdd = &mass * DVector::from_column_slice(acc);
            let sum: Vec<f64> = (0..n).map(|i| m_qdd[i] + nle[i]).collect();
            assert!(
                relative_error(&tau, &sum) <= 1e-12,
                "{name}: ID = M q̈ + nle"
            );
            forward_dynamics(&model, &mut data, q, qd, &tau, &mut qdd).unwrap();
            assert!(
                relative_error(&qdd, acc) <= 1e-9,
                "{name}: FD(ID(q̈)) = q̈ ({qdd:?} vs {acc:?})"
            );
        }
    }
}

#[test]
fn bad_arguments_are_errors() {
    let model = builtin("panda");
    let mut data = Data::new(&model);
    let mut wrong = DMatrix::zeros(6, 7);
    let err = mass_matrix(&model, &mut data, &[0.0; 7], &mut wrong).unwrap_err();
    assert!(
        matches!(err, InputError::WrongShape { rows: 6, .. }),
        "{err}"
    );
    let mut qdd = [0.0; 7];
    let mut tau = [0.0; 7];
    tau[4] = f64::NAN;
    let err =
        forward_dynamics(&model, &mut data, &[0.0; 7], &[0.0; 7], &tau, &mut qdd).unwrap_err();
    assert_eq!(
        err,
        InputError::NonFinite {
            field: "tau",
            index: 4
        }
    );
}

/// With `BuildOptions::armature`, the DH tables' reflected rotor inertias G²·Jm enter τ (checked
/// against roboticstoolbox's `tau_armature`), M's diagonal (the rigid reference M plus the
/// armature) and forward dynamics; the lane kernels agree with the scalar recursion.
#[test]
fn armature_from_dh_motor_columns_matches_roboticstoolbox() {
    // Only the PUMA 560's motors have a rotor inertia (the others' Jm = 0: τ with armature
    // is τ rigid there, which is checked too).
    for (file, options, has_armature) in [
        ("dh_twolink_mdh.json", LoadOptions::default(), false),
        ("dh_panda_mdh.json", LoadOptions::default(), false),
        ("dh_puma560_mdh.json", nonphysical_allowed(), true),
    ] {
        let with_armature = LoadOptions {
            build: BuildOptions {
                armature: true,
                ..options.build
            },
            ..options
        };
        let model = load_file(file, with_armature);
        let rigid = load_file(file, options);
        assert_eq!(model.has_armature(), has_armature, "{file}");
        assert!(!rigid.has_armature(), "{file}");
        let n = model.dof();
        let reference = load_json(file);
        let (qs, vs, accs, taus) = (
            rows(&reference, "q"),
            rows(&reference, "v"),
            rows(&reference, "a"),
            rows(&reference, "tau_armature"),
        );
        let ms = matrices(&reference, n);
        let mut data = Data::new(&model);
        let (mut tau, mut qdd) = (vec![0.0; n], vec![0.0; n]);
        let mut mass = DMatrix::zeros(n, n);
        for k in 0..qs.len() {
            rnea(&model, &mut data, &qs[k], &vs[k], &accs[k], &mut tau).unwrap();
            let e = relative_error(&tau, &taus[k]);
            assert!(e <= TOLERANCE, "{file} sample {k}: tau_armature rel {e:e}");
            mass_matrix(&model, &mut data, &qs[k], &mut mass).unwrap();
            let armature: Vec<f64> = model.constants().iter().map(|c| c.armature).collect();
            let rigid_part: Vec<f64> = (0..n)
                .flat_map(|r| (0..n).map(move |c| (r, c)))
                .map(|(r, c)| mass[(r, c)] - if r == c { armature[r] } else { 0.0 })
                .collect();
            let e = relative_error(&rigid_part, &ms[k]);
            assert!(e <= TOLERANCE, "{file} sample {k}: M - armature rel {e:e}");
            forward_dynamics(&model, &mut data, &qs[k], &vs[k], &taus[k], &mut qdd).unwrap();
            let e = relative_error(&qdd, &accs[k]);
            assert!(e <= 1e-8, "{file} sample {k}: FD with armature rel {e:e}");
        }
        // The lanes add armature · q̈ too.
        let batch = random_wire_batch(&model, Operation::InverseDynamics, 37, 3);
        let mut scalar = vec![0.0; 37 * n];
        torqued_dynamics::algorithm::batch::evaluate_scalar(
            &model,
            &mut Data::new(&model),
            Operation::InverseDynamics,
            &batch,
            &mut scalar,
        );
        let mut lanes = vec![0.0; 37 * n];
        let mut engine = torqued_dynamics::BatchEngine::new(
            std::sync::Arc::new(model.clone()),
            1,
            torqued_dynamics::KernelChoice::Simd,
        );
        engine.evaluate(Operation::InverseDynamics, &batch, &mut lanes);
        assert!(
            relative_error(&lanes, &scalar) <= 1e-12,
            "{file}: lanes with armature"
        );
    }
}

/// With armature and friction, the PUMA 560 table gives roboticstoolbox's own default model:
/// `tau_rtb_default` (armature plus friction referred to the joint: viscous G²·B, Coulomb
/// |G|·Tc of q̇'s sign), on the scalar and lane kernels; forward dynamics inverts it.
#[test]
fn friction_from_dh_motor_columns_matches_roboticstoolbox_default() {
    let options = nonphysical_allowed();
    let options = LoadOptions {
        build: BuildOptions {
            armature: true,
            friction: true,
            ..options.build
        },
        ..options
    };
    let model = load_file("dh_puma560_mdh.json", options);
    assert!(model.has_friction());
    let n = model.dof();
    let reference = load_json("dh_puma560_mdh.json");
    let (qs, vs, accs, taus) = (
        rows(&reference, "q"),
        rows(&reference, "v"),
        rows(&reference, "a"),
        rows(&reference, "tau_rtb_default"),
    );
    let mut data = Data::new(&model);
    let (mut tau, mut qdd) = (vec![0.0; n], vec![0.0; n]);
    for k in 0..qs.len() {
        rnea(&model, &mut data, &qs[k], &vs[k], &accs[k], &mut tau).unwrap();
        let e = relative_error(&tau, &taus[k]);
        assert!(e <= TOLERANCE, "sample {k}: tau_rtb_default rel {e:e}");
        forward_dynamics(&model, &mut data, &qs[k], &vs[k], &taus[k], &mut qdd).unwrap();
        assert!(relative_error(&qdd, &accs[k]) <= 1e-8, "sample {k}: FD");
    }
    let wire: Vec<f64> = (0..qs.len())
        .flat_map(|k| {
            qs[k]
                .iter()
                .chain(&vs[k])
                .chain(&accs[k])
                .copied()
                .collect::<Vec<_>>()
        })
        .collect();
    let mut lanes = vec![0.0; qs.len() * n];
    torqued_dynamics::BatchEngine::new(
        std::sync::Arc::new(model.clone()),
        1,
        torqued_dynamics::KernelChoice::Simd,
    )
    .evaluate(Operation::InverseDynamics, &wire, &mut lanes);
    let want: Vec<f64> = taus.concat();
    assert!(
        relative_error(&lanes, &want) <= TOLERANCE,
        "lanes with friction"
    );
}

/// URDF `<dynamics damping friction>`: τ gains damping · q̇ + friction · sign(q̇), nothing at
/// rest, and only when friction is asked for.
#[test]
fn urdf_damping_and_friction_are_added_when_asked_for() {
    let urdf = r#"<robot name="r"><link name="base"/>
      <link name="arm"><inertial><origin xyz="0.3 0 0"/><mass value="2"/>
        <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.02" iyz="0" izz="0.02"/></inertial></link>
      <joint name="j" type="revolute"><parent link="base"/><child link="arm"/>
        <axis xyz="0 0 1"/><limit lower="-3" upper="3" effort="1" velocity="1"/>
        <dynamics damping="0.5" friction="0.2"/></joint></robot>"#;
    let desc = torqued_dynamics::model::urdf::parse_urdf(urdf, Default::default()).unwrap();
    let rigid = Model::build(&desc).unwrap();
    let with = Model::build_with(
        &desc,
        BuildOptions {
            friction: true,
            ..BuildOptions::default()
        },
    )
    .unwrap();
    let (mut data_r, mut data_f) = (Data::new(&rigid), Data::new(&with));
    let (mut tau_r, mut tau_f) = ([0.0], [0.0]);
    for qd in [-2.0, 0.0, 3.0] {
        rnea(&rigid, &mut data_r, &[0.4], &[qd], &[1.5], &mut tau_r).unwrap();
        rnea(&with, &mut data_f, &[0.4], &[qd], &[1.5], &mut tau_f).unwrap();
        let sign = if qd > 0.0 {
            1.0
        } else if qd < 0.0 {
            -1.0
        } else {
            0.0
        };
        let want = tau_r[0] + 0.5 * qd + 0.2 * sign;
        assert!(
            (tau_f[0] - want).abs() <= 1e-12,
            "qd {qd}: {} vs {want}",
            tau_f[0]
        );
    }
}
