//! External wrenches, the per-request friction switch and payloads at run time, checked
//! against Pinocchio (`tests/data/panda_loads.json`, made by
//! `generators/panda_loads_pinocchio.py`) and roboticstoolbox (the PUMA 560's friction), on the
//! scalar kernels and on every lane variant this processor has.

mod common;

use common::{load_file, load_json, nonphysical_allowed, relative_error, rows};
use glam::{DMat3, DVec3};
use nalgebra::DMatrix;
use torqued_dynamics::algorithm::forward::forward_dynamics_with_loads;
use torqued_dynamics::algorithm::nle::nonlinear_effects_with_loads;
use torqued_dynamics::algorithm::rnea::rnea_with_loads;
use torqued_dynamics::loads::{FrictionSwitch, Loads};
use torqued_dynamics::model::source::{load_model, LoadOptions};
use torqued_dynamics::model::Inertial;
use torqued_dynamics::simd::{evaluate_simd_loaded_into, Isa, SimdData};
use torqued_dynamics::{forward_dynamics, mass_matrix, rnea, Data, Model, Operation};

const TOLERANCE: f64 = 1e-9;

fn panda() -> Model {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/models/panda_arm.urdf");
    load_model(path, LoadOptions::default()).unwrap()
}

/// The sample's wrenches as loads on the reference file's links.
fn loads_of(model: &Model, links: &[String], wrenches: &[f64]) -> Loads {
    let mut loads = Loads::default();
    for (k, link) in links.iter().enumerate() {
        let w = &wrenches[6 * k..6 * k + 6];
        let index = model.link_index(link).unwrap_or_else(|| panic!("{link}"));
        loads
            .add_link_wrench(
                model,
                index,
                DVec3::new(w[0], w[1], w[2]),
                DVec3::new(w[3], w[4], w[5]),
            )
            .unwrap();
    }
    loads
}

/// One configuration through the lane kernels of `isa` (the block's spare lanes repeat it).
fn on_lanes(isa: Isa, model: &Model, op: Operation, loads: &Loads, config: &[f64]) -> Vec<f64> {
    let mut out = vec![std::mem::MaybeUninit::new(f64::NAN); op.output_stride(model.dof())];
    assert!(evaluate_simd_loaded_into(
        isa,
        model,
        &mut SimdData::new(model),
        op,
        loads,
        config,
        &mut out
    ));
    out.iter().map(|v| unsafe { v.assume_init() }).collect()
}

fn isas() -> impl Iterator<Item = Isa> {
    [Isa::Avx512, Isa::Avx2, Isa::Portable]
        .into_iter()
        .filter(|i| i.supported())
}

