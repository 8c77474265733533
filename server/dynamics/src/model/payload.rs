//! Payloads at run time: a tool or a grasped object fixed to a link, as mass properties in the
//! link's frame. A model with a payload is the same model rebuilt from its description with one
//! more body welded to the link (so every derived constant is exactly what loading it would
//! give); the payload's link is not listed among the model's links.
//!
//! A payload is checked for plausibility first ([`Model::check_payload`]): a payload that no
//! gripper carries (1e300 kg, a centre of mass a kilometre away) would otherwise be accepted
//! and make the model's results overflow.

use glam::DMat3;
use nalgebra::Matrix3;

use super::description::{Friction, Inertial, JointDesc, JointKind, LinkDesc, Transform};
use super::{Model, ModelError};

/// The heaviest payload any model accepts (kg).
pub const MAX_PAYLOAD_MASS: f64 = 1e4;
/// A payload weighs at most this many times the model as loaded ([`Model::payload_mass_bound`]).
pub const MAX_PAYLOAD_MASS_RATIO: f64 = 100.0;
/// How far a payload's centre of mass may be from its link's origin (m).
pub const MAX_PAYLOAD_REACH: f64 = 10.0;
/// Relative tolerance (of the largest inertia value) of the payload's inertia checks: values
/// typed with a few digits may break symmetry or the triangle inequality by a rounding.
pub const PAYLOAD_INERTIA_TOLERANCE: f64 = 1e-6;

/// Why a payload was refused ([`Model::check_payload`]); the message names the bound.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
pub enum PayloadError {
    /// A value is NaN or infinite.
    #[error("its {what} is not finite")]
    NotFinite {
        /// `mass`, `centre of mass` or `inertia`.
        what: &'static str,
    },
    /// The mass is zero or negative (a payload of no mass is removed instead).
    #[error("mass {mass:?} kg is not positive (remove the payload instead of giving it no mass)")]
    MassNotPositive {
        /// The mass given (kg).
        mass: f64,
    },
    /// The mass is above [`Model::payload_mass_bound`].
    #[error(
        "mass {mass:?} kg is above the bound of {bound:.3} kg ({MAX_PAYLOAD_MASS_RATIO} × the \
         model's mass as loaded, {model_mass:.3} kg, and at most {MAX_PAYLOAD_MASS} kg)"
    )]
    MassAboveBound {
        /// The mass given (kg).
        mass: f64,
        /// The bound (kg).
        bound: f64,
        /// The model's mass as loaded (kg).
        model_mass: f64,
    },
    /// The centre of mass is farther than [`MAX_PAYLOAD_REACH`] from the link's origin.
    #[error(
        "centre of mass {distance:?} m from the link's origin, beyond the bound of \
         {MAX_PAYLOAD_REACH} m"
    )]
    ComTooFar {
        /// Its distance from the link's origin (m).
        distance: f64,
    },
    /// The inertia tensor is not symmetric.
    #[error(
        "inertia is not symmetric (tolerance {PAYLOAD_INERTIA_TOLERANCE:e} of its largest value)"
    )]
    InertiaNotSymmetric,
    /// A principal moment is negative.
    #[error("inertia is not positive semi-definite: principal moments {moments:?} kg·m²")]
    InertiaNotPositive {
        /// The principal moments, smallest first (kg·m²).
        moments: [f64; 3],
    },
    /// The principal moments break the triangle inequality (the two smaller do not add up to
    /// the largest): no body has that inertia.
    #[error(
        "inertia breaks the triangle inequality: principal moments {:?} kg·m², {} + {} < {} \
         (tolerance {PAYLOAD_INERTIA_TOLERANCE:e} of its largest value)",
        moments, moments[0], moments[1], moments[2]
    )]
    InertiaTriangle {
        /// The principal moments, smallest first (kg·m²).
        moments: [f64; 3],
    },
}

impl Model {
    /// The model's mass as loaded: every link's, without payloads (kg).
    pub fn loaded_mass(&self) -> f64 {
        self.source.0.links.iter().map(|l| l.inertial.mass).sum()
    }

