//! Building a [`Model`] from a described tree: checks, dof order, fixed-joint merging, joint
//! frames turned so that every axis is local z, and the per-dof constants.

use glam::{DMat3, DQuat, DVec3};

use super::description::{Friction, Inertial, JointKind, RobotDescription, Transform};
use super::{
    axes, validate, BuildOptions, DofOrder, JointConstants, JointInfo, LinkFrame, Model,
    ModelError, Motion,
};

impl Model {
    /// Builds the model from a described tree with the default options (Pinocchio's dof order,
    /// physical inertias enforced).
    pub fn build(desc: &RobotDescription) -> Result<Model, ModelError> {
        Self::build_with(desc, BuildOptions::default())
    }

    /// Builds the model from a described tree: checks it, merges fixed joints, orders the
    /// degrees of freedom depth-first and precomputes the per-dof constants.
    pub fn build_with(desc: &RobotDescription, options: BuildOptions) -> Result<Model, ModelError> {
        let mut warnings = validate::validate(desc, options.triangle_inequality)?;
        let n_links = desc.links.len();
        if n_links == 0 {
            return Err(ModelError::Invalid("the robot has no links".into()));
        }
        let mut parent_joint_of_link: Vec<Option<usize>> = vec![None; n_links];
        let mut children: Vec<Vec<usize>> = vec![Vec::new(); n_links];
        for (j, joint) in desc.joints.iter().enumerate() {
            if joint.parent_link >= n_links || joint.child_link >= n_links {
                return Err(ModelError::Invalid(format!(
                    "joint '{}' refers to a link that does not exist",
                    joint.name
                )));
            }
            if let Some(other) = parent_joint_of_link[joint.child_link] {
                return Err(ModelError::Invalid(format!(
                    "link '{}' is the child of two joints ('{}' and '{}')",
                    desc.links[joint.child_link].name, desc.joints[other].name, joint.name
                )));
            }
            parent_joint_of_link[joint.child_link] = Some(j);
            children[joint.parent_link].push(j);
        }
        if options.dof_order == DofOrder::Pinocchio {
            for siblings in &mut children {
                siblings.sort_by(|&a, &b| {
                    desc.joints[a]
                        .name
                        .as_bytes()
                        .cmp(desc.joints[b].name.as_bytes())
                });
            }
        }
        let roots: Vec<usize> = (0..n_links)
            .filter(|&l| parent_joint_of_link[l].is_none())
            .collect();
        let root = match roots.as_slice() {
            [root] => *root,
            [] => return Err(ModelError::Invalid("the joints form a cycle".into())),
            many => {
                let names: Vec<&str> = many.iter().map(|&l| desc.links[l].name.as_str()).collect();
                return Err(ModelError::Invalid(format!(
                    "the robot has several root links: {}",
                    names.join(", ")
                )));
            }
        };

        // Per moving body, in dof order.
        let mut joints: Vec<JointInfo> = Vec::new();
        let mut placements: Vec<(usize, Motion, Transform)> = Vec::new();
        let mut armatures: Vec<f64> = Vec::new();
        let mut frictions: Vec<Friction> = Vec::new();
        let mut body_inertial: Vec<Inertial> = Vec::new();
        // The root link and the links fixed to it, in the root frame (a floating base's body).
        let mut root_inertial = desc.links[root].inertial;
        let mut link_frames = vec![
            LinkFrame {
                body: None,
                body_from_link: Transform::IDENTITY,
            };
            n_links
        ];

        // Depth-first walk over joints; each entry: (joint, parent body slot,
        // body_from_parent_link). Slots are handed out when a joint is popped, so bodies come
        // out in depth-first pre-order with children in the order of `children`.
        let mut stack: Vec<(usize, usize, Transform)> = children[root]
            .iter()
            .rev()
            .map(|&j| (j, 0, Transform::IDENTITY))
            .collect();
        let mut visited = 1usize;
        while let Some((j, slot, body_from_parent_link)) = stack.pop() {
            visited += 1;
            let joint = &desc.joints[j];
            let body_from_joint = body_from_parent_link * joint.parent_from_joint;
            let (child_slot, body_from_child) = if joint.kind == JointKind::Fixed {
                (slot, body_from_joint)
            } else {
                // Finite and of non-zero length (`validate` refused the others).
                let axis = joint.axis.normalize();
                // Turn the joint frame so that the axis becomes local z.
                let joint_from_aligned = aligning_rotation(axis);
                let parent_from_aligned =
                    body_from_joint * Transform::from_mat3(joint_from_aligned);
                let motion = match joint.kind {
                    JointKind::Prismatic => Motion::Prismatic,
                    _ => Motion::Revolute,
                };
                let rotation = axes::snap_quarter_turns(parent_from_aligned.matrix3);
                placements.push((
                    slot,
                    motion,
                    Transform::from_mat3_translation(rotation, parent_from_aligned.translation),
                ));
                armatures.push(if options.armature {
                    joint.armature
                } else {
                    0.0
                });
                frictions.push(joint.friction);
                joints.push(JointInfo {
                    name: joint.name.clone(),
                    kind: joint.kind,
                    limits: joint.limits,
                    child_link: desc.links[joint.child_link].name.clone(),
                });
                body_inertial.push(Inertial::ZERO);
                // The child link's frame seen from the aligned body frame.
                (
                    joints.len(),
                    Transform::from_mat3(joint_from_aligned.transpose()),
                )
            };
            link_frames[joint.child_link] = LinkFrame {
                body: child_slot.checked_sub(1),
                body_from_link: body_from_child,
            };
            let inertial = desc.links[joint.child_link]
                .inertial
                .transformed(&body_from_child);
            match child_slot.checked_sub(1) {
                Some(body) => body_inertial[body] = body_inertial[body].combined(&inertial),
                None => root_inertial = root_inertial.combined(&inertial),
            }
            stack.extend(
                children[joint.child_link]
                    .iter()
                    .rev()
                    .map(|&jc| (jc, child_slot, body_from_child)),
            );
        }
        if visited != n_links {
            return Err(ModelError::Invalid(
                "some links are not connected to the root".into(),
            ));
        }

        let dof = joints.len();
        if dof == 0 {
            let fixed = desc.joints.len();
            return Err(ModelError::Invalid(if fixed == 0 {
                format!(
                    "the robot has no joints (only the link '{}'): nothing moves, so there \
                     is nothing to compute; a model needs at least one revolute, continuous or \
                     prismatic joint",
                    desc.links[root].name
                )
            } else {
                format!(
                    "the robot has no moving joint (its {fixed} joint(s) are all fixed): \
                     nothing moves, so there is nothing to compute; a model needs at least one \
                     revolute, continuous or prismatic joint"
                )
            }));
        }
        // Mass and (a measure of) inertia carried by each body, its subtree included; parents
        // come before children, so one backward pass sums them.
        let mut subtree_mass: Vec<f64> = body_inertial.iter().map(|b| b.mass).collect();
        let mut subtree_inertia: Vec<f64> = body_inertial
            .iter()
            .map(|b| {
                b.inertia_about_com
                    .to_cols_array()
                    .iter()
                    .map(|v| v.abs())
                    .sum()
            })
            .collect();
        for i in (0..dof).rev() {
            let p = placements[i].0;
            if p > 0 {
                subtree_mass[p - 1] += subtree_mass[i];
                subtree_inertia[p - 1] += subtree_inertia[i];
            }
        }
        for i in 0..dof {
            if subtree_mass[i] == 0.0 && subtree_inertia[i] == 0.0 {
                warnings.push(format!(
                    "joint '{}' moves nothing with mass or inertia: the mass matrix is singular",
                    joints[i].name
                ));
            }
        }
        if options.armature && armatures.iter().all(|&a| a == 0.0) {
            warnings.push(
                "armature was asked for, but the model gives none (a DH table's Jm and G \
                 columns): rigid bodies only"
                    .to_string(),
            );
        }
        if options.friction && frictions.iter().all(|f| f.is_zero()) {
            warnings.push(
                "friction was asked for, but the model gives none (URDF <dynamics>, a DH \
                 table's B and Tc columns): no friction"
                    .to_string(),
            );
        }
        let constants: Vec<JointConstants> = (0..dof)
            .map(|i| {
                let (parent_slot, motion, placement) = placements[i];
                let rotation = placement.matrix3;
                let lever = axes::lever_in_joint_axes(rotation, placement.translation);
                let inertial = body_inertial[i];
                JointConstants {
                    parent_slot,
                    motion,
                    axes: axes::joint_axes(rotation),
                    parent_from_joint_rotation: rotation,
                    parent_from_joint_translation: placement.translation,
                    lever_in_joint_axes: lever,
                    at_parent_origin: motion == Motion::Revolute && lever == DVec3::ZERO,
                    mass: inertial.mass,
                    com: inertial.com,
                    mass_com: inertial.com * inertial.mass,
                    inertia_about_com: inertial.inertia_about_com,
                    inertia_about_origin: inertial.inertia_about_point(DVec3::ZERO),
                    subtree_mass: subtree_mass[i],
                    armature: armatures[i],
                    friction: frictions[i],
                }
            })
            .collect();
        let total_mass: f64 = desc.links.iter().map(|l| l.inertial.mass).sum();
        let base = match options.root_joint {
            super::RootJoint::Fixed => None,
            super::RootJoint::FreeFlyer => Some(super::BaseBody {
                mass: root_inertial.mass,
                mass_com: root_inertial.com * root_inertial.mass,
                inertia_about_origin: root_inertial.inertia_about_point(DVec3::ZERO),
                subtree_mass: total_mass,
            }),
        };
        let plan = super::plan::Plan::of(&constants, options.root_joint);
        Ok(Model {
            name: desc.name.clone(),
            gravity: desc.gravity,
            joints,
            constants,
            base,
            root_link: desc.links[root].name.clone(),
            link_names: desc.links.iter().map(|l| l.name.clone()).collect(),
            link_frames,
            total_mass,
            friction_by_default: options.friction,
            armature_given: armatures.iter().any(|&a| a != 0.0),
            friction_given: frictions.iter().any(|f| !f.is_zero()),
            plan,
            source: std::sync::Arc::new((desc.clone(), options)),
            payloads: Vec::new(),
            dof_order: options.dof_order,
            warnings,
        })
    }
}