#[test]
fn external_wrenches_match_pinocchio_fext() {
    let model = panda();
    let reference = load_json("panda_loads.json");
    let links: Vec<String> = serde_json::from_value(reference["wrench_links"].clone()).unwrap();
    let n = model.dof();
    let (qs, vs, accs, taus, wrenches) = (
        rows(&reference, "q"),
        rows(&reference, "v"),
        rows(&reference, "a"),
        rows(&reference, "tau"),
        rows(&reference, "wrenches"),
    );
    let (tau_ref, nle_ref, qdd_ref) = (
        rows(&reference, "tau_wrench"),
        rows(&reference, "nle_wrench"),
        rows(&reference, "qdd_wrench"),
    );
    let mut data = Data::new(&model);
    let mut out = vec![0.0; n];
    let mut rigid = vec![0.0; n];
    for k in 0..qs.len() {
        let loads = loads_of(&model, &links, &wrenches[k]);
        rnea_with_loads(
            &model, &mut data, &qs[k], &vs[k], &accs[k], &loads, &mut out,
        )
        .unwrap();
        let e = relative_error(&out, &tau_ref[k]);
        assert!(e <= TOLERANCE, "sample {k}: tau with wrenches rel {e:e}");
        // The wrenches matter: without them τ is far from the reference.
        rnea(&model, &mut data, &qs[k], &vs[k], &accs[k], &mut rigid).unwrap();
        assert!(relative_error(&rigid, &tau_ref[k]) > 1e-3, "sample {k}");
        nonlinear_effects_with_loads(&model, &mut data, &qs[k], &vs[k], &loads, &mut out).unwrap();
        let e = relative_error(&out, &nle_ref[k]);
        assert!(e <= TOLERANCE, "sample {k}: nle with wrenches rel {e:e}");
        forward_dynamics_with_loads(
            &model, &mut data, &qs[k], &vs[k], &taus[k], &loads, &mut out,
        )
        .unwrap();
        let e = relative_error(&out, &qdd_ref[k]);
        assert!(
            e <= TOLERANCE,
            "sample {k}: forward dynamics with wrenches rel {e:e}"
        );
        for isa in isas() {
            let id: Vec<f64> = [&qs[k][..], &vs[k], &accs[k]].concat();
            let lanes = on_lanes(isa, &model, Operation::InverseDynamics, &loads, &id);
            let e = relative_error(&lanes, &tau_ref[k]);
            assert!(e <= TOLERANCE, "{isa:?} sample {k}: tau rel {e:e}");
            let nle: Vec<f64> = [&qs[k][..], &vs[k]].concat();
            let lanes = on_lanes(isa, &model, Operation::NonlinearEffects, &loads, &nle);
            let e = relative_error(&lanes, &nle_ref[k]);
            assert!(e <= TOLERANCE, "{isa:?} sample {k}: nle rel {e:e}");
            let fd: Vec<f64> = [&qs[k][..], &vs[k], &taus[k]].concat();
            let lanes = on_lanes(isa, &model, Operation::ForwardDynamics, &loads, &fd);
            let e = relative_error(&lanes, &qdd_ref[k]);
            assert!(e <= TOLERANCE, "{isa:?} sample {k}: qdd rel {e:e}");
        }
    }
}

#[test]
fn a_wrench_on_a_link_fixed_to_the_root_changes_nothing_and_a_missing_link_is_refused() {
    let model = panda();
    let mut loads = Loads::default();
    let root = model.link_index("panda_link0").unwrap();
    loads
        .add_link_wrench(&model, root, DVec3::new(1.0, 2.0, 3.0), DVec3::ONE)
        .unwrap();
    assert!(loads.wrenches().is_empty());
    let links = model.link_names().len();
    let error = loads
        .add_link_wrench(&model, links, DVec3::X, DVec3::ZERO)
        .unwrap_err();
    assert_eq!((error.link, error.links), (links, links));
}

