//! Denavit–Hartenberg tables (TOML or JSON) → `RobotDescription`, with roboticstoolbox's (Corke's)
//! semantics.
//!
//! Each row describes one joint. Its joint variable q is added to `offset`, and the sum replaces
//! θ for a revolute (`R`) row or d for a prismatic (`P`) row:
//!
//! - `R` row: θ = q + offset, d = the row's `d` (a fixed length); `theta` must be absent or 0.
//! - `P` row: d = q + offset, θ = the row's `theta` (a fixed angle); `d` must be absent or 0.
//!
//! Modified (Craig, proximal) convention: T(j−1→j) = Rx(α_{j−1}) Tx(a_{j−1}) Rz(θ_j) Tz(d_j), row j
//! holding a_{j−1}, α_{j−1}, θ_j, d_j; link j's inertials are in frame j (at joint j).
//! Standard (distal) convention: T(j−1→j) = Rz(θ_j) Tz(d_j) Tx(a_j) Rx(α_j); link j's inertials
//! are in frame j (at the distal end, on joint j+1's axis).
//!
//! The reader is strict: an unknown key, at the top of the table or in a row, is an error that
//! names it (and the row), so that a typo never silently falls back to a default.

use glam::{DMat3, DVec3};
use serde::Deserialize;
use serde_json::Value;

use super::description::{
    Friction, Inertial, JointDesc, JointKind, Limits, LinkDesc, RobotDescription, Transform,
    DEFAULT_GRAVITY,
};
use super::ModelError;

/// Descriptive keys of published tables (the reference files of roboticstoolbox exports carry
/// them beside the model). They are read and ignored; anything else unknown is an error.
pub const DESCRIPTIVE_KEYS: &[&str] = &[
    "source",
    "description",
    "generator",
    "columns",
    "link_fields",
    "gravity_note",
    "seed",
    "sampling",
    "samples",
    "cross_checks_max_abs",
    "cross_check_vs_pinocchio_max_abs",
];

/// The table. Aliases let a roboticstoolbox export be read as is.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DhTable {
    #[serde(default, alias = "model")]
    /// The model's name (default: the file's stem).
    pub name: Option<String>,
    /// "modified" (Craig, proximal) or "standard" (distal); only the first word is read.
    pub convention: String,
    /// Optional cross-check of `convention`: true for modified DH.
    #[serde(default)]
    pub mdh: Option<bool>,
    /// Optional cross-check: the number of rows.
    #[serde(default)]
    pub n: Option<usize>,
    /// Gravitational acceleration in the world frame, m/s² (default [0, 0, −9.81]).
    #[serde(default, alias = "gravity_world")]
    pub gravity: Option<[f64; 3]>,
    /// Pose of the first DH frame in the world, a row-major 4×4 homogeneous matrix (m).
    #[serde(default)]
    pub base: Option<[[f64; 4]; 4]>,
    /// The table's inertias are published values known to break the triangle inequality
    /// (Corke's PUMA 560, Stanford arm): load them with a warning instead of refusing them.
    #[serde(default)]
    pub allow_nonphysical_inertia: bool,
    #[serde(skip)]
    /// The rows, in joint order (`joints` or `links` in the file).
    pub joints: Vec<DhJoint>,
}

/// One row of the table. Lengths in m, angles in rad, mass in kg, inertia in kg·m².
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DhJoint {
    #[serde(default)]
    /// The joint's name (default `joint<N>`).
    pub name: Option<String>,
    /// "R" (revolute) or "P" (prismatic).
    #[serde(default = "revolute", rename = "type")]
    pub kind: String,
    /// Link length a (m): along x, from the previous axis (modified) or to the next (standard).
    pub a: f64,
    /// Link twist α (rad) about x.
    pub alpha: f64,
    /// Fixed length of a revolute row (must be absent or 0 on a prismatic row).
    #[serde(default)]
    pub d: Option<f64>,
    /// Fixed angle of a prismatic row (must be absent or 0 on a revolute row).
    #[serde(default)]
    pub theta: Option<f64>,
    /// Added to the joint variable: θ = q + offset (R), d = q + offset (P).
    #[serde(default)]
    pub offset: f64,
    #[serde(alias = "m")]
    /// Mass of the link (kg).
    pub mass: f64,
    /// Centre of mass in the link frame.
    #[serde(alias = "r")]
    pub com: [f64; 3],
    /// Inertia about the centre of mass, in the link frame's axes.
    #[serde(alias = "I_com")]
    pub inertia: [[f64; 3]; 3],
    #[serde(default, alias = "qlim")]
    /// Position limits [lower, upper] (rad or m).
    pub limits: Option<[f64; 2]>,
    /// Motor parameters (roboticstoolbox's `Jm` rotor inertia, `G` gear ratio, `B` viscous and
    /// `Tc` Coulomb friction, motor side). `Jm` and `G` give the joint's armature G²·Jm (used
    /// when the model is built with `BuildOptions::armature`, `--armature`); `B` and `Tc`
    /// give its friction referred to the joint, G²·B and |G|·Tc (see [`Friction`]).
    #[serde(default, rename = "Jm")]
    pub motor_inertia: Option<f64>,
    #[serde(default, rename = "G")]
    /// Gear ratio G (armature = G²·Jm).
    pub gear_ratio: Option<f64>,
    #[serde(default, rename = "B")]
    /// Viscous friction B (motor side).
    pub viscous_friction: Option<f64>,
    #[serde(default, rename = "Tc")]
    /// Coulomb friction Tc (+, −), motor side.
    pub coulomb_friction: Option<[f64; 2]>,
}