/// A rotation taking the z axis onto `axis` (unit). Exact for the common ±x, ±y, ±z axes.
fn aligning_rotation(axis: DVec3) -> DMat3 {
    const EXACT: [(DVec3, [[f64; 3]; 3]); 6] = [
        (
            DVec3::Z,
            [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]],
        ),
        (
            DVec3::NEG_Z,
            [[1.0, 0.0, 0.0], [0.0, -1.0, 0.0], [0.0, 0.0, -1.0]],
        ),
        // columns: images of x, y, z
        (
            DVec3::X,
            [[0.0, 0.0, -1.0], [0.0, 1.0, 0.0], [1.0, 0.0, 0.0]],
        ),
        (
            DVec3::NEG_X,
            [[0.0, 0.0, 1.0], [0.0, 1.0, 0.0], [-1.0, 0.0, 0.0]],
        ),
        (
            DVec3::Y,
            [[1.0, 0.0, 0.0], [0.0, 0.0, -1.0], [0.0, 1.0, 0.0]],
        ),
        (
            DVec3::NEG_Y,
            [[1.0, 0.0, 0.0], [0.0, 0.0, 1.0], [0.0, -1.0, 0.0]],
        ),
    ];
    for (target, cols) in EXACT {
        if axis == target {
            return DMat3::from_cols_array_2d(&cols);
        }
    }
    DMat3::from_quat(DQuat::from_rotation_arc(DVec3::Z, axis))
}
