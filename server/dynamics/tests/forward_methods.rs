//! Forward dynamics has two methods — the articulated-body algorithm and M(q) factorised along
//! the tree — and each model's plan picks one for one configuration and one for lane blocks.
//! Here both are forced on every kind of model (chains, trees, free-flyers, prismatic joints
//! and skewed frames, armature, friction, external wrenches): they agree with each other to
//! rounding, on one configuration and on every lane variant, and inverse dynamics of their q̈
//! gives τ back. Each method is checked against Pinocchio by the reference tests wherever the
//! plan picks it; Pinocchio's own samples are run through the method the plan does not pick in
//! `reference_samples_through_both_methods`.

mod common;

use common::{builtin, load_file, load_json, nonphysical_allowed, relative_error, rows};
use glam::DVec3;
use std::mem::MaybeUninit;
use torqued_dynamics::algorithm::forward::{
    forward_dynamics_with_loads, ForwardMethod, ForwardMethods,
};
use torqued_dynamics::algorithm::rnea::rnea_with_loads;
use torqued_dynamics::loads::{FrictionSwitch, Loads};
use torqued_dynamics::model::source::{load_model, LoadOptions};
use torqued_dynamics::model::urdf::UrdfOptions;
use torqued_dynamics::model::{BuildOptions, RootJoint};
use torqued_dynamics::simd::{evaluate_simd_loaded_into, Isa, SimdData};
use torqued_dynamics::{Data, Model, Operation};

const TOLERANCE: f64 = 1e-10;

fn forced(model: &Model, method: ForwardMethod) -> Model {
    model.clone().with_forward_methods(ForwardMethods {
        one: method,
        lanes: method,
    })
}

fn floating(spec: &str) -> Model {
    let options = LoadOptions {
        build: BuildOptions {
            root_joint: RootJoint::FreeFlyer,
            ..BuildOptions::default()
        },
        urdf: UrdfOptions {
            mimic_as_independent: true,
        },
    };
    load_model(spec, options).unwrap_or_else(|e| panic!("{spec}: {e}"))
}

/// Models of every shape the engine handles, with armature and friction where they have some.
fn models() -> Vec<(String, Model)> {
    let humanoid = common::data_path("humanoid_unsorted.urdf");
    let humanoid = humanoid.to_str().unwrap();
    let puma = LoadOptions {
        build: BuildOptions {
            armature: true,
            ..nonphysical_allowed().build
        },
        ..nonphysical_allowed()
    };
    let mut models = vec![
        ("panda".to_string(), builtin("panda")),
        ("solo12".to_string(), builtin("solo12")),
        ("skewed chain".to_string(), common::skewed_chain()),
        (
            "puma560 with armature and friction".to_string(),
            load_file("dh_puma560_mdh.json", puma),
        ),
        ("solo12 floating".to_string(), floating("solo12")),
        ("humanoid floating".to_string(), floating(humanoid)),
        (
            "humanoid fixed".to_string(),
            load_file("humanoid_unsorted.urdf", LoadOptions::default()),
        ),
    ];
    if let Ok(talos) = std::env::var("TORQUED_TALOS_URDF") {
        models.push(("talos floating".to_string(), floating(&talos)));
    }
    models
}

/// Deterministic inputs: q (a unit quaternion for a free-flyer), q̇, τ.
fn inputs(model: &Model, k: usize) -> (Vec<f64>, Vec<f64>, Vec<f64>) {
    let (n, nq) = (model.dof(), model.nq());
    let wave = |i: usize, scale: f64| scale * ((i * 7 + k * 13) as f64 * 0.37).sin();
    let mut q: Vec<f64> = (0..nq).map(|i| wave(i, 1.2)).collect();
    if model.root_joint() == RootJoint::FreeFlyer {
        let norm = q[3..7].iter().map(|v| v * v).sum::<f64>().sqrt();
        for v in &mut q[3..7] {
            *v /= norm;
        }
    }
    let qd = (0..n).map(|i| wave(i + 3, 2.0)).collect();
    let tau = (0..n).map(|i| wave(i + 5, 15.0)).collect();
    (q, qd, tau)
}

/// A wrench on the last link and one on a link halfway, friction on.
fn loads(model: &Model) -> Loads {
    let mut loads = Loads::default();
    loads.friction = FrictionSwitch::On;
    let links = model.link_names().len();
    for (link, sign) in [(links - 1, 1.0), (links / 2, -1.0)] {
        loads
            .add_link_wrench(
                model,
                link,
                DVec3::new(3.0, -2.0, 5.0) * sign,
                DVec3::new(0.4, 0.7, -0.3) * sign,
            )
            .unwrap();
    }
    loads
}

fn isas() -> impl Iterator<Item = Isa> {
    [Isa::Avx512, Isa::Avx2, Isa::Portable]
        .into_iter()
        .filter(|i| i.supported())
}

/// q̈ of a batch of configurations on the lanes of `isa`.
fn on_lanes(isa: Isa, model: &Model, loads: &Loads, batch: &[f64], count: usize) -> Vec<f64> {
    let n = model.dof();
    let mut out = vec![MaybeUninit::new(f64::NAN); count * n];
    assert!(evaluate_simd_loaded_into(
        isa,
        model,
        &mut SimdData::new(model),
        Operation::ForwardDynamics,
        loads,
        batch,
        &mut out
    ));
    // SAFETY: every value was initialised (NaN) when the vector was made.
    out.iter().map(|v| unsafe { v.assume_init() }).collect()
}