fn revolute() -> String {
    "R".into()
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
/// Which of the two DH conventions a table uses.
pub enum DhConvention {
    /// Craig's (proximal): T = Rx(α) Tx(a) Rz(θ) Tz(d).
    Modified,
    /// Distal: T = Rz(θ) Tz(d) Tx(a) Rx(α).
    Standard,
}

impl DhTable {
    /// Reads a TOML table (unknown keys are errors naming them and their row).
    pub fn parse_toml(text: &str) -> Result<DhTable, ModelError> {
        let value: Value = toml::from_str(text).map_err(|e| ModelError::Dh(e.to_string()))?;
        Self::from_value(value)
    }

    /// Reads a JSON table (unknown keys are errors naming them and their row).
    pub fn parse_json(text: &str) -> Result<DhTable, ModelError> {
        let value: Value = serde_json::from_str(text).map_err(|e| ModelError::Dh(e.to_string()))?;
        Self::from_value(value)
    }

    /// Reads a table from its parsed document; rows are read one by one so that an error names
    /// its row.
    fn from_value(value: Value) -> Result<DhTable, ModelError> {
        let Value::Object(mut top) = value else {
            return Err(ModelError::Dh("the table must be a map of keys".into()));
        };
        for key in DESCRIPTIVE_KEYS {
            top.remove(*key);
        }
        let rows = match (top.remove("joints"), top.remove("links")) {
            (Some(_), Some(_)) => {
                return Err(ModelError::Dh(
                    "give the rows as `joints` or as `links`, not both".into(),
                ))
            }
            (Some(rows), None) | (None, Some(rows)) => rows,
            (None, None) => return Err(ModelError::Dh("missing the rows (`joints`)".into())),
        };
        let Value::Array(rows) = rows else {
            return Err(ModelError::Dh("`joints` must be a list of rows".into()));
        };
        let mut table: DhTable = serde_json::from_value(Value::Object(top))
            .map_err(|e| ModelError::Dh(format!("{e}")))?;
        table.joints = rows
            .into_iter()
            .enumerate()
            .map(|(j, row)| {
                serde_json::from_value::<DhJoint>(row)
                    .map_err(|e| ModelError::Dh(format!("joint {}: {e}", j + 1)))
            })
            .collect::<Result<_, _>>()?;
        Ok(table)
    }

    /// The table's convention (checked against `mdh` when given).
    pub fn convention(&self) -> Result<DhConvention, ModelError> {
        let first = self
            .convention
            .split(|c: char| !c.is_alphanumeric())
            .next()
            .unwrap_or("")
            .to_ascii_lowercase();
        let convention = match first.as_str() {
            "modified" | "craig" | "mdh" | "proximal" => DhConvention::Modified,
            "standard" | "distal" | "classic" | "sdh" => DhConvention::Standard,
            _ => {
                return Err(ModelError::Dh(format!(
                    "convention '{}' is neither 'modified' nor 'standard'",
                    self.convention
                )))
            }
        };
        if let Some(mdh) = self.mdh {
            if mdh != (convention == DhConvention::Modified) {
                return Err(ModelError::Dh(format!(
                    "`mdh = {mdh}` contradicts convention '{}'",
                    self.convention
                )));
            }
        }
        Ok(convention)
    }

    /// The table as a described tree (`fallback_name` when it names no model).
    pub fn to_description(&self, fallback_name: &str) -> Result<RobotDescription, ModelError> {
        let convention = self.convention()?;
        if self.joints.is_empty() {
            return Err(ModelError::Dh("the table has no joints".into()));
        }
        if let Some(n) = self.n {
            if n != self.joints.len() {
                return Err(ModelError::Dh(format!(
                    "`n = {n}` but the table has {} rows",
                    self.joints.len()
                )));
            }
        }
        let base = self
            .base
            .map(|rows| super::description::from_homogeneous_rows(&rows))
            .unwrap_or(Transform::IDENTITY);
        let mut links = vec![LinkDesc {
            name: "base".into(),
            inertial: Inertial::ZERO,
        }];
        let mut joints = Vec::with_capacity(self.joints.len());
        // Distal part of the previous row (standard convention): its joint frame → its DH frame.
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
            let (fixed_angle, fixed_length) = fixed_parts(row, kind, number)?;
            // The joint's frame at q = 0: the fixed parts of θ and d, and the offset added to
            // the joint variable (a turn about z for R, a slide along z for P). Rz and Tz
            // commute, so the joint's own motion can follow them.
            let (turn, slide) = match kind {
                JointKind::Prismatic => (fixed_angle, fixed_length + row.offset),
                _ => (fixed_angle + row.offset, fixed_length),
            };
            let rz_tz = Transform::from_mat3(DMat3::from_rotation_z(turn))
                * Transform::from_translation(DVec3::new(0.0, 0.0, slide));
            let tx_rx = Transform::from_translation(DVec3::new(row.a, 0.0, 0.0))
                * Transform::from_mat3(DMat3::from_rotation_x(row.alpha));
            let (parent_from_joint, link_from_dh_frame) = match convention {
                DhConvention::Modified => {
                    let parent = if j == 0 { base } else { Transform::IDENTITY };
                    (parent * tx_rx * rz_tz, Transform::IDENTITY)
                }
                DhConvention::Standard => {
                    // Rz(θ) Tz(d) belong to the joint; Tx(a) Rx(α) carry to this row's DH
                    // frame, where its inertials are given.
                    let placement = previous_distal * rz_tz;
                    previous_distal = tx_rx;
                    (placement, tx_rx)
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
                armature: armature(row, number)?,
                friction: friction(row, number)?,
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
            declares_nonphysical_inertia: self.allow_nonphysical_inertia,
        })
    }
}

/// The fixed angle and length of a row: θ is the joint variable of an R row and d that of a
/// P row, so a non-zero value there is refused rather than guessed at.
fn fixed_parts(row: &DhJoint, kind: JointKind, number: usize) -> Result<(f64, f64), ModelError> {
    let (theta, d) = (row.theta.unwrap_or(0.0), row.d.unwrap_or(0.0));
    for (name, value) in [
        ("a", row.a),
        ("alpha", row.alpha),
        ("theta", theta),
        ("d", d),
        ("offset", row.offset),
    ] {
        if !value.is_finite() {
            return Err(ModelError::Dh(format!(
                "joint {number}: {name} is not a finite number"
            )));
        }
    }
    match kind {
        JointKind::Prismatic if d != 0.0 => Err(ModelError::Dh(format!(
            "joint {number}: a prismatic row's d is its joint variable (d = q + offset); \
             give a constant length as `offset`, not `d = {d}`"
        ))),
        JointKind::Revolute if theta != 0.0 => Err(ModelError::Dh(format!(
            "joint {number}: a revolute row's theta is its joint variable (θ = q + offset); \
             give a constant angle as `offset`, not `theta = {theta}`"
        ))),
        _ => Ok((theta, d)),
    }
}

/// A row's reflected rotor inertia G²·Jm (roboticstoolbox's motor columns); 0 without them.
fn armature(row: &DhJoint, number: usize) -> Result<f64, ModelError> {
    let value = match (row.motor_inertia, row.gear_ratio) {
        (Some(jm), Some(g)) => g * g * jm,
        (Some(jm), None) => jm,
        (None, _) => 0.0,
    };
    if value.is_finite() && value >= 0.0 {
        Ok(value)
    } else {
        Err(ModelError::Dh(format!(
            "joint {number}: armature G²·Jm = {value} must be a finite, non-negative inertia"
        )))
    }
}

/// A row's friction referred to the joint, as roboticstoolbox refers its motor-side columns:
/// viscous G²·B, Coulomb |G|·Tc (Tc = [forward, backward]); none without them.
fn friction(row: &DhJoint, number: usize) -> Result<Friction, ModelError> {
    let g = row.gear_ratio.unwrap_or(1.0).abs();
    let viscous = g * g * row.viscous_friction.unwrap_or(0.0);
    let [forward, backward] = row.coulomb_friction.unwrap_or([0.0, 0.0]);
    let friction = Friction {
        viscous,
        coulomb_positive: g * forward,
        coulomb_negative: g * backward,
    };
    let ok = [
        viscous,
        friction.coulomb_positive,
        friction.coulomb_negative,
    ]
    .iter()
    .all(|v| v.is_finite())
        && viscous >= 0.0
        && friction.coulomb_positive >= 0.0
        && friction.coulomb_negative <= 0.0;
    if ok {
        Ok(friction)
    } else {
        Err(ModelError::Dh(format!(
            "joint {number}: friction B = {:?}, Tc = {:?} must be finite, B ≥ 0, Tc = [≥ 0, ≤ 0]",
            row.viscous_friction, row.coulomb_friction
        )))
    }
}
