//! A model's public description (what `torqued inspect --json` prints and what the server's
//! catalog sends to clients).

use serde::{Deserialize, Serialize};

use super::Model;

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
/// One dof of a [`ModelSummary`].
pub struct JointSummary {
    /// The joint's name.
    pub name: String,
    #[serde(rename = "type")]
    /// `revolute`, `continuous` or `prismatic`.
    pub kind: String,
    /// Position limits; absent for continuous joints or when the file gives none.
    pub lower: Option<f64>,
    /// Upper position limit (rad or m), if any.
    pub upper: Option<f64>,
    /// The link the joint moves.
    pub child_link: String,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
/// A model's public description (`torqued inspect --json`).
pub struct ModelSummary {
    /// The model's name.
    pub name: String,
    /// Degrees of freedom.
    pub dof: usize,
    /// Entries of q: `dof`, or one more with a free-flyer.
    #[serde(default)]
    pub nq: usize,
    /// `fixed` or `free-flyer`.
    #[serde(default)]
    pub root_joint: String,
    /// The root (fixed) link.
    pub root_link: String,
    /// Gravity in the world frame (m/s²).
    pub gravity: [f64; 3],
    /// Mass of all links (kg).
    pub total_mass: f64,
    /// Mass of the moving links (kg).
    pub moving_mass: f64,
    /// Links in the file.
    pub links: usize,
    /// "pinocchio" (sibling joints sorted by name) or "file": the order of `joints`, which is
    /// the order of every q, q̇, q̈ and τ vector.
    pub dof_order: String,
    /// The joints, in dof order.
    pub joints: Vec<JointSummary>,
    /// The names of the links (those merged into a body by fixed joints included), as
    /// payloads and wrenches name them.
    #[serde(default)]
    pub link_names: Vec<String>,
    /// What the load checks found suspicious but computable.
    #[serde(default)]
    pub warnings: Vec<String>,
}

impl ModelSummary {
    /// The summary of a model.
    pub fn of(model: &Model) -> ModelSummary {
        ModelSummary {
            name: model.name().to_string(),
            dof: model.dof(),
            nq: model.nq(),
            root_joint: model.root_joint().name().to_string(),
            root_link: model.root_link().to_string(),
            gravity: model.gravity().to_array(),
            total_mass: model.total_mass(),
            moving_mass: model.moving_mass(),
            links: model.link_names().len(),
            dof_order: model.dof_order().name().to_string(),
            warnings: model.warnings().to_vec(),
            link_names: model.link_names().to_vec(),
            joints: model
                .joints
                .iter()
                .map(|j| JointSummary {
                    name: j.name.clone(),
                    kind: j.kind.name().to_string(),
                    lower: j.limits.map(|l| l.lower),
                    upper: j.limits.map(|l| l.upper),
                    child_link: j.child_link.clone(),
                })
                .collect(),
        }
    }

    /// A human-readable table.
    pub fn to_text(&self) -> String {
        let mut out = format!(
            "model {}: {} dof, {} links (root '{}'), total mass {:.4} kg (moving {:.4} kg), gravity [{}, {}, {}]\n",
            self.name,
            self.dof,
            self.links,
            self.root_link,
            self.total_mass,
            self.moving_mass,
            self.gravity[0],
            self.gravity[1],
            self.gravity[2]
        );
        if self.root_joint == "free-flyer" {
            out.push_str(&format!(
                "root joint: free-flyer: q has nq = {} values, [x, y, z, qx, qy, qz, qw] of the base (position in the world, m; unit quaternion world_from_base, scalar last) then the joints; q̇, q̈, τ have nv = {}, the base's [linear, angular] (base frame) first\n",
                self.nq, self.dof
            ));
        }
        out.push_str(&format!(
            "dof order: {} (the order of every q, q̇, q̈ and τ vector); limits in rad (revolute) or m (prismatic)\n",
            self.dof_order
        ));
        out.push_str(&format!(
            "{:>3}  {:<24} {:<11} {:>10} {:>10}  {}\n",
            "#", "joint", "type", "lower", "upper", "moves link"
        ));
        for (i, j) in self.joints.iter().enumerate() {
            let limit = |v: Option<f64>| v.map(|v| format!("{v:.4}")).unwrap_or_else(|| "-".into());
            out.push_str(&format!(
                "{:>3}  {:<24} {:<11} {:>10} {:>10}  {}\n",
                i,
                j.name,
                j.kind,
                limit(j.lower),
                limit(j.upper),
                j.child_link
            ));
        }
        out.push_str(&format!("links: {}\n", self.link_names.join(", ")));
        for warning in &self.warnings {
            out.push_str(&format!("warning: {warning}\n"));
        }
        out
    }
}
