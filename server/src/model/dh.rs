//! Denavit–Hartenberg tables (TOML or JSON) → `RobotDescription`.
//!
//! Modified (Craig) convention: T(j−1→j) = Rx(α_{j−1}) Tx(a_{j−1}) Rz(θ_j + offset) Tz(d_j), row j
//! holding a_{j−1}, α_{j−1}, d_j; link j's inertials are in frame j (at joint j).
//! Standard (distal) convention: T(j−1→j) = Rz(θ_j + offset) Tz(d_j) Tx(a_j) Rx(α_j); link j's
//! inertials are in frame j (at the distal end, on joint j+1's axis).
//! θ_j (revolute) or d_j (prismatic) adds the joint variable.

use glam::{DMat3, DVec3};
use serde::Deserialize;

use super::description::{
    Inertial, JointDesc, JointKind, Limits, LinkDesc, RobotDescription, Transform, DEFAULT_GRAVITY,
};
use super::ModelError;

/// The file format. Field aliases let the table of a published reference file be read as is.
#[derive(Debug, Clone, Deserialize)]
pub struct DhTable {
    #[serde(default, alias = "model")]
    pub name: Option<String>,
    /// "modified" (Craig, proximal) or "standard" (distal); only the first word is read.
    pub convention: String,
    #[serde(default, alias = "gravity_world")]
    pub gravity: Option<[f64; 3]>,
    /// Pose of the first DH frame in the world, a row-major 4×4 homogeneous matrix.
    #[serde(default)]
    pub base: Option<[[f64; 4]; 4]>,
    #[serde(alias = "links")]
    pub joints: Vec<DhJoint>,
}

#[derive(Debug, Clone, Deserialize)]
pub struct DhJoint {
    #[serde(default)]
    pub name: Option<String>,
    /// "R" (revolute) or "P" (prismatic).
    #[serde(default = "revolute", rename = "type")]
    pub kind: String,
    pub a: f64,
    pub alpha: f64,
    pub d: f64,
    #[serde(default)]
    pub offset: f64,
    #[serde(alias = "m")]
    pub mass: f64,
    #[serde(alias = "r")]
    pub com: [f64; 3],
    /// Inertia about the centre of mass, in the link frame.
    #[serde(alias = "I_com")]
    pub inertia: [[f64; 3]; 3],
    #[serde(default, alias = "qlim")]
    pub limits: Option<[f64; 2]>,
}

fn revolute() -> String {
    "R".into()
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum DhConvention {
    Modified,
    Standard,
}

impl DhTable {
    pub fn parse_toml(text: &str) -> Result<DhTable, ModelError> {
        toml::from_str(text).map_err(|e| ModelError::Dh(e.to_string()))
    }

    pub fn parse_json(text: &str) -> Result<DhTable, ModelError> {
        serde_json::from_str(text).map_err(|e| ModelError::Dh(e.to_string()))
    }

    pub fn convention(&self) -> Result<DhConvention, ModelError> {
        let first = self
            .convention
            .split(|c: char| !c.is_alphanumeric())
            .next()
            .unwrap_or("")
            .to_ascii_lowercase();
        match first.as_str() {
            "modified" | "craig" | "mdh" | "proximal" => Ok(DhConvention::Modified),
            "standard" | "distal" | "classic" | "sdh" => Ok(DhConvention::Standard),
            _ => Err(ModelError::Dh(format!(
                "convention '{}' is neither 'modified' nor 'standard'",
                self.convention
            ))),
        }
    }

    pub fn to_description(&self, fallback_name: &str) -> Result<RobotDescription, ModelError> {
        let convention = self.convention()?;
        if self.joints.is_empty() {
            return Err(ModelError::Dh("the table has no joints".into()));
        }
        let base = self
            .base
            .map(|rows| Transform::from_homogeneous_rows(&rows))
            .unwrap_or(Transform::IDENTITY);
        let mut links = vec![LinkDesc {
            name: "base".into(),
            inertial: Inertial::ZERO,
        }];
        let mut joints = Vec::with_capacity(self.joints.len());
        // Distal transform of the previous link (standard convention): its joint frame → its DH frame.
        let mut previous_distal = base;
        for (j, row) in self.joints.iter().enumerate() {
            let number = j + 1;
            let kind = match row.kind.to_ascii_uppercase().as_str() {
                "R" | "REVOLUTE" => JointKind::Revolute,
                "P" | "PRISMATIC" => JointKind::Prismatic,
                other => {
                    return Err(ModelError::Dh(format!(
                        "joint {number}: type '{other}' is neither R nor P"
                    )))
                }
            };
            let values = [row.a, row.alpha, row.d, row.offset, row.mass];
            if values.iter().any(|v| !v.is_finite()) || row.mass < 0.0 {
                return Err(ModelError::Dh(format!(
                    "joint {number}: a, alpha, d, offset and mass must be finite (mass ≥ 0)"
                )));
            }
            let rz_offset = Transform::from_rotation(DMat3::from_rotation_z(row.offset));
            let tz_d = Transform::from_translation(DVec3::new(0.0, 0.0, row.d));
            let (parent_from_joint, link_from_dh_frame) = match convention {
                DhConvention::Modified => {
                    let proximal = Transform::from_rotation(DMat3::from_rotation_x(row.alpha))
                        .then(&Transform::from_translation(DVec3::new(row.a, 0.0, 0.0)))
                        .then(&rz_offset)
                        .then(&tz_d);
                    let parent = if j == 0 { base } else { Transform::IDENTITY };
                    (parent.then(&proximal), Transform::IDENTITY)
                }
                DhConvention::Standard => {
                    let distal = tz_d
                        .then(&Transform::from_translation(DVec3::new(row.a, 0.0, 0.0)))
                        .then(&Transform::from_rotation(DMat3::from_rotation_x(row.alpha)));
                    let placement = previous_distal.then(&rz_offset);
                    previous_distal = distal;
                    (placement, distal)
                }
            };
            let inertia = DMat3::from_cols_array_2d(&row.inertia).transpose();
            let inertial = Inertial {
                mass: row.mass,
                com: DVec3::from_array(row.com),
                inertia_about_com: inertia,
            }
            .transformed(&link_from_dh_frame);
            let name = row.name.clone().unwrap_or_else(|| format!("joint{number}"));
            links.push(LinkDesc {
                name: format!("link{number}"),
                inertial,
            });
            joints.push(JointDesc {
                name,
                kind,
                parent_link: j,
                child_link: number,
                parent_from_joint,
                axis: DVec3::Z,
                limits: row.limits.filter(|l| l[0] < l[1]).map(|l| Limits {
                    lower: l[0],
                    upper: l[1],
                }),
            });
        }
        Ok(RobotDescription {
            name: self
                .name
                .clone()
                .unwrap_or_else(|| fallback_name.to_string()),
            links,
            joints,
            gravity: self
                .gravity
                .map(DVec3::from_array)
                .unwrap_or(DEFAULT_GRAVITY),
        })
    }
}
