//! A side-file of per-joint motor parameters for a URDF (which has no armature and only
//! symmetric Coulomb friction): `<stem>.joints.toml` next to `<stem>.urdf`, read when the URDF
//! is loaded. One table per joint, every key optional:
//!
//! ```toml
//! [panda_joint1]
//! armature = 0.1          # reflected rotor inertia, kg·m² (kg for a prismatic joint)
//! viscous = 0.5           # N·m·s/rad (N·s/m)
//! coulomb = 0.2           # N·m (N), both directions; or coulomb_positive / coulomb_negative
//! ```
//!
//! A value given here replaces the URDF's (`<dynamics damping friction>`). Like the file's own,
//! the parameters count only when the model is built with armature or friction.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use serde::Deserialize;

use super::description::{JointKind, RobotDescription};
use super::ModelError;

/// One joint's table.
#[derive(Debug, Clone, Copy, Default, Deserialize)]
#[serde(deny_unknown_fields)]
struct JointParameters {
    armature: Option<f64>,
    viscous: Option<f64>,
    coulomb: Option<f64>,
    coulomb_positive: Option<f64>,
    coulomb_negative: Option<f64>,
}

/// The side-file of a URDF at `urdf`: `<stem>.joints.toml` in the same directory.
pub fn side_file_of(urdf: &Path) -> PathBuf {
    urdf.with_extension("joints.toml")
}

/// Applies a side-file's text to `description`.
pub fn apply_joint_parameters(
    text: &str,
    file: &Path,
    description: &mut RobotDescription,
) -> Result<(), ModelError> {
    let invalid = |reason: String| ModelError::Invalid(format!("{}: {reason}", file.display()));
    let tables: BTreeMap<String, JointParameters> =
        toml::from_str(text).map_err(|e| invalid(e.message().to_string()))?;
    for (name, parameters) in tables {
        let joint = description
            .joints
            .iter_mut()
            .find(|j| j.name == name)
            .ok_or_else(|| invalid(format!("no joint '{name}' in the model")))?;
        if joint.kind == JointKind::Fixed {
            return Err(invalid(format!("joint '{name}' is fixed: it has no motor")));
        }
        let checked =
            |key: &str, value: Option<f64>, sign: f64| -> Result<Option<f64>, ModelError> {
                match value {
                    Some(v) if !(v.is_finite() && v * sign >= 0.0) => Err(invalid(format!(
                        "joint '{name}': {key} = {v} must be finite and {}",
                        if sign > 0.0 {
                            "non-negative"
                        } else {
                            "non-positive"
                        }
                    ))),
                    other => Ok(other),
                }
            };
        if parameters.coulomb.is_some()
            && (parameters.coulomb_positive.is_some() || parameters.coulomb_negative.is_some())
        {
            return Err(invalid(format!(
                "joint '{name}': give coulomb, or coulomb_positive and coulomb_negative, not both"
            )));
        }
        if let Some(armature) = checked("armature", parameters.armature, 1.0)? {
            joint.armature = armature;
        }
        if let Some(viscous) = checked("viscous", parameters.viscous, 1.0)? {
            joint.friction.viscous = viscous;
        }
        if let Some(coulomb) = checked("coulomb", parameters.coulomb, 1.0)? {
            joint.friction.coulomb_positive = coulomb;
            joint.friction.coulomb_negative = -coulomb;
        }
        if let Some(c) = checked("coulomb_positive", parameters.coulomb_positive, 1.0)? {
            joint.friction.coulomb_positive = c;
        }
        if let Some(c) = checked("coulomb_negative", parameters.coulomb_negative, -1.0)? {
            joint.friction.coulomb_negative = c;
        }
    }
    Ok(())
}
