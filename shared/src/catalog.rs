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
    /// The iceoryx2 service a client asks to be served this model over a service of its own
    /// (see [`crate::attach`]).
    pub service: String,
    /// Degrees of freedom: the length of every q̇, q̈ and τ vector (nv), and of q where the
    /// base is fixed.
    pub dof: usize,
    /// The length of q: `dof`, or `dof + 1` with a free-flyer (its quaternion).
    pub nq: usize,
    /// `fixed` (the root link welded to the world) or `free-flyer` (a floating base whose 7
    /// configuration and 6 velocity values come first, in Pinocchio's layout).
    pub root_joint: String,
    /// Gravitational acceleration in the world frame (m/s²).
    pub gravity: [f64; 3],
    /// Mass of all links (kg).
    pub total_mass: f64,
    /// The joints, in dof order.
    pub joints: Vec<CatalogJoint>,
    /// The links, by the index wrenches and payloads name them with.
    pub links: Vec<String>,
    /// 0 as loaded, one more after each payload change for every client (`--shared-payloads`;
    /// every answer carries the version it was computed with, which a handle's own payload
    /// changes add to).
    pub version: u32,
    /// Payloads attached at run time for every client (`--shared-payloads`; a handle's own
    /// are not listed).
    pub payloads: Vec<CatalogPayload>,
    /// Whether the model file gives joint friction (which requests may switch on or off).
    pub friction_available: bool,
}

/// A payload attached to a link at run time.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CatalogPayload {
    /// The link it is fixed to.
    pub link: String,
    /// Mass (kg).
    pub mass: f64,
    /// Centre of mass in the link frame (m).
    pub com: [f64; 3],
    /// Inertia about the centre of mass in the link's axes (kg·m²): ixx, ixy, ixz, iyy, iyz,
    /// izz.
    pub inertia: [f64; 6],
}

impl CatalogModel {
    /// The model's vector lengths.
    pub fn shape(&self) -> crate::protocol::Shape {
        crate::protocol::Shape {
            nq: self.nq,
            nv: self.dof,
            free_flyer: self.root_joint == "free-flyer",
        }
    }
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
    /// Whether a payload change applies to every client (`torqued serve --shared-payloads`)
    /// rather than to the handle that made it only (the default).
    #[serde(default)]
    pub shared_payloads: bool,
    /// The served models.
    pub models: Vec<CatalogModel>,
}
