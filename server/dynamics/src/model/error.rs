//! [`ModelError`]: why a model could not be loaded.

use std::path::PathBuf;

/// Why a model could not be loaded.
#[derive(Debug, thiserror::Error)]
pub enum ModelError {
    /// Neither a built-in name nor a path.
    #[error(
        "unknown model '{name}' (built-in models: {known}; or give a .urdf, .toml or .json path)"
    )]
    Unknown {
        /// The name given.
        name: String,
        /// The built-in names, comma-separated.
        known: String,
    },
    /// The file cannot be read. The reason is part of the message and not a chained source,
    /// so it is printed once.
    #[error("cannot read {path}: {reason}")]
    Io {
        /// The file.
        path: PathBuf,
        /// Why.
        reason: std::io::Error,
    },
    /// The URDF is malformed (with its line and element where known).
    #[error("URDF: {0}")]
    Urdf(String),
    /// The DH table is malformed (with its row and key where known).
    #[error("DH table: {0}")]
    Dh(String),
    /// A floating or planar joint.
    #[error("joint '{joint}' has type '{kind}', which is not supported (fixed-base models with revolute, continuous, prismatic and fixed joints only)")]
    UnsupportedJoint {
        /// The joint's name.
        joint: String,
        /// Its type.
        kind: String,
    },
    /// A `<mimic>` joint, not allowed explicitly.
    #[error("joint '{joint}' mimics '{leader}'; mimic joints are refused unless they are explicitly treated as independent joints (--mimic-independent, config key mimic_independent)")]
    Mimic {
        /// The mimicking joint.
        joint: String,
        /// The joint it mimics.
        leader: String,
    },
    /// The model is structurally or physically impossible (naming the link or joint).
    #[error("invalid model: {0}")]
    Invalid(String),
}
