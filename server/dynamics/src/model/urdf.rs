//! URDF → `RobotDescription`, through the `urdf-rs` crate.

use std::collections::HashMap;

use glam::{DMat3, DVec3};

use super::description::{
    Friction, Inertial, JointDesc, JointKind, Limits, LinkDesc, RobotDescription, DEFAULT_GRAVITY,
};
use super::ModelError;

/// Options for reading a URDF.
#[derive(Debug, Clone, Copy, Default)]
pub struct UrdfOptions {
    /// Treat `<mimic>` joints as ordinary independent degrees of freedom instead of refusing them.
    pub mimic_as_independent: bool,
}

/// Reads a URDF document into a description (errors say where).
pub fn parse_urdf(text: &str, options: UrdfOptions) -> Result<RobotDescription, ModelError> {
    // urdf-rs reads the children of whatever the root element is: `<notarobot>` would load as
    // a robot (or as one without links).
    if let Ok(document) = roxmltree::Document::parse(text) {
        let root = document.root_element();
        let tag = root.tag_name().name();
        if tag != "robot" {
            return Err(ModelError::Urdf(format!(
                "line {}: the root element is <{tag}>, not <robot>: not a URDF document",
                document.text_pos_at(root.range().start).row
            )));
        }
    }
    let robot = urdf_rs::read_from_string(text).map_err(|e| locate_error(text, e))?;
    from_urdf_robot(&robot, options)
}

/// Says where a URDF that urdf-rs refused is wrong: an XML syntax error with its line and
/// column (roxmltree reports them), otherwise the first `<link>` or `<joint>` element that
/// urdf-rs refuses on its own, with its line and name.
fn locate_error(text: &str, error: urdf_rs::UrdfError) -> ModelError {
    let document = match roxmltree::Document::parse(text) {
        Ok(document) => document,
        Err(xml) => return ModelError::Urdf(format!("XML syntax: {xml}")),
    };
    for element in document
        .root_element()
        .children()
        .filter(|n| n.is_element())
    {
        let tag = element.tag_name().name();
        if tag != "link" && tag != "joint" {
            continue;
        }
        let alone = format!("<robot name=\"x\">{}</robot>", &text[element.range()]);
        if let Err(e) = urdf_rs::read_from_string(&alone) {
            let position = document.text_pos_at(element.range().start);
            let name = element.attribute("name").unwrap_or("?");
            return ModelError::Urdf(format!(
                "line {}: <{tag} name=\"{name}\">: {}",
                position.row,
                plain(&e)
            ));
        }
    }
    ModelError::Urdf(plain(&error))
}

/// urdf-rs's message without its internal prefix.
fn plain(error: &urdf_rs::UrdfError) -> String {
    let text = error.to_string();
    text.strip_prefix("custom: ").unwrap_or(&text).to_string()
}

/// A URDF already parsed by urdf-rs, as a description.
pub fn from_urdf_robot(
    robot: &urdf_rs::Robot,
    options: UrdfOptions,
) -> Result<RobotDescription, ModelError> {
    let mut index_of_link = HashMap::new();
    let mut links = Vec::with_capacity(robot.links.len());
    for (i, link) in robot.links.iter().enumerate() {
        if index_of_link.insert(link.name.as_str(), i).is_some() {
            return Err(ModelError::Urdf(format!(
                "link '{}' is defined twice",
                link.name
            )));
        }
        links.push(LinkDesc {
            name: link.name.clone(),
            inertial: inertial_of(&link.inertial),
        });
    }
    let link_index = |name: &str, joint: &str| {
        index_of_link.get(name).copied().ok_or_else(|| {
            ModelError::Urdf(format!(
                "joint '{joint}' names link '{name}', which does not exist"
            ))
        })
    };

    let mut joints = Vec::with_capacity(robot.joints.len());
    for joint in &robot.joints {
        let kind = match joint.joint_type {
            urdf_rs::JointType::Revolute => JointKind::Revolute,
            urdf_rs::JointType::Continuous => JointKind::Continuous,
            urdf_rs::JointType::Prismatic => JointKind::Prismatic,
            urdf_rs::JointType::Fixed => JointKind::Fixed,
            ref other => {
                return Err(ModelError::UnsupportedJoint {
                    joint: joint.name.clone(),
                    kind: format!("{other:?}").to_lowercase(),
                })
            }
        };
        if let Some(mimic) = &joint.mimic {
            if !options.mimic_as_independent && kind != JointKind::Fixed {
                return Err(ModelError::Mimic {
                    joint: joint.name.clone(),
                    leader: mimic.joint.clone(),
                });
            }
        }
        let limits = match kind {
            JointKind::Revolute | JointKind::Prismatic => {
                let (lower, upper) = (joint.limit.lower, joint.limit.upper);
                // 0..0 (or an inverted range) means no usable limit was given.
                (lower < upper).then_some(Limits { lower, upper })
            }
            _ => None,
        };
        // URDF's <dynamics damping friction>: viscous and symmetric Coulomb friction.
        let friction = match &joint.dynamics {
            Some(d) if kind != JointKind::Fixed => {
                if !(d.damping.is_finite()
                    && d.damping >= 0.0
                    && d.friction.is_finite()
                    && d.friction >= 0.0)
                {
                    return Err(ModelError::Invalid(format!(
                        "joint '{}': <dynamics damping=\"{}\" friction=\"{}\"> must be finite and non-negative",
                        joint.name, d.damping, d.friction
                    )));
                }
                Friction {
                    viscous: d.damping,
                    coulomb_positive: d.friction,
                    coulomb_negative: -d.friction,
                }
            }
            _ => Friction::default(),
        };
        joints.push(JointDesc {
            armature: 0.0,
            friction,
            name: joint.name.clone(),
            kind,
            parent_link: link_index(&joint.parent.link, &joint.name)?,
            child_link: link_index(&joint.child.link, &joint.name)?,
            parent_from_joint: super::description::from_xyz_rpy(
                joint.origin.xyz.0,
                joint.origin.rpy.0,
            ),
            axis: DVec3::from_array(joint.axis.xyz.0),
            limits,
        });
    }
    Ok(RobotDescription {
        name: robot.name.clone(),
        links,
        joints,
        gravity: DEFAULT_GRAVITY,
        declares_nonphysical_inertia: false,
    })
}

/// A URDF `<inertial>` in its link's frame: the tensor is given in the axes of the inertial
/// origin (rotated by its rpy), so it is turned into link axes here: I_link = R I Rᵀ.
fn inertial_of(inertial: &urdf_rs::Inertial) -> Inertial {
    let i = &inertial.inertia;
    let tensor = DMat3::from_cols(
        DVec3::new(i.ixx, i.ixy, i.ixz),
        DVec3::new(i.ixy, i.iyy, i.iyz),
        DVec3::new(i.ixz, i.iyz, i.izz),
    );
    let link_from_inertial =
        super::description::from_xyz_rpy(inertial.origin.xyz.0, inertial.origin.rpy.0);
    Inertial {
        mass: inertial.mass.value,
        com: DVec3::ZERO,
        inertia_about_com: tensor,
    }
    .transformed(&link_from_inertial)
}
