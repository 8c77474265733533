//! The immutable robot model the dynamics kernels run on.
//!
//! Fixed joints are merged at build time, so the model holds one body per degree of freedom,
//! in depth-first order over the tree with the child joints of each link sorted by name, byte
//! by byte — Pinocchio's and KDL's order (urdfdom keeps joints in a name-sorted map). File
//! order is available as an explicit option ([`DofOrder::File`]). Every joint frame is turned so that the joint
//! axis is its local z axis; the kernels then never multiply by a general axis. Per-dof
//! constants sit in flat arrays (`Vec<DMat3>`, `Vec<DVec3>`, `Vec<f64>`) that the scalar and the
//! lane-per-configuration kernels both read.

pub mod axes;
pub mod builtin;
pub mod description;
pub mod dh;
pub mod error;
pub mod info;
pub mod source;
pub mod urdf;
pub mod validate;

use glam::{DMat3, DQuat, DVec3};

pub use axes::JointAxes;
pub use description::{Inertial, JointKind, Limits, RobotDescription, Transform};
pub use error::ModelError;
pub use validate::TriangleInequality;

/// The order of the degrees of freedom, i.e. of every q, q̇, q̈ and τ vector.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum DofOrder {
    /// Depth-first over the tree, sibling joints sorted by name byte-wise (Pinocchio, KDL,
    /// ROS tools). The default.
    #[default]
    Pinocchio,
    /// Depth-first over the tree, sibling joints in the order the file declares them.
    File,
}

impl DofOrder {
    pub fn name(self) -> &'static str {
        match self {
            DofOrder::Pinocchio => "pinocchio",
            DofOrder::File => "file",
        }
    }
}

/// Choices made when a model is built from its description.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct BuildOptions {
    pub dof_order: DofOrder,
    pub triangle_inequality: TriangleInequality,
}

/// How a degree of freedom moves its body along/about the local z axis.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Motion {
    Revolute,
    Prismatic,
}

/// Descriptive data of a degree of freedom (not used by the kernels).
#[derive(Debug, Clone, PartialEq)]
pub struct JointInfo {
    pub name: String,
    pub kind: JointKind,
    pub limits: Option<Limits>,
    /// The link the joint moves (the first link of the merged body).
    pub child_link: String,
}

/// An immutable, thread-shareable robot model.
#[derive(Debug, Clone)]
pub struct Model {
    pub name: String,
    /// Degrees of freedom (= moving bodies).
    pub dof: usize,
    /// Parent slot of each body, shifted by one: 0 is the fixed world (root) body, `i + 1` is
    /// body `i`. Always smaller than the body's own slot `i + 1`.
    pub parent_slot: Vec<u32>,
    pub motion: Vec<Motion>,
    /// Rotation of the joint frame at q = 0 in the parent body's frame.
    pub parent_from_joint_rotation: Vec<DMat3>,
    /// Origin of the joint frame at q = 0 in the parent body's frame.
    pub parent_from_joint_translation: Vec<DVec3>,
    pub mass: Vec<f64>,
    /// Centre of mass in the body frame.
    pub com: Vec<DVec3>,
    /// mass · com, the body's first mass moment about its frame origin.
    pub mass_com: Vec<DVec3>,
    /// Inertia about the centre of mass, body-frame axes.
    pub inertia_about_com: Vec<DMat3>,
    /// Mass of the body and everything it carries.
    pub subtree_mass: Vec<f64>,
    /// Gravitational acceleration in the world (root) frame.
    pub gravity: DVec3,
    pub joints: Vec<JointInfo>,
    pub root_link: String,
    pub link_names: Vec<String>,
    /// Mass of all links, the root's included.
    pub total_mass: f64,
    /// The per-dof constants the lane kernels read, one record per dof (one array to walk
    /// instead of a dozen), with the derived ones they need.
    pub joint_constants: Vec<JointConstants>,
    /// The order of the degrees of freedom.
    pub dof_order: DofOrder,
    /// What the checks found suspicious but computable (e.g. a moving subtree without mass).
    pub warnings: Vec<String>,
}

