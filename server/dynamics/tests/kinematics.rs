//! Frame placements, frame Jacobians in Pinocchio's three reference frames, and the centre of
//! mass with its Jacobian, against Pinocchio (`tests/data/*_kinematics.json`,
//! `*_floating.json`): one configuration and every lane variant of the processor.

mod common;

use common::{data_path, load_json, relative_error, rows};
use serde_json::Value;
use torqued_dynamics::algorithm::kinematics::{kinematics_at, KinematicsQuery, Reference};
use torqued_dynamics::algorithm::{Data, InputError};
use torqued_dynamics::model::source::{load_model, LoadOptions};
use torqued_dynamics::model::urdf::UrdfOptions;
use torqued_dynamics::model::{BuildOptions, RootJoint};
use torqued_dynamics::simd::{evaluate_kinematics_simd_into, Isa, SimdData};
use torqued_dynamics::Model;

const TOLERANCE: f64 = 1e-9;

fn load(spec: &str, root_joint: RootJoint) -> Model {
    let options = LoadOptions {
        build: BuildOptions {
            root_joint,
            ..BuildOptions::default()
        },
        urdf: UrdfOptions {
            mimic_as_independent: true,
        },
    };
    load_model(spec, options).unwrap_or_else(|e| panic!("{spec}: {e}"))
}

fn numbers(value: &Value) -> Vec<f64> {
    value
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_f64().unwrap())
        .collect()
}

/// Every query of the reference, at each sample, one configuration at a time and as one batch
/// per query on every lane variant.
fn check(model: &Model, reference: &Value) {
    let name = reference["model"].as_str().unwrap_or("?");
    let n = model.dof();
    let q = rows(reference, "q_angle");
    let samples = &reference["samples"];
    let links: Vec<&str> = reference["links"]
        .as_array()
        .unwrap()
        .iter()
        .map(|l| l.as_str().unwrap())
        .collect();
    let index = |link: &str| {
        model
            .link_index(link)
            .unwrap_or_else(|| panic!("{name}: no link {link}"))
    };
    // Each query with what the reference says of it, per sample.
    let mut cases: Vec<(KinematicsQuery, Vec<Vec<f64>>)> = Vec::new();
    let frames = |k: usize, link: &str| &samples["frames"][k][link];
    cases.push((
        KinematicsQuery::Frames(links.iter().map(|l| index(l)).collect()),
        (0..q.len())
            .map(|k| {
                links
                    .iter()
                    .flat_map(|l| {
                        let mut v = numbers(&frames(k, l)["R"]);
                        v.extend(numbers(&frames(k, l)["p"]));
                        v
                    })
                    .collect()
            })
            .collect(),
    ));
    for link in &links {
        for (reference, key) in [
            (Reference::World, "J_world"),
            (Reference::Local, "J_local"),
            (Reference::LocalWorldAligned, "J_local_world_aligned"),
        ] {
            cases.push((
                KinematicsQuery::Jacobian {
                    link: index(link),
                    reference,
                },
                (0..q.len())
                    .map(|k| numbers(&frames(k, link)[key]))
                    .collect(),
            ));
        }
    }
    let (com, jcom) = (rows(reference, "com"), rows(reference, "Jcom"));
    cases.push((
        KinematicsQuery::CenterOfMass,
        (0..q.len())
            .map(|k| [com[k].clone(), jcom[k].clone()].concat())
            .collect(),
    ));

    let mut data = Data::new(model);
    let mut lanes = SimdData::new(model);
    let batch: Vec<f64> = q.iter().flatten().copied().collect();
    let mut worst = 0.0f64;
    for (query, want) in &cases {
        let stride = query.output_stride(n);
        let mut out = vec![0.0; stride];
        for k in 0..q.len() {
            kinematics_at(model, &mut data, &q[k], query, &mut out).unwrap();
            let e = relative_error(&out, &want[k]);
            assert!(
                e <= TOLERANCE,
                "{name} {query:?} sample {k}: {out:?} vs {:?} (rel {e:e})",
                want[k]
            );
            worst = worst.max(e);
        }
        for isa in [Isa::Portable, Isa::Avx2, Isa::Avx512] {
            if !isa.supported() {
                continue;
            }
            let mut output = vec![std::mem::MaybeUninit::new(f64::NAN); q.len() * stride];
            assert!(evaluate_kinematics_simd_into(
                isa,
                model,
                &mut lanes,
                query,
                &batch,
                &mut output
            ));
            for (k, row) in output.chunks(stride).enumerate() {
                // SAFETY: `output` was made of initialised values (NaN), and the evaluation
                // only overwrites them.
                let row: Vec<f64> = row.iter().map(|v| unsafe { v.assume_init() }).collect();
                let e = relative_error(&row, &want[k]);
                assert!(
                    e <= TOLERANCE,
                    "{name} {} {query:?} sample {k}: rel {e:e}",
                    isa.name()
                );
            }
        }
    }
    eprintln!(
        "{name}: worst relative error {worst:e} over {} queries",
        cases.len()
    );
}

#[test]
fn a_fixed_arm_matches_pinocchio() {
    check(
        &load("panda", RootJoint::Fixed),
        &load_json("panda_arm_kinematics.json"),
    );
}

#[test]
fn a_floating_quadruped_matches_pinocchio() {
    check(
        &load("solo12", RootJoint::FreeFlyer),
        &load_json("solo12_floating.json"),
    );
}