#[test]
fn a_payload_matches_pinocchio_and_clearing_it_restores_the_model() {
    let model = panda();
    let reference = load_json("panda_loads.json");
    let payload = &reference["payload"];
    let link = payload["link"].as_str().unwrap();
    let number = |v: &serde_json::Value| v.as_f64().unwrap();
    let com: Vec<f64> = payload["com"]
        .as_array()
        .unwrap()
        .iter()
        .map(number)
        .collect();
    let rows_of_inertia: Vec<Vec<f64>> = payload["inertia"]
        .as_array()
        .unwrap()
        .iter()
        .map(|r| r.as_array().unwrap().iter().map(number).collect())
        .collect();
    let inertia = DMat3::from_cols(
        DVec3::new(
            rows_of_inertia[0][0],
            rows_of_inertia[1][0],
            rows_of_inertia[2][0],
        ),
        DVec3::new(
            rows_of_inertia[0][1],
            rows_of_inertia[1][1],
            rows_of_inertia[2][1],
        ),
        DVec3::new(
            rows_of_inertia[0][2],
            rows_of_inertia[1][2],
            rows_of_inertia[2][2],
        ),
    );
    let inertial = Inertial {
        mass: number(&payload["mass"]),
        com: DVec3::new(com[0], com[1], com[2]),
        inertia_about_com: inertia,
    };
    let loaded = model.with_payload(link, Some(inertial)).unwrap();
    assert_eq!(loaded.link_names(), model.link_names());
    assert!((loaded.total_mass() - model.total_mass() - inertial.mass).abs() < 1e-12);
    // Replacing it keeps one payload per link.
    let replaced = loaded.with_payload(link, Some(inertial)).unwrap();
    assert_eq!(replaced.payloads().len(), 1);
    let n = model.dof();
    let (qs, vs, accs, taus) = (
        rows(&reference, "q"),
        rows(&reference, "v"),
        rows(&reference, "a"),
        rows(&reference, "tau"),
    );
    let (tau_ref, m_ref, qdd_ref) = (
        rows(&reference, "tau_payload"),
        rows(&reference, "M_payload"),
        rows(&reference, "qdd_payload"),
    );
    let mut data = Data::new(&loaded);
    let mut out = vec![0.0; n];
    let mut mass = DMatrix::zeros(n, n);
    for k in 0..qs.len() {
        rnea(&replaced, &mut data, &qs[k], &vs[k], &accs[k], &mut out).unwrap();
        let e = relative_error(&out, &tau_ref[k]);
        assert!(e <= TOLERANCE, "sample {k}: tau with payload rel {e:e}");
        mass_matrix(&loaded, &mut data, &qs[k], &mut mass).unwrap();
        let e = relative_error(mass.as_slice(), &m_ref[k]);
        assert!(e <= TOLERANCE, "sample {k}: M with payload rel {e:e}");
        forward_dynamics(&loaded, &mut data, &qs[k], &vs[k], &taus[k], &mut out).unwrap();
        let e = relative_error(&out, &qdd_ref[k]);
        assert!(e <= TOLERANCE, "sample {k}: qdd with payload rel {e:e}");
        for isa in isas() {
            let lanes = on_lanes(isa, &loaded, Operation::MassMatrix, &Loads::NONE, &qs[k]);
            let e = relative_error(&lanes, &m_ref[k]);
            assert!(
                e <= TOLERANCE,
                "{isa:?} sample {k}: M with payload rel {e:e}"
            );
        }
    }
    let cleared = loaded.with_payload(link, None).unwrap();
    assert!(cleared.payloads().is_empty());
    assert_eq!(cleared.constants(), model.constants());
    assert!(model.with_payload("no_such_link", Some(inertial)).is_err());
    let negative = Inertial {
        mass: -1.0,
        ..inertial
    };
    assert!(model.with_payload(link, Some(negative)).is_err());
}

/// The friction switch: roboticstoolbox's PUMA 560 with its friction (`tau_rtb_default`) from a
/// model built without friction when a request turns it on, and the armature-only τ
/// (`tau_armature`) from one built with friction when a request turns it off.
#[test]
fn the_friction_switch_overrides_the_model_default() {
    let mut rotors = nonphysical_allowed();
    rotors.build.armature = true;
    let without = load_file("dh_puma560_mdh.json", rotors);
    rotors.build.friction = true;
    let with = load_file("dh_puma560_mdh.json", rotors);
    assert!(!without.has_friction() && without.gives_friction() && with.has_friction());
    let reference = load_json("dh_puma560_mdh.json");
    let (qs, vs, accs) = (
        rows(&reference, "q"),
        rows(&reference, "v"),
        rows(&reference, "a"),
    );
    let (with_friction, armature_only) = (
        rows(&reference, "tau_rtb_default"),
        rows(&reference, "tau_armature"),
    );
    let (mut on, mut off) = (Loads::default(), Loads::default());
    on.friction = FrictionSwitch::On;
    off.friction = FrictionSwitch::Off;
    let n = with.dof();
    let mut data = Data::new(&with);
    let mut out = vec![0.0; n];
    for k in 0..qs.len() {
        for (model, loads, expected) in [
            (&without, &on, &with_friction[k]),
            (&with, &off, &armature_only[k]),
            (&with, &Loads::NONE, &with_friction[k]),
            (&without, &Loads::NONE, &armature_only[k]),
        ] {
            rnea_with_loads(model, &mut data, &qs[k], &vs[k], &accs[k], loads, &mut out).unwrap();
            let e = relative_error(&out, expected);
            assert!(e <= TOLERANCE, "sample {k} {:?}: rel {e:e}", loads.friction);
            for isa in isas() {
                let id: Vec<f64> = [&qs[k][..], &vs[k], &accs[k]].concat();
                let lanes = on_lanes(isa, model, Operation::InverseDynamics, loads, &id);
                let e = relative_error(&lanes, expected);
                assert!(
                    e <= TOLERANCE,
                    "{isa:?} sample {k} {:?}: rel {e:e}",
                    loads.friction
                );
            }
        }
    }
}

