//! The engine against reference data from established dynamics libraries (Pinocchio, cross-
//! checked with MuJoCo and Drake; roboticstoolbox-python for DH tables): τ and g for every
//! sample of every model, to 1e-9 relative.

mod common;

use common::{data_path, load_json, relative_error, rows};
use torqued_server::model::source::{load_model, LoadOptions};
use torqued_server::{gravity, rnea, Data, Model};

const TOLERANCE: f64 = 1e-9;

fn check(model: &Model, reference: &str, q_key: &str, tau_key: &str) {
    let data_json = load_json(reference);
    if let Some(names) = data_json["joint_names"].as_array() {
        let want: Vec<&str> = names.iter().map(|n| n.as_str().unwrap()).collect();
        let got: Vec<&str> = model.joint_names().collect();
        assert_eq!(got, want, "{reference}: dof order");
    }
    let (qs, vs, accs) = (
        rows(&data_json, q_key),
        rows(&data_json, "v"),
        rows(&data_json, "a"),
    );
    let (taus, gs) = (rows(&data_json, tau_key), rows(&data_json, "g"));
    assert_eq!(qs.len(), 50, "{reference}: sample count");
    let mut data = Data::new(model);
    let mut tau = vec![0.0; model.dof];
    let mut worst = (0.0f64, 0.0f64);
    for k in 0..qs.len() {
        rnea(model, &mut data, &qs[k], &vs[k], &accs[k], &mut tau).unwrap();
        let e = relative_error(&tau, &taus[k]);
        assert!(
            e <= TOLERANCE,
            "{reference} sample {k}: tau {tau:?} vs {:?} (rel {e:e})",
            taus[k]
        );
        worst.0 = worst.0.max(e);
        gravity(model, &mut data, &qs[k], &mut tau).unwrap();
        let e = relative_error(&tau, &gs[k]);
        assert!(
            e <= TOLERANCE,
            "{reference} sample {k}: g {tau:?} vs {:?} (rel {e:e})",
            gs[k]
        );
        worst.1 = worst.1.max(e);
    }
    eprintln!(
        "{reference}: worst relative error tau {:e}, g {:e}",
        worst.0, worst.1
    );
}

fn builtin(name: &str) -> Model {
    load_model(name, LoadOptions::default()).unwrap()
}

#[test]
fn panda_urdf_matches_pinocchio() {
    check(&builtin("panda"), "panda_arm.json", "q_angle", "tau");
}

#[test]
fn ur5_urdf_matches_pinocchio() {
    check(&builtin("ur5"), "ur5.json", "q_angle", "tau");
}

#[test]
fn solo12_tree_matches_pinocchio() {
    check(&builtin("solo12"), "solo12_fixed.json", "q_angle", "tau");
}

#[test]
fn double_pendulum_matches_pinocchio() {
    check(
        &builtin("double_pendulum"),
        "double_pendulum.json",
        "q_angle",
        "tau",
    );
}

fn dh_file(file: &str) -> Model {
    let path = data_path(file);
    load_model(path.to_str().unwrap(), LoadOptions::default()).unwrap()
}

#[test]
fn puma560_modified_dh_matches_toolbox() {
    check(
        &dh_file("dh_puma560_mdh.json"),
        "dh_puma560_mdh.json",
        "q",
        "tau_rigid",
    );
    check(&builtin("puma560"), "dh_puma560_mdh.json", "q", "tau_rigid");
}

#[test]
fn panda_modified_dh_matches_toolbox() {
    check(
        &dh_file("dh_panda_mdh.json"),
        "dh_panda_mdh.json",
        "q",
        "tau_rigid",
    );
}

#[test]
fn twolink_modified_dh_with_rotated_base_matches_toolbox() {
    check(
        &dh_file("dh_twolink_mdh.json"),
        "dh_twolink_mdh.json",
        "q",
        "tau_rigid",
    );
}

#[test]
fn twolink_standard_dh_with_rotated_base_matches_toolbox() {
    check(
        &dh_file("dh_twolink_std.json"),
        "dh_twolink_std.json",
        "q",
        "tau_rigid",
    );
}
