//! Helpers shared by the engine's integration tests.
#![allow(dead_code, unused_imports)]

use std::path::PathBuf;

use serde_json::Value;
use torqued_dynamics::model::source::{load_model, LoadOptions};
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
