//! The catalog: which models a server holds, as JSON on the catalog service.

use serde::{Deserialize, Serialize};

/// One degree of freedom of a served model.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CatalogJoint {
    /// The joint's name in its model file.
    pub name: String,
    /// `revolute`, `continuous` or `prismatic`.
    #[serde(rename = "type")]
    pub kind: String,
    /// Lower position limit (rad, or m for prismatic joints), if the model gives one.
    pub lower: Option<f64>,
    /// Upper position limit (rad or m), if the model gives one.
    pub upper: Option<f64>,
}

/// One served model.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CatalogModel {
    /// The name requests use.
    pub name: String,
    /// The iceoryx2 service that answers this model's requests.
    pub service: String,
    /// Degrees of freedom: the length of every q, q̇, q̈ and τ vector.
    pub dof: usize,
    /// Gravitational acceleration in the world frame (m/s²).
    pub gravity: [f64; 3],
    /// Mass of all links (kg).
    pub total_mass: f64,
    /// The joints, in dof order.
    pub joints: Vec<CatalogJoint>,
}

/// What a server holds and how it runs.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Catalog {
    /// The server's protocol version.
    pub protocol_version: u32,
    /// "spin" or "wait": in wait mode a client signals the wake event after each request.
    pub mode: String,
    /// Most configurations accepted in one request.
    pub max_batch: usize,
    /// Threads that evaluate large batches, the service thread included.
    pub workers: usize,
    /// The served models.
    pub models: Vec<CatalogModel>,
}