#[test]
fn a_humanoid_tree_fixed_and_floating_matches_pinocchio() {
    let path = data_path("humanoid_unsorted.urdf");
    let path = path.to_str().unwrap();
    check(
        &load(path, RootJoint::FreeFlyer),
        &load_json("humanoid_unsorted_floating.json"),
    );
    check(
        &load(path, RootJoint::Fixed),
        &load_json("humanoid_unsorted_kinematics.json"),
    );
}

/// Talos from `example-robot-data` where `TORQUED_TALOS_URDF` names it (see
/// `floating_base.rs`).
#[test]
fn a_floating_talos_matches_pinocchio() {
    let Ok(path) = std::env::var("TORQUED_TALOS_URDF") else {
        assert!(
            std::env::var_os("TORQUED_REQUIRE_TALOS").is_none(),
            "TORQUED_REQUIRE_TALOS is set but TORQUED_TALOS_URDF is not"
        );
        eprintln!("TORQUED_TALOS_URDF is not set: floating Talos kinematics not checked");
        return;
    };
    check(
        &load(&format!("talos={path}"), RootJoint::FreeFlyer),
        &load_json("talos_floating.json"),
    );
}

#[test]
fn a_quaternion_off_unit_is_refused() {
    let model = load("solo12", RootJoint::FreeFlyer);
    let mut data = Data::new(&model);
    let mut q = vec![0.0; model.nq()];
    q[6] = 0.5;
    let mut out = vec![0.0; 3 + 3 * model.dof()];
    assert!(matches!(
        kinematics_at(
            &model,
            &mut data,
            &q,
            &KinematicsQuery::CenterOfMass,
            &mut out
        ),
        Err(InputError::NotUnitQuaternion { .. })
    ));
}

/// q moved along q̇ for time h: joints by q̇ h, a free-flyer's base by its velocity in the base
/// frame (the position by R v h, the quaternion by the turn ω h).
fn advanced(model: &Model, q: &[f64], qd: &[f64], h: f64) -> Vec<f64> {
    let base = model.base_dofs();
    let mut moved = q.to_vec();
    if base > 0 {
        let rotation = glam::DQuat::from_xyzw(q[3], q[4], q[5], q[6]);
        let linear = rotation * glam::DVec3::new(qd[0], qd[1], qd[2]) * h;
        for k in 0..3 {
            moved[k] += linear[k];
        }
        let turn = glam::DVec3::new(qd[3], qd[4], qd[5]) * h;
        let turned = rotation * glam::DQuat::from_scaled_axis(turn);
        moved[3..7].copy_from_slice(&[turned.x, turned.y, turned.z, turned.w]);
    }
    let skip = model.nq() - model.joint_count();
    for j in 0..model.joint_count() {
        moved[skip + j] += qd[base + j] * h;
    }
    moved
}

/// J q̇ is the frame's velocity: its origin's (central differences of p) and its angular
/// velocity (of R), for every link of a floating quadruped and a fixed arm.
#[test]
fn the_jacobian_times_q_dot_is_the_frames_velocity() {
    for (model, q_len) in [
        (load("solo12", RootJoint::FreeFlyer), 19),
        (load("panda", RootJoint::Fixed), 7),
    ] {
        assert_eq!(model.nq(), q_len);
        let mut data = Data::new(&model);
        let n = model.dof();
        let mut q: Vec<f64> = (0..model.nq()).map(|i| 0.3 * (i as f64).sin()).collect();
        if model.base().is_some() {
            let norm = q[3..7].iter().map(|v| v * v).sum::<f64>().sqrt();
            q[3..7].iter_mut().for_each(|v| *v /= norm);
        }
        let qd: Vec<f64> = (0..n).map(|i| 0.7 * (1.3 * i as f64 + 0.4).cos()).collect();
        let h = 1e-6;
        for link in 0..model.link_names().len() {
            let query = KinematicsQuery::Frames(vec![link]);
            let mut placement = |q: &[f64]| {
                let mut out = vec![0.0; 12];
                kinematics_at(&model, &mut data, q, &query, &mut out).unwrap();
                out
            };
            let (ahead, behind, now) = (
                placement(&advanced(&model, &q, &qd, h)),
                placement(&advanced(&model, &q, &qd, -h)),
                placement(&q),
            );
            let rate: Vec<f64> = (0..12)
                .map(|k| (ahead[k] - behind[k]) / (2.0 * h))
                .collect();
            // ω× = Ṙ Rᵀ
            let r = |k: usize, m: usize| now[3 * k + m];
            let dr = |k: usize, m: usize| rate[3 * k + m];
            let spin = |a: usize, b: usize| (0..3).map(|m| dr(a, m) * r(b, m)).sum::<f64>();
            let omega = [spin(2, 1), spin(0, 2), spin(1, 0)];
            let want = [rate[9], rate[10], rate[11], omega[0], omega[1], omega[2]];
            let mut jacobian = vec![0.0; 6 * n];
            let query = KinematicsQuery::Jacobian {
                link,
                reference: Reference::LocalWorldAligned,
            };
            kinematics_at(&model, &mut data, &q, &query, &mut jacobian).unwrap();
            let got: Vec<f64> = (0..6)
                .map(|row| (0..n).map(|j| jacobian[row * n + j] * qd[j]).sum())
                .collect();
            let e = relative_error(&got, &want);
            assert!(
                e < 1e-6,
                "{} {}: J q̇ {got:?} vs {want:?}",
                model.name(),
                model.link_names()[link]
            );
        }
    }
}
