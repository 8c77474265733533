//! Helpers shared by the engine's integration tests.
#![allow(dead_code, unused_imports)]

use std::path::PathBuf;

use serde_json::Value;
use torqued_dynamics::model::source::{load_model, LoadOptions};
use torqued_dynamics::model::urdf::{parse_urdf, UrdfOptions};
use torqued_dynamics::model::{BuildOptions, TriangleInequality};
use torqued_dynamics::Model;

pub fn data_path(file: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("tests/data")
        .join(file)
}

pub fn load_json(file: &str) -> Value {
    let path = data_path(file);
    let text = std::fs::read_to_string(&path)
        .unwrap_or_else(|e| panic!("reference file {} is missing: {e}", path.display()));
    serde_json::from_str(&text).expect("reference file is valid JSON")
}

pub fn rows(value: &Value, key: &str) -> Vec<Vec<f64>> {
    value["samples"][key]
        .as_array()
        .unwrap_or_else(|| panic!("samples.{key} missing"))
        .iter()
        .map(|row| {
            row.as_array()
                .expect("row")
                .iter()
                .map(|x| x.as_f64().expect("number"))
                .collect()
        })
        .collect()
}

pub use torqued_tests::relative_error;

/// A built-in model, by name.
pub fn builtin(name: &str) -> Model {
    load_model(name, LoadOptions::default()).unwrap()
}

/// A model file of the test data.
pub fn load_file(file: &str, options: LoadOptions) -> Model {
    let path = data_path(file);
    load_model(path.to_str().unwrap(), options).unwrap_or_else(|e| panic!("{file}: {e}"))
}

/// Corke's published inertias of some links (PUMA 560, Stanford) break the triangle
/// inequality: they load only when that is allowed explicitly.
pub fn nonphysical_allowed() -> LoadOptions {
    LoadOptions {
        build: BuildOptions {
            triangle_inequality: TriangleInequality::Warn,
            ..BuildOptions::default()
        },
        ..LoadOptions::default()
    }
}

/// A chain of eight joints: prismatic and revolute, skewed axes and frames, a fixed joint.
pub fn skewed_chain() -> Model {
    let mut urdf = String::from(r#"<robot name="skewed"><link name="l0"/>"#);
    for i in 1..=9 {
        let kind = match i {
            3 | 6 => "prismatic",
            5 => "fixed",
            _ => "revolute",
        };
        let f = i as f64;
        urdf += &format!(
            r#"<link name="l{i}"><inertial><origin xyz="{:.3} {:.3} {:.3}" rpy="{:.2} 0.1 -0.2"/>
            <mass value="{:.2}"/><inertia ixx="0.02" ixy="0.001" ixz="-0.002" iyy="0.03"
            iyz="0.0005" izz="0.015"/></inertial></link>
            <joint name="j{i}" type="{kind}"><parent link="l{}"/><child link="l{i}"/>
            <origin xyz="{:.3} {:.3} 0.1" rpy="{:.2} {:.2} {:.2}"/><axis xyz="{:.2} {:.2} 0.8"/>
            <limit lower="-1" upper="1" effort="1" velocity="1"/></joint>"#,
            0.01 * f,
            -0.02 * f,
            0.05,
            0.3 * f,
            0.5 + 0.1 * f,
            i - 1,
            0.05 * f,
            -0.03,
            0.2 * f,
            -0.1 * f,
            0.7,
            0.3 - 0.1 * f,
            0.2,
        );
    }
    urdf += "</robot>";
    let description = parse_urdf(&urdf, UrdfOptions::default()).unwrap();
    let model = Model::build(&description).unwrap();
    assert_eq!(model.dof(), 8);
    model
}