    /// The heaviest payload this model accepts: [`MAX_PAYLOAD_MASS_RATIO`] times its mass as
    /// loaded, and at most [`MAX_PAYLOAD_MASS`] (kg).
    pub fn payload_mass_bound(&self) -> f64 {
        (MAX_PAYLOAD_MASS_RATIO * self.loaded_mass()).min(MAX_PAYLOAD_MASS)
    }

    /// Whether `payload` is plausible for this model: every value finite; mass positive and at
    /// most [`Model::payload_mass_bound`]; centre of mass within [`MAX_PAYLOAD_REACH`] of the
    /// link's origin; inertia symmetric, positive semi-definite and obeying the triangle
    /// inequality on its principal moments (within [`PAYLOAD_INERTIA_TOLERANCE`]) — whatever the
    /// model was loaded with (`--allow-nonphysical-inertia` is for model files only).
    pub fn check_payload(&self, payload: &Inertial) -> Result<(), PayloadError> {
        let Inertial {
            mass,
            com,
            inertia_about_com: inertia,
        } = *payload;
        if !mass.is_finite() {
            return Err(PayloadError::NotFinite { what: "mass" });
        }
        if !com.is_finite() {
            return Err(PayloadError::NotFinite {
                what: "centre of mass",
            });
        }
        if !inertia.is_finite() {
            return Err(PayloadError::NotFinite { what: "inertia" });
        }
        if mass <= 0.0 {
            return Err(PayloadError::MassNotPositive { mass });
        }
        let bound = self.payload_mass_bound();
        if mass > bound {
            return Err(PayloadError::MassAboveBound {
                mass,
                bound,
                model_mass: self.loaded_mass(),
            });
        }
        let distance = com.length();
        if distance > MAX_PAYLOAD_REACH {
            return Err(PayloadError::ComTooFar { distance });
        }
        check_inertia(&inertia)
    }

    /// This model with `payload` fixed to `link` (mass kg; centre of mass m in the link frame;
    /// inertia about the centre of mass, kg·m², in the link's axes), replacing the payload that
    /// link had; `None` removes it. The payload must pass [`Model::check_payload`].
    pub fn with_payload(&self, link: &str, payload: Option<Inertial>) -> Result<Model, ModelError> {
        if self.link_index(link).is_none() {
            return Err(ModelError::Invalid(format!(
                "model '{}' has no link '{link}'",
                self.name
            )));
        }
        let mut payloads: Vec<(String, Inertial)> = self
            .payloads
            .iter()
            .filter(|(l, _)| l != link)
            .cloned()
            .collect();
        if let Some(payload) = payload {
            self.check_payload(&payload)
                .map_err(|e| ModelError::Invalid(format!("payload on '{link}': {e}")))?;
            payloads.push((link.to_string(), payload));
        }
        let (description, options) = &*self.source;
        let mut loaded = description.clone();
        let listed_links = loaded.links.len();
        for (link, payload) in &payloads {
            let parent_link = loaded
                .links
                .iter()
                .position(|l| &l.name == link)
                .expect("checked above");
            let name = format!("{link}#payload");
            loaded.links.push(LinkDesc {
                name: name.clone(),
                inertial: *payload,
            });
            loaded.joints.push(JointDesc {
                name,
                kind: JointKind::Fixed,
                parent_link,
                child_link: loaded.links.len() - 1,
                parent_from_joint: Transform::IDENTITY,
                axis: glam::DVec3::Z,
                limits: None,
                armature: 0.0,
                friction: Friction::default(),
            });
        }
        let mut model = Model::build_with(&loaded, *options).map_err(|e| match e {
            ModelError::Invalid(reason) => {
                ModelError::Invalid(format!("payload on '{link}': {reason}"))
            }
            other => other,
        })?;
        model.link_names.truncate(listed_links);
        model.link_frames.truncate(listed_links);
        model.name = self.name.clone();
        model.source = self.source.clone();
        model.payloads = payloads;
        Ok(model)
    }
}

