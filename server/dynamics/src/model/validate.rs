//! Physical and structural checks of a described robot, before it is built: every number
//! finite, masses non-negative, inertia tensors symmetric positive semi-definite and obeying
//! the triangle inequality, unit-able joint axes, unique names. Errors name the link or joint.

use std::collections::HashSet;

use glam::DMat3;
use nalgebra::Matrix3;

use super::description::{JointKind, RobotDescription, Transform};
use super::ModelError;

/// Relative tolerance of the inertia checks (files round their tensors).
const INERTIA_TOLERANCE: f64 = 1e-9;

/// How inertia tensors that break the triangle inequality (Ixx + Iyy ≥ Izz, …, on the principal
/// moments) are treated. Published models sometimes carry such values for links whose other
/// moments never matter (PUMA 560's first link: Izz only).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum TriangleInequality {
    /// Refuse the model (default).
    #[default]
    Enforce,
    /// Load it and report a warning.
    Warn,
}

/// Checks `desc`; returns warnings for what is suspicious but computable.
pub fn validate(
    desc: &RobotDescription,
    triangle: TriangleInequality,
) -> Result<Vec<String>, ModelError> {
    let mut warnings = Vec::new();
    if !desc.gravity.is_finite() {
        return Err(invalid(format!(
            "gravity {:?} is not finite",
            desc.gravity.to_array()
        )));
    }
    let mut names = HashSet::new();
    for link in &desc.links {
        if !names.insert(link.name.as_str()) {
            return Err(invalid(format!("link '{}' is defined twice", link.name)));
        }
        let at = |what: String| invalid(format!("link '{}': {what}", link.name));
        let inertial = &link.inertial;
        if !inertial.mass.is_finite() || inertial.mass < 0.0 {
            return Err(at(format!(
                "mass {} kg is not a finite, non-negative number",
                inertial.mass
            )));
        }
        if !inertial.com.is_finite() {
            return Err(at(format!(
                "centre of mass {:?} m is not finite",
                inertial.com.to_array()
            )));
        }
        if let Some(problem) = inertia_problem(&inertial.inertia_about_com) {
            match problem {
                // The file itself declares its published, non-physical values: nothing to add.
                InertiaProblem::Triangle(_) if desc.declares_nonphysical_inertia => {}
                InertiaProblem::Triangle(text) if triangle == TriangleInequality::Warn => {
                    warnings.push(format!("link '{}': {text}", link.name));
                }
                InertiaProblem::Triangle(text) => {
                    return Err(at(format!(
                        "{text} (physically impossible; allow it explicitly with \
                         --allow-nonphysical-inertia)"
                    )))
                }
                InertiaProblem::Other(text) => return Err(at(text)),
            }
        }
    }
    let mut names = HashSet::new();
    for joint in &desc.joints {
        if !names.insert(joint.name.as_str()) {
            return Err(invalid(format!("joint '{}' is defined twice", joint.name)));
        }
        let at = |what: &str| invalid(format!("joint '{}': {what}", joint.name));
        if !finite_transform(&joint.parent_from_joint) {
            return Err(at("its origin (xyz/rpy) is not finite"));
        }
        if joint.kind != JointKind::Fixed {
            if !joint.axis.is_finite() {
                return Err(at("its axis is not finite"));
            }
            if joint.axis.length_squared() == 0.0 {
                return Err(at("its axis has zero length"));
            }
        }
        if let Some(limits) = joint.limits {
            if !limits.lower.is_finite() || !limits.upper.is_finite() {
                return Err(at("its limits are not finite"));
            }
        }
    }
    Ok(warnings)
}

enum InertiaProblem {
    Triangle(String),
    Other(String),
}

/// What is wrong with an inertia tensor about the centre of mass, if anything.
fn inertia_problem(inertia: &DMat3) -> Option<InertiaProblem> {
    let values = inertia.to_cols_array();
    if values.iter().any(|v| !v.is_finite()) {
        return Some(InertiaProblem::Other(format!(
            "inertia {values:?} kg·m² is not finite"
        )));
    }
    let scale = values.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    if scale == 0.0 {
        return None;
    }
    let tolerance = INERTIA_TOLERANCE * scale;
    let asymmetry = (*inertia - inertia.transpose())
        .to_cols_array()
        .iter()
        .fold(0.0f64, |m, v| m.max(v.abs()));
    if asymmetry > tolerance {
        return Some(InertiaProblem::Other(format!(
            "inertia {values:?} kg·m² is not symmetric"
        )));
    }
    let matrix = Matrix3::from_column_slice(&values);
    let mut moments: Vec<f64> = matrix.symmetric_eigenvalues().iter().copied().collect();
    moments.sort_by(f64::total_cmp);
    let diagonal = [inertia.x_axis.x, inertia.y_axis.y, inertia.z_axis.z];
    if moments[0] < -tolerance {
        return Some(InertiaProblem::Other(format!(
            "inertia (diagonal {diagonal:?} kg·m²) is not positive semi-definite: principal \
             moments {moments:?}"
        )));
    }
    if moments[0] + moments[1] < moments[2] - tolerance {
        return Some(InertiaProblem::Triangle(format!(
            "inertia (diagonal {diagonal:?} kg·m²) breaks the triangle inequality: principal \
             moments {:?}, {:?} + {:?} < {:?}",
            moments, moments[0], moments[1], moments[2]
        )));
    }
    None
}

fn finite_transform(t: &Transform) -> bool {
    t.matrix3.is_finite() && t.translation.is_finite()
}

fn invalid(text: String) -> ModelError {
    ModelError::Invalid(text)
}
