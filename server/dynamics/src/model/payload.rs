//! Payloads at run time: a tool or a grasped object fixed to a link, as mass properties in the
//! link's frame. A model with a payload is the same model rebuilt from its description with one
//! more body welded to the link (so every derived constant is exactly what loading it would
//! give); the payload's link is not listed among the model's links.

use super::description::{Friction, Inertial, JointDesc, JointKind, LinkDesc, Transform};
use super::{Model, ModelError};

impl Model {
    /// This model with `payload` fixed to `link` (mass kg; centre of mass m in the link frame;
    /// inertia about the centre of mass, kg·m², in the link's axes), replacing the payload that
    /// link had; `None` removes it. The payload is checked like a link's inertial (finite,
    /// non-negative mass, positive semi-definite inertia obeying the triangle inequality, as
    /// the model's options require).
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
