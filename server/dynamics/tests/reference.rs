//! The engine against reference data from established dynamics libraries (Pinocchio, cross-
//! checked with MuJoCo and Drake; roboticstoolbox-python for DH tables): τ and g for every
//! sample of every model, to 1e-9 relative.

mod common;

use common::{builtin, data_path, load_file, load_json, nonphysical_allowed, relative_error, rows};
use torqued_dynamics::model::source::{load_model, LoadOptions};
use torqued_dynamics::model::{BuildOptions, DofOrder};
use torqued_dynamics::{gravity, rnea, Data, Model};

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
    let mut tau = vec![0.0; model.dof()];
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
    load_file(file, LoadOptions::default())
}

#[test]
fn stanford_standard_dh_with_prismatic_offsets_matches_toolbox() {
    let path = data_path("dh_stanford_std.json");
    let strict = load_model(path.to_str().unwrap(), LoadOptions::default()).unwrap_err();
    assert!(
        strict.to_string().contains("link 'link5'") && strict.to_string().contains("triangle"),
        "{strict}"
    );
    let model = load_file("dh_stanford_std.json", nonphysical_allowed());
    assert!(model.warnings().iter().any(|w| w.contains("link 'link5'")));
    check(&model, "dh_stanford_std.json", "q", "tau_rigid");
}

#[test]
fn modified_dh_with_prismatic_rows_matches_toolbox() {
    check(
        &dh_file("dh_prismatic_mdh.json"),
        "dh_prismatic_mdh.json",
        "q",
        "tau_rigid",
    );
}

/// Sibling joints declared out of name order: Pinocchio's order (the default) is depth-first
/// with siblings sorted by name, and the torques match Pinocchio's in that order.
#[test]
fn humanoid_tree_in_pinocchio_dof_order_matches_pinocchio() {
    let model = load_file("humanoid_unsorted.urdf", LoadOptions::default());
    check(&model, "humanoid_unsorted.json", "q_angle", "tau");
}

/// File order stays available as an explicit option, and is a permutation of the same dynamics.
#[test]
fn humanoid_tree_in_file_order_is_the_same_dynamics_permuted() {
    let reference = load_json("humanoid_unsorted.json");
    let names = |key: &str| -> Vec<String> {
        reference[key]
            .as_array()
            .unwrap()
            .iter()
            .map(|n| n.as_str().unwrap().to_string())
            .collect()
    };
    let (pinocchio_order, file_order) = (names("joint_names"), names("file_order"));
    assert_ne!(
        pinocchio_order, file_order,
        "the test tree must tell the orders apart"
    );
    let options = LoadOptions {
        build: BuildOptions {
            dof_order: DofOrder::File,
            ..BuildOptions::default()
        },
        ..LoadOptions::default()
    };
    let model = load_file("humanoid_unsorted.urdf", options);
    let got: Vec<&str> = model.joint_names().collect();
    assert_eq!(got, file_order);
    // file position of each Pinocchio-order dof
    let position: Vec<usize> = pinocchio_order
        .iter()
        .map(|name| file_order.iter().position(|f| f == name).unwrap())
        .collect();
    let to_file = |values: &[f64]| {
        let mut out = vec![0.0; values.len()];
        for (k, &p) in position.iter().enumerate() {
            out[p] = values[k];
        }
        out
    };
    let (qs, vs, accs, taus) = (
        rows(&reference, "q_angle"),
        rows(&reference, "v"),
        rows(&reference, "a"),
        rows(&reference, "tau"),
    );
    assert_eq!(qs.len(), 50);
    let mut data = Data::new(&model);
    let mut tau = vec![0.0; model.dof()];
    for k in 0..qs.len() {
        rnea(
            &model,
            &mut data,
            &to_file(&qs[k]),
            &to_file(&vs[k]),
            &to_file(&accs[k]),
            &mut tau,
        )
        .unwrap();
        let e = relative_error(&tau, &to_file(&taus[k]));
        assert!(e <= TOLERANCE, "sample {k}: rel {e:e}");
    }
}

#[test]
fn puma560_modified_dh_matches_toolbox() {
    check(
        &load_file("dh_puma560_mdh.json", nonphysical_allowed()),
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
