//! Strict and physically checked model files: every typo and every impossible value is an error
//! that names what is wrong and where; suspicious but computable models load with warnings.

use torqued_dynamics::model::dh::DhTable;
use torqued_dynamics::model::source::{load_model, LoadOptions};
use torqued_dynamics::model::urdf::{parse_urdf, UrdfOptions};
use torqued_dynamics::model::{BuildOptions, Model, ModelError, TriangleInequality};

/// A two-joint URDF; `link_b` is the inertial of the moving link `b`, `joint_j1` extra text
/// inside joint `j1`.
fn urdf(inertial_b: &str, joint_j1: &str) -> String {
    format!(
        r#"<robot name="r"><link name="a"/>
        <link name="b">{inertial_b}</link>
        <link name="c"><inertial><mass value="1"/>
          <inertia ixx="0.1" ixy="0" ixz="0" iyy="0.1" iyz="0" izz="0.1"/></inertial></link>
        <joint name="j0" type="revolute"><parent link="a"/><child link="b"/><axis xyz="0 0 1"/>
          <limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
        <joint name="j1" type="revolute"><parent link="b"/><child link="c"/>
          <limit lower="-1" upper="1" effort="1" velocity="1"/>{joint_j1}</joint></robot>"#
    )
}

fn inertial(mass: &str, ixx: &str, iyy: &str, izz: &str, ixy: &str) -> String {
    format!(
        r#"<inertial><mass value="{mass}"/><inertia ixx="{ixx}" ixy="{ixy}" ixz="0" iyy="{iyy}" iyz="0" izz="{izz}"/></inertial>"#
    )
}

fn build(text: &str) -> Result<Model, ModelError> {
    Model::build(&parse_urdf(text, UrdfOptions::default())?)
}

fn error_of(text: &str) -> String {
    match build(text) {
        Ok(_) => panic!("loaded, but should have been refused:\n{text}"),
        Err(e) => e.to_string(),
    }
}

const AXIS_Z: &str = r#"<axis xyz="0 0 1"/>"#;

#[test]
fn a_physical_model_loads_without_warnings() {
    let model = build(&urdf(&inertial("2", "0.1", "0.1", "0.1", "0"), AXIS_Z)).unwrap();
    assert_eq!(model.dof(), 2);
    assert!(model.warnings().is_empty(), "{:?}", model.warnings());
}

#[test]
fn impossible_inertials_are_refused_naming_the_link() {
    for (inertial_b, says) in [
        (inertial("-3", "0.1", "0.1", "0.1", "0"), "mass"),
        (inertial("NaN", "0.1", "0.1", "0.1", "0"), "mass"),
        (inertial("inf", "0.1", "0.1", "0.1", "0"), "mass"),
        (
            inertial("1", "-1", "0.1", "0.1", "0"),
            "positive semi-definite",
        ),
        (
            inertial("1", "0.1", "0.1", "0.1", "0.5"),
            "positive semi-definite",
        ),
        (
            inertial("1", "0.1", "0.1", "0.5", "0"),
            "triangle inequality",
        ),
        (inertial("1", "NaN", "0.1", "0.1", "0"), "not finite"),
    ] {
        let err = error_of(&urdf(&inertial_b, AXIS_Z));
        assert!(
            err.contains("link 'b'") && err.contains(says),
            "{says}: {err}"
        );
    }
}

#[test]
fn the_triangle_inequality_can_be_relaxed_explicitly_to_a_warning() {
    let text = urdf(&inertial("1", "0.1", "0.1", "0.5", "0"), AXIS_Z);
    let description = parse_urdf(&text, UrdfOptions::default()).unwrap();
    let options = BuildOptions {
        triangle_inequality: TriangleInequality::Warn,
        ..BuildOptions::default()
    };
    let model = Model::build_with(&description, options).unwrap();
    assert!(
        model
            .warnings()
            .iter()
            .any(|w| w.contains("link 'b'") && w.contains("triangle")),
        "{:?}",
        model.warnings()
    );
    // Negative masses stay refused whatever the option.
    let text = urdf(&inertial("-1", "0.1", "0.1", "0.1", "0"), AXIS_Z);
    let description = parse_urdf(&text, UrdfOptions::default()).unwrap();
    assert!(Model::build_with(&description, options).is_err());
}

