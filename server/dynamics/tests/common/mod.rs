//! Helpers shared by the engine's integration tests.
#![allow(dead_code)]

use std::path::PathBuf;

use serde_json::Value;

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
