//! Bad models and bad inputs give typed errors, never panics.

use torqued_dynamics::model::source::{load_model, LoadOptions};
use torqued_dynamics::model::urdf::{parse_urdf, UrdfOptions};
use torqued_dynamics::{gravity, rnea, Data, InputError, Model, ModelError};

fn urdf_with_joint(kind: &str, extra: &str) -> String {
    format!(
        r#"<robot name="r"><link name="a"/><link name="b"><inertial><mass value="1"/>
        <inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"/></inertial></link>
        <link name="c"/>
        <joint name="j0" type="revolute"><parent link="a"/><child link="c"/><axis xyz="0 0 1"/>
          <limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
        <joint name="j1" type="{kind}"><parent link="a"/><child link="b"/><axis xyz="0 0 1"/>
          <limit lower="-1" upper="1" effort="1" velocity="1"/>{extra}</joint></robot>"#
    )
}

#[test]
fn floating_and_planar_joints_are_refused_by_name() {
    for kind in ["floating", "planar"] {
        let err = parse_urdf(&urdf_with_joint(kind, ""), UrdfOptions::default()).unwrap_err();
        assert!(
            matches!(&err, ModelError::UnsupportedJoint { joint, .. } if joint == "j1"),
            "{err}"
        );
    }
}

#[test]
fn mimic_joints_need_an_explicit_option() {
    let text = urdf_with_joint("revolute", r#"<mimic joint="j0" multiplier="2"/>"#);
    let err = parse_urdf(&text, UrdfOptions::default()).unwrap_err();
    assert!(err.to_string().contains("'j1'"), "{err}");
    let description = parse_urdf(
        &text,
        UrdfOptions {
            mimic_as_independent: true,
        },
    )
    .unwrap();
    assert_eq!(Model::build(&description).unwrap().dof(), 2);
}

#[test]
fn unknown_models_and_missing_files_are_errors() {
    let err = load_model("no_such_robot", LoadOptions::default()).unwrap_err();
    assert!(matches!(err, ModelError::Unknown { .. }));
    assert!(
        err.to_string().contains("panda"),
        "lists the built-ins: {err}"
    );
    let err = load_model("/nonexistent/robot.urdf", LoadOptions::default()).unwrap_err();
    assert!(matches!(err, ModelError::Io { .. }));
    assert!(load_model("chain0", LoadOptions::default()).is_err());
}

#[test]
fn wrong_lengths_and_non_finite_inputs_are_typed_errors() {
    let model = load_model("panda", LoadOptions::default()).unwrap();
    let mut data = Data::new(&model);
    let ok = [0.1; 7];
    let mut tau = [0.0; 7];
    assert_eq!(
        rnea(&model, &mut data, &[0.0; 6], &ok, &ok, &mut tau),
        Err(InputError::WrongLength {
            field: "q",
            expected: 7,
            got: 6
        })
    );
    let mut bad = ok;
    bad[3] = f64::NAN;
    assert_eq!(
        rnea(&model, &mut data, &ok, &bad, &ok, &mut tau),
        Err(InputError::NonFinite {
            field: "qd",
            index: 3
        })
    );
    bad[3] = f64::INFINITY;
    assert_eq!(
        gravity(&model, &mut data, &bad, &mut tau),
        Err(InputError::NonFinite {
            field: "q",
            index: 3
        })
    );
    assert!(matches!(
        gravity(&model, &mut data, &ok, &mut [0.0; 3]),
        Err(InputError::WrongLength { field: "tau", .. })
    ));
    let other = load_model("ur5", LoadOptions::default()).unwrap();
    assert_eq!(
        gravity(&other, &mut data, &[0.0; 6], &mut [0.0; 6]),
        Err(InputError::DataMismatch)
    );
}

#[test]
fn finite_inputs_that_overflow_are_an_error_not_nan() {
    let model = load_model("panda", LoadOptions::default()).unwrap();
    let mut data = Data::new(&model);
    let mut tau = [0.0; 7];
    let err = rnea(
        &model,
        &mut data,
        &[0.1; 7],
        &[1e200; 7],
        &[0.0; 7],
        &mut tau,
    )
    .unwrap_err();
    assert!(matches!(err, InputError::NonFiniteResult { .. }), "{err}");
    // Every kernel reports it in a batch (lanes and scalar, pool or not).
    let mut wire = vec![0.1; 64 * 21];
    wire[40 * 21 + 9] = 1e200;
    let mut out = vec![0.0; 64 * 7];
    let model = std::sync::Arc::new(model);
    for choice in [
        torqued_dynamics::KernelChoice::Scalar,
        torqued_dynamics::KernelChoice::Simd,
    ] {
        let mut engine = torqued_dynamics::BatchEngine::new(model.clone(), 1, choice);
        assert!(!engine.evaluate(
            torqued_dynamics::Operation::InverseDynamics,
            &wire,
            &mut out
        ));
    }
}