/// A URDF's side-file `<stem>.joints.toml` gives armature and friction per joint: M's diagonal
/// gains the armature, τ the armature · q̈ and the friction of q̇'s sign; mistakes in it are
/// errors naming the file and joint.
#[test]
fn a_side_file_gives_a_urdf_armature_and_friction() {
    let dir = std::env::temp_dir().join(format!("torqued_side_file_{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let urdf = dir.join("arm.urdf");
    std::fs::copy(
        concat!(env!("CARGO_MANIFEST_DIR"), "/models/panda_arm.urdf"),
        &urdf,
    )
    .unwrap();
    let side = dir.join("arm.joints.toml");
    std::fs::write(
        &side,
        "[panda_joint2]\narmature = 0.25\nviscous = 0.5\ncoulomb = 0.2\n\
         [panda_joint7]\ncoulomb_positive = 0.1\ncoulomb_negative = -0.3\n",
    )
    .unwrap();
    let mut options = LoadOptions::default();
    options.build.armature = true;
    options.build.friction = true;
    let path = urdf.to_str().unwrap();
    let model = load_model(path, options).unwrap();
    let rigid = panda();
    let c = model.constants();
    assert_eq!(c[1].armature, 0.25);
    assert_eq!(
        (c[1].friction.viscous, c[1].friction.coulomb_positive),
        (0.5, 0.2)
    );
    assert_eq!(c[1].friction.coulomb_negative, -0.2);
    assert_eq!(
        (
            c[6].friction.coulomb_positive,
            c[6].friction.coulomb_negative
        ),
        (0.1, -0.3)
    );
    let n = model.dof();
    let (q, qd, qdd) = (vec![0.3; n], vec![-0.7; n], vec![1.5; n]);
    let mut data = Data::new(&model);
    let (mut with, mut without) = (vec![0.0; n], vec![0.0; n]);
    rnea(&model, &mut data, &q, &qd, &qdd, &mut with).unwrap();
    rnea(&rigid, &mut data, &q, &qd, &qdd, &mut without).unwrap();
    // The file's own <dynamics> where the side-file says nothing.
    for j in 0..n {
        let expected = without[j] + c[j].armature * qdd[j] + c[j].friction.torque(qd[j]);
        assert!((with[j] - expected).abs() <= 1e-12, "joint {j}");
    }
    assert!((with[1] - (without[1] + 0.25 * 1.5 + 0.5 * -0.7 - 0.2)).abs() <= 1e-12);
    assert!((with[6] - without[6] - c[6].friction.viscous * -0.7 + 0.3).abs() <= 1e-12);
    let (mut m, mut m_rigid) = (DMatrix::zeros(n, n), DMatrix::zeros(n, n));
    mass_matrix(&model, &mut data, &q, &mut m).unwrap();
    mass_matrix(&rigid, &mut data, &q, &mut m_rigid).unwrap();
    assert!((m[(1, 1)] - m_rigid[(1, 1)] - 0.25).abs() <= 1e-12);
    assert!((m[(0, 0)] - m_rigid[(0, 0)]).abs() <= 1e-12);
    for (text, says) in [
        ("[nope]\narmature = 1.0\n", "no joint 'nope'"),
        ("[panda_joint8]\narmature = 1.0\n", "is fixed"),
        ("[panda_joint1]\narmature = -1.0\n", "non-negative"),
        ("[panda_joint1]\ncoulomb_negative = 0.5\n", "non-positive"),
        ("[panda_joint1]\ninertia = 1.0\n", "unknown field"),
        (
            "[panda_joint1]\ncoulomb = 1.0\ncoulomb_positive = 1.0\n",
            "not both",
        ),
    ] {
        std::fs::write(&side, text).unwrap();
        let error = load_model(path, options).unwrap_err().to_string();
        assert!(
            error.contains(says) && error.contains("arm.joints.toml"),
            "{text}: {error}"
        );
    }
    std::fs::remove_dir_all(&dir).unwrap();
}
