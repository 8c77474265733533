//! The catalog: which models a server holds, as JSON on the catalog service.

use serde::{Deserialize, Serialize};

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CatalogJoint {
    pub name: String,
    #[serde(rename = "type")]
    pub kind: String,
    pub lower: Option<f64>,
    pub upper: Option<f64>,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CatalogModel {
    pub name: String,
    /// The iceoryx2 service that answers this model's requests.
    pub service: String,
    pub dof: usize,
    pub gravity: [f64; 3],
    pub total_mass: f64,
    pub joints: Vec<CatalogJoint>,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Catalog {
    pub protocol_version: u32,
    /// "spin" or "wait": in wait mode a client signals the wake event after each request.
    pub mode: String,
    /// Most configurations accepted in one request.
    pub max_batch: usize,
    pub workers: usize,
    pub models: Vec<CatalogModel>,
}
