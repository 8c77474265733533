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