/// What the lane kernels read of one degree of freedom: copies of `Model`'s per-dof fields and
/// constants derived from them.
#[derive(Debug, Clone, PartialEq)]
pub struct JointConstants {
    pub parent_slot: usize,
    pub motion: Motion,
    /// `parent_from_joint_rotation` as a signed axis permutation where it is one.
    pub axes: JointAxes,
    pub parent_from_joint_rotation: DMat3,
    /// The joint origin in the joint frame's own axes (rotationᵀ · translation).
    pub lever_in_joint_axes: DVec3,
    /// Revolute with its origin at the parent's origin (no lever arm at any q).
    pub at_parent_origin: bool,
    pub mass: f64,
    pub mass_com: DVec3,
    /// Inertia about the body-frame origin (parallel-axis theorem), body-frame axes.
    pub inertia_about_origin: DMat3,
    pub subtree_mass: f64,
}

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
            for v in [joint.axis.x, joint.axis.y, joint.axis.z] {
                if !v.is_finite() {
                    return Err(ModelError::Invalid(format!(
                        "joint '{}' has a non-finite axis",
                        joint.name
                    )));
                }
            }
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

        let mut model = Model {
            name: desc.name.clone(),
            dof: 0,
            parent_slot: Vec::new(),
            motion: Vec::new(),
            parent_from_joint_rotation: Vec::new(),
            parent_from_joint_translation: Vec::new(),
            mass: Vec::new(),
            com: Vec::new(),
            mass_com: Vec::new(),
            inertia_about_com: Vec::new(),
            subtree_mass: Vec::new(),
            gravity: desc.gravity,
            joints: Vec::new(),
            root_link: desc.links[root].name.clone(),
            link_names: desc.links.iter().map(|l| l.name.clone()).collect(),
            total_mass: desc.links.iter().map(|l| l.inertial.mass).sum(),
            joint_constants: Vec::new(),
            dof_order: options.dof_order,
            warnings: Vec::new(),
        };
        let mut body_inertial: Vec<Inertial> = Vec::new();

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
            let body_from_joint = body_from_parent_link.then(&joint.parent_from_joint);
            let (child_slot, body_from_child) = if joint.kind == JointKind::Fixed {
                (slot, body_from_joint)
            } else {
                let axis = joint.axis.normalize_or_zero();
                if axis == DVec3::ZERO {
                    return Err(ModelError::Invalid(format!(
                        "joint '{}' has a zero axis",
                        joint.name
                    )));
                }
                // Turn the joint frame so that the axis becomes local z.
                let joint_from_aligned = aligning_rotation(axis);
                let parent_from_aligned =
                    body_from_joint.then(&Transform::from_rotation(joint_from_aligned));
                let rotation = axes::snap_quarter_turns(parent_from_aligned.rotation);
                model.parent_from_joint_rotation.push(rotation);
                model
                    .parent_from_joint_translation
                    .push(parent_from_aligned.translation);
                model.parent_slot.push(slot as u32);
                model.motion.push(match joint.kind {
                    JointKind::Prismatic => Motion::Prismatic,
                    _ => Motion::Revolute,
                });
                model.joints.push(JointInfo {
                    name: joint.name.clone(),
                    kind: joint.kind,
                    limits: joint.limits,
                    child_link: desc.links[joint.child_link].name.clone(),
                });
                body_inertial.push(Inertial::ZERO);
                // The child link's frame seen from the aligned body frame.
                (
                    model.joints.len(),
                    Transform::from_rotation(joint_from_aligned.transpose()),
                )
            };
            if child_slot > 0 {
                let inertial = desc.links[joint.child_link]
                    .inertial
                    .transformed(&body_from_child);
                body_inertial[child_slot - 1] = body_inertial[child_slot - 1].combined(&inertial);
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

        model.dof = model.joints.len();
        for inertial in &body_inertial {
            model.mass.push(inertial.mass);
            model.com.push(inertial.com);
            model.mass_com.push(inertial.com * inertial.mass);
            model.inertia_about_com.push(inertial.inertia_about_com);
        }
        model.subtree_mass = model.mass.clone();
        for i in (0..model.dof).rev() {
            let p = model.parent_slot[i] as usize;
            if p > 0 {
                model.subtree_mass[p - 1] += model.subtree_mass[i];
            }
        }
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
        for i in (0..model.dof).rev() {
            let p = model.parent_slot[i] as usize;
            if p > 0 {
                subtree_inertia[p - 1] += subtree_inertia[i];
            }
        }
        for i in 0..model.dof {
            if model.subtree_mass[i] == 0.0 && subtree_inertia[i] == 0.0 {
                warnings.push(format!(
                    "joint '{}' moves nothing with mass or inertia: the mass matrix is singular",
                    model.joints[i].name
                ));
            }
        }
        model.warnings = warnings;
        model.joint_constants = (0..model.dof)
            .map(|i| {
                let rotation = model.parent_from_joint_rotation[i];
                let lever =
                    axes::lever_in_joint_axes(rotation, model.parent_from_joint_translation[i]);
                let (mass, com) = (model.mass[i], model.com[i]);
                // Parallel-axis theorem: I_o = I_c + m (|c|² 1 − c cᵀ).
                let shift = (DMat3::from_diagonal(DVec3::splat(com.length_squared()))
                    - DMat3::from_cols(com * com.x, com * com.y, com * com.z))
                    * mass;
                JointConstants {
                    parent_slot: model.parent_slot[i] as usize,
                    motion: model.motion[i],
                    axes: axes::joint_axes(rotation),
                    parent_from_joint_rotation: rotation,
                    lever_in_joint_axes: lever,
                    at_parent_origin: model.motion[i] == Motion::Revolute && lever == DVec3::ZERO,
                    mass,
                    mass_com: model.mass_com[i],
                    inertia_about_origin: model.inertia_about_com[i] + shift,
                    subtree_mass: model.subtree_mass[i],
                }
            })
            .collect();
        Ok(model)
    }

    pub fn joint_names(&self) -> impl Iterator<Item = &str> {
        self.joints.iter().map(|j| j.name.as_str())
    }

    /// Mass of the bodies that move (the root link excluded).
    pub fn moving_mass(&self) -> f64 {
        self.mass.iter().sum()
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