#[test]
fn both_methods_agree_everywhere_and_invert_inverse_dynamics() {
    for (name, model) in models() {
        let n = model.dof();
        let by_body = forced(&model, ForwardMethod::ArticulatedBody);
        let by_factor = forced(&model, ForwardMethod::FactorisedMassMatrix);
        for loads in [Loads::default(), loads(&model)] {
            let mut data = Data::new(&model);
            let count = 11; // a full block and a partial one on every lane width
            let mut batch = Vec::new();
            let mut expected = Vec::new();
            for k in 0..count {
                let (q, qd, tau) = inputs(&model, k);
                let mut qdd_body = vec![0.0; n];
                let mut qdd_factor = vec![0.0; n];
                forward_dynamics_with_loads(
                    &by_body,
                    &mut data,
                    &q,
                    &qd,
                    &tau,
                    &loads,
                    &mut qdd_body,
                )
                .unwrap();
                forward_dynamics_with_loads(
                    &by_factor,
                    &mut data,
                    &q,
                    &qd,
                    &tau,
                    &loads,
                    &mut qdd_factor,
                )
                .unwrap();
                let e = relative_error(&qdd_body, &qdd_factor);
                assert!(
                    e <= TOLERANCE,
                    "{name} sample {k}: methods differ (rel {e:e})"
                );
                let mut tau_back = vec![0.0; n];
                rnea_with_loads(&model, &mut data, &q, &qd, &qdd_body, &loads, &mut tau_back)
                    .unwrap();
                let e = relative_error(&tau_back, &tau);
                assert!(
                    e <= TOLERANCE,
                    "{name} sample {k}: ID(FD(τ)) ≠ τ (rel {e:e})"
                );
                batch.extend(q.iter().chain(&qd).chain(&tau));
                expected.extend(qdd_factor);
            }
            for isa in isas() {
                for (method, lanes_model) in
                    [("articulated body", &by_body), ("factor", &by_factor)]
                {
                    let got = on_lanes(isa, lanes_model, &loads, &batch, count);
                    for k in 0..count {
                        let e =
                            relative_error(&got[k * n..(k + 1) * n], &expected[k * n..(k + 1) * n]);
                        assert!(
                            e <= TOLERANCE,
                            "{name} {} {method} sample {k}: rel {e:e}",
                            isa.name()
                        );
                    }
                }
            }
        }
    }
}

/// Pinocchio's samples (fixed and floating) through both methods, one configuration and lanes.
#[test]
fn reference_samples_through_both_methods() {
    let humanoid = common::data_path("humanoid_unsorted.urdf");
    let cases = [
        (builtin("panda"), "panda_arm.json", "q"),
        (floating("solo12"), "solo12_floating.json", "q_angle"),
        (
            floating(humanoid.to_str().unwrap()),
            "humanoid_unsorted_floating.json",
            "q_angle",
        ),
    ];
    for (model, file, q_key) in cases {
        let n = model.dof();
        let reference = load_json(file);
        let (qs, vs, taus, qdds) = (
            rows(&reference, q_key),
            rows(&reference, "v"),
            rows(&reference, "tau"),
            rows(&reference, "qdd"),
        );
        for method in [
            ForwardMethod::ArticulatedBody,
            ForwardMethod::FactorisedMassMatrix,
        ] {
            let model = forced(&model, method);
            let mut data = Data::new(&model);
            let mut batch = Vec::new();
            for k in 0..qs.len() {
                let mut qdd = vec![0.0; n];
                forward_dynamics_with_loads(
                    &model,
                    &mut data,
                    &qs[k],
                    &vs[k],
                    &taus[k],
                    &Loads::default(),
                    &mut qdd,
                )
                .unwrap();
                let e = relative_error(&qdd, &qdds[k]);
                assert!(e <= 1e-9, "{file} {method:?} sample {k}: rel {e:e}");
                batch.extend(qs[k].iter().chain(&vs[k]).chain(&taus[k]));
            }
            for isa in isas() {
                let got = on_lanes(isa, &model, &Loads::default(), &batch, qs.len());
                for (k, want) in qdds.iter().enumerate() {
                    let e = relative_error(&got[k * n..(k + 1) * n], want);
                    assert!(
                        e <= 1e-9,
                        "{file} {method:?} {} sample {k}: rel {e:e}",
                        isa.name()
                    );
                }
            }
        }
    }
}

#[test]
fn the_plan_picks_the_articulated_body_algorithm_where_it_is_faster() {
    let pick = |model: &Model| model.plan().forward_methods();
    assert_eq!(
        pick(&builtin("panda")).one,
        ForwardMethod::FactorisedMassMatrix
    );
    assert_eq!(
        pick(&floating("solo12")).one,
        ForwardMethod::ArticulatedBody
    );
    assert_eq!(
        pick(&floating("solo12")).lanes,
        ForwardMethod::FactorisedMassMatrix
    );
}