#[test]
fn bad_origins_axes_and_duplicate_names_are_refused() {
    let good = inertial("1", "0.1", "0.1", "0.1", "0");
    for (joint_j1, says) in [
        (r#"<axis xyz="0 0 0"/>"#, "zero length"),
        (r#"<axis xyz="0 NaN 1"/>"#, "axis is not finite"),
        (
            r#"<axis xyz="0 0 1"/><origin xyz="0 inf 0" rpy="0 0 0"/>"#,
            "origin",
        ),
        (
            r#"<axis xyz="0 0 1"/><origin xyz="0 0 0" rpy="NaN 0 0"/>"#,
            "origin",
        ),
    ] {
        let err = error_of(&urdf(&good, joint_j1));
        assert!(
            err.contains("joint 'j1'") && err.contains(says),
            "{says}: {err}"
        );
    }
    let twice = urdf(&good, AXIS_Z).replace(r#"name="j1""#, r#"name="j0""#);
    assert!(error_of(&twice).contains("joint 'j0' is defined twice"));
    let link_twice =
        urdf(&good, AXIS_Z).replace("<link name=\"a\"/>", "<link name=\"a\"/><link name=\"a\"/>");
    assert!(
        error_of(&link_twice).contains("'a'"),
        "{}",
        error_of(&link_twice)
    );
}

#[test]
fn a_moving_subtree_without_mass_or_inertia_is_a_warning() {
    let text = urdf("", AXIS_Z).replace(
        r#"<link name="c"><inertial><mass value="1"/>
          <inertia ixx="0.1" ixy="0" ixz="0" iyy="0.1" iyz="0" izz="0.1"/></inertial></link>"#,
        r#"<link name="c"/>"#,
    );
    let model = build(&text).unwrap();
    assert!(
        model
            .warnings()
            .iter()
            .any(|w| w.contains("joint 'j1'") && w.contains("singular")),
        "{:?}",
        model.warnings()
    );
}

#[test]
fn urdf_errors_say_where() {
    let text = "<robot name=\"x\">\n<link name=\"a\"/>\n<joint name=\"j\" type=\"revolute\">\n<parent link=\"a\"/>\n</joint>\n</robot>";
    let err = build(text).unwrap_err().to_string();
    assert!(
        err.contains("line 3") && err.contains("joint name=\"j\""),
        "{err}"
    );
    let text = "<robot name=\"x\">\n<link name=\"a\">\n</lnk>\n</robot>";
    let err = build(text).unwrap_err().to_string();
    assert!(err.contains("3:"), "{err}");
}

/// A model in which nothing moves has no degree of freedom and nothing to compute: refused at
/// load, saying so, instead of loading as a 0-dof model.
#[test]
fn a_model_without_a_moving_joint_is_refused() {
    let single_link = r#"<robot name="x"><link name="a"/></robot>"#;
    let err = error_of(single_link);
    assert!(
        err.contains("no joints") && err.contains("'a'") && err.contains("at least one"),
        "{err}"
    );
    let all_fixed = r#"<robot name="x"><link name="a"/><link name="b"/><link name="c"/>
        <joint name="f1" type="fixed"><parent link="a"/><child link="b"/></joint>
        <joint name="f2" type="fixed"><parent link="b"/><child link="c"/></joint></robot>"#;
    let err = error_of(all_fixed);
    assert!(
        err.contains("no moving joint") && err.contains("2 joint(s) are all fixed"),
        "{err}"
    );
    // A DH table without rows.
    let err = dh("joints = []", &[]).unwrap_err().to_string();
    assert!(err.contains("no joints"), "{err}");
    // One moving joint is enough.
    let one = r#"<robot name="x"><link name="a"/><link name="b"><inertial><mass value="1"/>
        <inertia ixx="0.1" ixy="0" ixz="0" iyy="0.1" iyz="0" izz="0.1"/></inertial></link>
        <joint name="j" type="continuous"><parent link="a"/><child link="b"/>
        <axis xyz="0 0 1"/></joint></robot>"#;
    assert_eq!(build(one).unwrap().dof(), 1);
}

/// A document whose root element is not `<robot>` is not a URDF (urdf-rs would read the
/// children of any root element).
#[test]
fn a_document_that_is_not_a_robot_is_refused() {
    for text in [
        "<notarobot/>",
        r#"<notarobot name="x"><link name="a"/><link name="b"/>
            <joint name="j" type="revolute"><parent link="a"/><child link="b"/>
            <limit lower="-1" upper="1" effort="1" velocity="1"/></joint></notarobot>"#,
    ] {
        let err = error_of(text);
        assert!(
            err.contains("<notarobot>") && err.contains("not a URDF"),
            "{err}"
        );
    }
    let err = error_of("<robot name=\"x\"><link name=\"a\">");
    assert!(err.contains("XML syntax"), "{err}");
}

#[test]
fn a_missing_file_gives_its_reason_once() {
    let err = load_model("/nonexistent/robot.urdf", LoadOptions::default()).unwrap_err();
    let chain = anyhow_like_chain(&err);
    assert_eq!(chain.matches("No such file").count(), 1, "{chain}");
}

/// The message with its sources, as `{:#}` of anyhow prints it.
fn anyhow_like_chain(err: &dyn std::error::Error) -> String {
    let mut text = err.to_string();
    let mut source = err.source();
    while let Some(s) = source {
        text.push_str(&format!(": {s}"));
        source = s.source();
    }
    text
}

const DH_ROW: &str = r#"
[[joints]]
type = "R"
a = 0.1
alpha = 0.0
d = 0.2
mass = 1.0
com = [0.0, 0.0, 0.1]
inertia = [[0.01, 0.0, 0.0], [0.0, 0.01, 0.0], [0.0, 0.0, 0.01]]
"#;

fn dh(extra_top: &str, rows: &[&str]) -> Result<Model, ModelError> {
    let text = format!(
        "convention = \"modified\"\n{extra_top}\n{}",
        rows.join("\n")
    );
    let table = DhTable::parse_toml(&text)?;
    Model::build(&table.to_description("t")?)
}

#[test]
fn unknown_dh_fields_are_errors_naming_field_and_row() {
    assert!(dh("", &[DH_ROW, DH_ROW]).is_ok());
    let typo = DH_ROW.replace("d = 0.2", "d = 0.2\nofset = 0.5");
    let err = dh("", &[DH_ROW, &typo]).unwrap_err().to_string();
    assert!(err.contains("joint 2") && err.contains("ofset"), "{err}");
    let err = dh("gravty = [0.0, 0.0, -9.81]", &[DH_ROW])
        .unwrap_err()
        .to_string();
    assert!(err.contains("gravty"), "{err}");
    // The aliases of roboticstoolbox exports still read.
    let aliased = DH_ROW
        .replace("mass =", "m =")
        .replace("com =", "r =")
        .replace("inertia =", "I_com =");
    assert!(dh("gravity_world = [0.0, 0.0, -9.81]", &[&aliased]).is_ok());
}

#[test]
fn dh_joint_variables_are_not_given_as_fixed_values() {
    let p_with_d = DH_ROW.replace("type = \"R\"", "type = \"P\"");
    let err = dh("", &[&p_with_d]).unwrap_err().to_string();
    assert!(
        err.contains("joint 1") && err.contains("prismatic"),
        "{err}"
    );
    let r_with_theta = DH_ROW.replace("d = 0.2", "d = 0.2\ntheta = 0.3");
    let err = dh("", &[&r_with_theta]).unwrap_err().to_string();
    assert!(err.contains("joint 1") && err.contains("revolute"), "{err}");
    let err = dh("mdh = false", &[DH_ROW]).unwrap_err().to_string();
    assert!(err.contains("contradicts"), "{err}");
    let err = dh("n = 3", &[DH_ROW]).unwrap_err().to_string();
    assert!(err.contains("n = 3"), "{err}");
}

/// A prismatic row's offset slides, it does not turn: τ of a P row with an offset equals τ of
/// the same row without it at q + offset.
#[test]
fn a_prismatic_offset_adds_to_the_joint_variable() {
    let row = |offset: f64| {
        format!(
            "[[joints]]\ntype = \"P\"\na = 0.1\nalpha = 0.4\ntheta = 0.7\noffset = {offset}\nmass = 2.0\ncom = [0.01, 0.02, 0.1]\ninertia = [[0.02, 0.0, 0.0], [0.0, 0.03, 0.0], [0.0, 0.0, 0.025]]\n"
        )
    };
    let revolute = DH_ROW.replace("alpha = 0.0", "alpha = 1.0");
    for convention in ["modified", "standard"] {
        let model = |offset: f64| {
            let text = format!("convention = \"{convention}\"\n{revolute}\n{}", row(offset));
            Model::build(
                &DhTable::parse_toml(&text)
                    .unwrap()
                    .to_description("t")
                    .unwrap(),
            )
            .unwrap()
        };
        let (with, without) = (model(0.25), model(0.0));
        let mut data = torqued_dynamics::Data::new(&with);
        let (mut a, mut b) = ([0.0; 2], [0.0; 2]);
        torqued_dynamics::gravity(&with, &mut data, &[0.3, 0.1], &mut a).unwrap();
        torqued_dynamics::gravity(&without, &mut data, &[0.3, 0.35], &mut b).unwrap();
        for (x, y) in a.iter().zip(&b) {
            assert!(
                (x - y).abs() <= 1e-12 * (1.0 + y.abs()),
                "{convention}: {a:?} vs {b:?}"
            );
        }
    }
}