/// The inertia checks of [`Model::check_payload`] (the values are finite).
fn check_inertia(inertia: &DMat3) -> Result<(), PayloadError> {
    let values = inertia.to_cols_array();
    let scale = values.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    if scale == 0.0 {
        // A point mass.
        return Ok(());
    }
    let tolerance = PAYLOAD_INERTIA_TOLERANCE * scale;
    let asymmetry = (*inertia - inertia.transpose())
        .to_cols_array()
        .iter()
        .fold(0.0f64, |m, v| m.max(v.abs()));
    if asymmetry > tolerance {
        return Err(PayloadError::InertiaNotSymmetric);
    }
    let mut moments: Vec<f64> = Matrix3::from_column_slice(&values)
        .symmetric_eigenvalues()
        .iter()
        .copied()
        .collect();
    moments.sort_by(f64::total_cmp);
    let moments = [moments[0], moments[1], moments[2]];
    if moments[0] < -tolerance {
        return Err(PayloadError::InertiaNotPositive { moments });
    }
    if moments[0] + moments[1] < moments[2] - tolerance {
        return Err(PayloadError::InertiaTriangle { moments });
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::builtin::builtin;
    use crate::model::BuildOptions;
    use glam::DVec3;

    fn panda() -> Model {
        builtin("panda", BuildOptions::default()).unwrap().unwrap()
    }

    /// A solid box of `mass` kg, 0.1 × 0.1 × 0.2 m, centred 5 cm out along z.
    fn box_payload(mass: f64) -> Inertial {
        let (a, b, c) = (0.1f64, 0.1f64, 0.2f64);
        Inertial {
            mass,
            com: DVec3::new(0.0, 0.0, 0.05),
            inertia_about_com: DMat3::from_diagonal(DVec3::new(
                mass * (b * b + c * c) / 12.0,
                mass * (a * a + c * c) / 12.0,
                mass * (a * a + b * b) / 12.0,
            )),
        }
    }

    fn refused(model: &Model, payload: Inertial) -> PayloadError {
        let error = model.check_payload(&payload).unwrap_err();
        // `with_payload` refuses it too, with the same reason.
        let rebuilt = model.with_payload("panda_hand", Some(payload)).unwrap_err();
        assert!(
            rebuilt.to_string().contains(&error.to_string()),
            "{rebuilt} / {error}"
        );
        error
    }

    #[test]
    fn a_plausible_payload_is_accepted() {
        let model = panda();
        model.check_payload(&box_payload(2.0)).unwrap();
        // A point mass, and the heaviest allowed.
        let point = Inertial {
            mass: 1.0,
            com: DVec3::new(0.0, 0.0, 0.1),
            inertia_about_com: DMat3::ZERO,
        };
        model.check_payload(&point).unwrap();
        let heaviest = box_payload(model.payload_mass_bound());
        model.with_payload("panda_hand", Some(heaviest)).unwrap();
    }

    #[test]
    fn non_finite_values_are_refused() {
        let model = panda();
        let mut payload = box_payload(2.0);
        payload.mass = f64::NAN;
        assert_eq!(
            refused(&model, payload),
            PayloadError::NotFinite { what: "mass" }
        );
        let mut payload = box_payload(2.0);
        payload.com.y = f64::INFINITY;
        assert_eq!(
            refused(&model, payload),
            PayloadError::NotFinite {
                what: "centre of mass"
            }
        );
        let mut payload = box_payload(2.0);
        payload.inertia_about_com.y_axis.x = f64::NAN;
        assert_eq!(
            refused(&model, payload),
            PayloadError::NotFinite { what: "inertia" }
        );
    }

    #[test]
    fn the_mass_is_positive_and_bounded() {
        let model = panda();
        assert!(matches!(
            refused(&model, box_payload(0.0)),
            PayloadError::MassNotPositive { .. }
        ));
        assert!(matches!(
            refused(&model, box_payload(-1.0)),
            PayloadError::MassNotPositive { .. }
        ));
        // 100 × the model's mass (below 1e4 kg for the Panda).
        let bound = model.payload_mass_bound();
        assert_eq!(bound, 100.0 * model.loaded_mass());
        assert!(bound < MAX_PAYLOAD_MASS);
        let error = refused(&model, box_payload(bound * 1.001));
        assert!(matches!(error, PayloadError::MassAboveBound { .. }));
        assert!(
            error.to_string().contains(&format!("{bound:.3} kg")),
            "{error}"
        );
        assert!(matches!(
            refused(&model, box_payload(1e300)),
            PayloadError::MassAboveBound { .. }
        ));
        // The bound is the model's as loaded, not with the payloads it has.
        let loaded = model
            .with_payload("panda_hand", Some(box_payload(bound / 2.0)))
            .unwrap();
        assert_eq!(loaded.payload_mass_bound(), bound);
    }

    #[test]
    fn the_mass_bound_is_at_most_ten_tonnes() {
        let mut model = panda();
        // The same model, 1000 times as heavy (the bound reads the description).
        let (mut description, options) = (*model.source).clone();
        for link in &mut description.links {
            link.inertial.mass *= 1000.0;
        }
        model.source = std::sync::Arc::new((description, options));
        assert_eq!(model.payload_mass_bound(), MAX_PAYLOAD_MASS);
        assert!(model.check_payload(&box_payload(9_999.0)).is_ok());
        let error = model.check_payload(&box_payload(10_001.0)).unwrap_err();
        assert!(matches!(error, PayloadError::MassAboveBound { bound, .. } if bound == 1e4));
    }

    #[test]
    fn the_centre_of_mass_is_near_the_link() {
        let model = panda();
        let mut payload = box_payload(2.0);
        payload.com = DVec3::new(6.0, 0.0, -8.0); // exactly 10 m
        model.check_payload(&payload).unwrap();
        payload.com = DVec3::new(6.0, 0.0, -8.01);
        let error = refused(&model, payload);
        assert!(matches!(error, PayloadError::ComTooFar { .. }));
        assert!(error.to_string().contains("10 m"), "{error}");
    }

    #[test]
    fn the_inertia_is_physical() {
        let model = panda();
        let with_inertia = |inertia: DMat3| Inertial {
            inertia_about_com: inertia,
            ..box_payload(2.0)
        };
        // Not symmetric (only an in-process caller can give one: the wire sends six values).
        let mut skew = box_payload(2.0).inertia_about_com;
        skew.y_axis.x = 0.001;
        assert_eq!(
            refused(&model, with_inertia(skew)),
            PayloadError::InertiaNotSymmetric
        );
        // A negative principal moment.
        let negative = DMat3::from_diagonal(DVec3::new(0.01, 0.01, -0.01));
        assert!(matches!(
            refused(&model, with_inertia(negative)),
            PayloadError::InertiaNotPositive { .. }
        ));
        // Positive diagonal, indefinite: products of inertia too large.
        let indefinite = DMat3::from_cols(
            DVec3::new(0.01, 0.02, 0.0),
            DVec3::new(0.02, 0.01, 0.0),
            DVec3::new(0.0, 0.0, 0.01),
        );
        assert!(matches!(
            refused(&model, with_inertia(indefinite)),
            PayloadError::InertiaNotPositive { .. }
        ));
        // Positive definite, but 0.01 + 0.01 < 0.03.
        let impossible = DMat3::from_diagonal(DVec3::new(0.01, 0.01, 0.03));
        let error = refused(&model, with_inertia(impossible));
        assert!(matches!(error, PayloadError::InertiaTriangle { .. }));
        assert!(error.to_string().contains("triangle"), "{error}");
        // A thin disc is the limit (Izz = Ixx + Iyy), accepted within the tolerance of a
        // rounding; a rotated one too.
        let disc = DMat3::from_diagonal(DVec3::new(0.0125, 0.0125, 0.025 * (1.0 + 1e-7)));
        model.check_payload(&with_inertia(disc)).unwrap();
        let turn = DMat3::from_rotation_x(0.3) * DMat3::from_rotation_z(1.1);
        model
            .check_payload(&with_inertia(turn * disc * turn.transpose()))
            .unwrap();
    }
}
