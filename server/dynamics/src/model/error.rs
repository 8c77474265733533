//! [`ModelError`]: why a model could not be loaded.

use std::path::PathBuf;

/// Why a model could not be loaded.
#[derive(Debug, thiserror::Error)]
pub enum ModelError {
    #[error(
        "unknown model '{name}' (built-in models: {known}; or give a .urdf, .toml or .json path)"
    )]
    Unknown { name: String, known: String },
    /// The reason is part of the message and not a chained source, so it is printed once.
    #[error("cannot read {path}: {reason}")]
    Io {
        path: PathBuf,
        reason: std::io::Error,
    },
    #[error("URDF: {0}")]
    Urdf(String),
    #[error("DH table: {0}")]
    Dh(String),
    #[error("joint '{joint}' has type '{kind}', which is not supported (fixed-base models with revolute, continuous, prismatic and fixed joints only)")]
    UnsupportedJoint { joint: String, kind: String },
    #[error("joint '{joint}' mimics '{leader}'; mimic joints are refused unless they are explicitly treated as independent joints (option mimic_as_independent / --mimic-independent)")]
    Mimic { joint: String, leader: String },
    #[error("invalid model: {0}")]
    Invalid(String),
}
