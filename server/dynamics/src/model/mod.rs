//! The immutable robot model the dynamics kernels run on.
//!
//! Fixed joints are merged at build time, so the model holds one body per degree of freedom,
//! in depth-first order over the tree with the child joints of each link sorted by name, byte
//! by byte — Pinocchio's and KDL's order (urdfdom keeps joints in a name-sorted map). File
//! order is available as an explicit option ([`DofOrder::File`]). Every joint frame is turned so that the joint
//! axis is its local z axis; the kernels then never multiply by a general axis. Everything the
//! kernels read of a dof sits in one record ([`JointConstants`]), built once; the model is
//! immutable after [`Model::build`] and read through accessors.

pub mod axes;
mod build;
pub mod builtin;
pub mod description;
pub mod dh;
pub mod error;
pub mod info;
pub mod joint_parameters;
pub mod payload;
pub mod plan;
pub mod root_joint;
pub mod source;
pub mod urdf;
pub mod validate;

use glam::{DMat3, DVec3};

pub use axes::JointAxes;
pub use description::{Friction, Inertial, JointKind, Limits, RobotDescription, Transform};
pub use error::ModelError;
pub use root_joint::{BaseBody, RootJoint};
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
    /// `pinocchio` or `file`.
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
    /// The order of the degrees of freedom (URDF trees).
    pub dof_order: DofOrder,
    /// Whether an inertia that breaks the triangle inequality is refused or a warning.
    pub triangle_inequality: TriangleInequality,
    /// Add each joint's armature (reflected rotor inertia, from a DH table's `Jm` and `G`
    /// columns) to the mass matrix's diagonal and armature · q̈ to τ. Off by default: rigid
    /// bodies only, as Pinocchio's models are unless given an armature.
    pub armature: bool,
    /// Add each joint's friction (URDF `<dynamics damping friction>`, a DH table's `B` and
    /// `Tc` columns) to τ: `Friction::torque(q̇)`, unless a request switches it off. Off by
    /// default (a request can switch it on).
    pub friction: bool,
    /// How the root link is joined to the world: welded (default) or a free-flyer.
    pub root_joint: RootJoint,
}

/// How a degree of freedom moves its body along/about the local z axis.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Motion {
    /// A turn about z by q (rad).
    Revolute,
    /// A slide along z by q (m).
    Prismatic,
}

/// Descriptive data of a degree of freedom (not used by the kernels).
#[derive(Debug, Clone, PartialEq)]
pub struct JointInfo {
    /// The joint's name in its file.
    pub name: String,
    /// Revolute, continuous or prismatic.
    pub kind: JointKind,
    /// Position limits (rad or m), if the file gives usable ones.
    pub limits: Option<Limits>,
    /// The link the joint moves (the first link of the merged body).
    pub child_link: String,
}

/// An immutable, thread-shareable robot model: one record of constants per degree of freedom,
/// read by every kernel, and the joints' descriptions.
#[derive(Debug, Clone)]
pub struct Model {
    name: String,
    gravity: DVec3,
    /// One per dof, in dof order.
    joints: Vec<JointInfo>,
    /// One per joint body, in dof order: the only copy of what the kernels read.
    constants: Vec<JointConstants>,
    /// The floating base of a free-flyer model (`None`: the root is welded to the world).
    base: Option<BaseBody>,
    root_link: String,
    link_names: Vec<String>,
    /// Where each link (same order as `link_names`) is fixed: its body and pose there.
    link_frames: Vec<LinkFrame>,
    total_mass: f64,
    /// Whether τ includes joint friction unless a request says otherwise.
    friction_by_default: bool,
    /// Whether any joint carries an armature (kept: the kernels ask on every call).
    armature_given: bool,
    /// Whether the file gives any joint friction (kept, as above).
    friction_given: bool,
    /// What the kernels precompute of the constants.
    plan: plan::Plan,
    /// What the model was built from and how, for rebuilding it with a payload.
    source: std::sync::Arc<(RobotDescription, BuildOptions)>,
    /// Payloads attached since it was loaded (link, payload in the link frame).
    payloads: Vec<(String, Inertial)>,
    dof_order: DofOrder,
    warnings: Vec<String>,
}

/// Where a link is fixed in the model: to the body of dof `body` (`None`: to the fixed root),
/// at pose `body_from_link` in that body's frame (a joint's body frame has the joint axis as z,
/// so it can differ from the link's own frame).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LinkFrame {
    /// The dof whose body the link is part of; `None` for links fixed to the root.
    pub body: Option<usize>,
    /// The link's frame in the body's frame.
    pub body_from_link: Transform,
}

/// What the kernels read of one degree of freedom, built once from the description.
#[derive(Debug, Clone, PartialEq)]
pub struct JointConstants {
    /// The parent body's slot, shifted by one: 0 is the fixed world (root) body, `i + 1` is
    /// body `i`. Always smaller than the body's own slot `i + 1`.
    pub parent_slot: usize,
    /// How the joint moves its body along or about the local z axis.
    pub motion: Motion,
    /// `parent_from_joint_rotation` as a signed axis permutation where it is one.
    pub axes: JointAxes,
    /// Rotation of the joint frame at q = 0 in the parent body's frame.
    pub parent_from_joint_rotation: DMat3,
    /// Origin of the joint frame at q = 0 in the parent body's frame (m).
    pub parent_from_joint_translation: DVec3,
    /// The joint origin in the joint frame's own axes (rotationᵀ · translation).
    pub lever_in_joint_axes: DVec3,
    /// Revolute with its origin at the parent's origin (no lever arm at any q).
    pub at_parent_origin: bool,
    /// Mass of the body (kg).
    pub mass: f64,
    /// Centre of mass in the body frame (m).
    pub com: DVec3,
    /// mass · com, the body's first mass moment about its frame origin.
    pub mass_com: DVec3,
    /// Inertia about the centre of mass, body-frame axes (kg·m²).
    pub inertia_about_com: DMat3,
    /// Inertia about the body-frame origin (parallel-axis theorem), body-frame axes.
    pub inertia_about_origin: DMat3,
    /// Mass of the body and everything it carries (kg).
    pub subtree_mass: f64,
    /// Reflected rotor inertia on the joint (kg·m², kg): added to M's diagonal and, times q̈,
    /// to τ. 0 unless built with `BuildOptions::armature`.
    pub armature: f64,
    /// Joint friction as the file gives it; added to τ when the model is built with
    /// `BuildOptions::friction` or a request asks for it (see [`crate::loads::Loads`]).
    pub friction: Friction,
}

impl Model {
    /// The name it is served under.
    pub fn name(&self) -> &str {
        &self.name
    }

    /// The same model under another name.
    pub fn renamed(mut self, name: &str) -> Model {
        self.name = name.to_string();
        self
    }

    /// Degrees of freedom: entries of q̇, q̈ and τ (nv). A free-flyer's six come first.
    pub fn dof(&self) -> usize {
        self.base_dofs() + self.constants.len()
    }

    /// Entries of q (nq): [`Model::dof`], plus one for a free-flyer (its quaternion).
    pub fn nq(&self) -> usize {
        self.root_joint().configuration_len() + self.constants.len()
    }

    /// Values of one configuration's input to `op` in the wire layout: q (nq), then q̇, q̈ or
    /// τ (nv each) as the operation reads them.
    pub fn input_stride(&self, op: crate::operation::Operation) -> usize {
        op.input_stride(self.nq(), self.dof())
    }

    /// Joints that move a body (one dof each), the base excluded.
    pub fn joint_count(&self) -> usize {
        self.constants.len()
    }

    /// How the root link is joined to the world.
    pub fn root_joint(&self) -> RootJoint {
        if self.base.is_some() {
            RootJoint::FreeFlyer
        } else {
            RootJoint::Fixed
        }
    }

    /// The base's entries at the start of q̇, q̈ and τ: 6 for a free-flyer, else 0.
    #[inline(always)]
    pub fn base_dofs(&self) -> usize {
        self.root_joint().velocity_len()
    }

    /// The floating base body, where the root joint is a free-flyer.
    pub fn base(&self) -> Option<&BaseBody> {
        self.base.as_ref()
    }

    /// Whether any joint carries an armature (built with `BuildOptions::armature` from a
    /// table that gives one).
    pub fn has_armature(&self) -> bool {
        self.armature_given
    }

    /// A chain of at most eight joints: the constants of its mass-matrix kernel.
    #[cfg(target_arch = "x86_64")]
    pub(crate) fn chain_constants(
        &self,
    ) -> Option<&crate::simd::chain_mass_matrix_joints_in_lanes::ChainConstants> {
        self.plan.chain.as_ref()
    }

    /// A chain of any length: the constants of its mass-matrix kernel for blocks.
    #[cfg(target_arch = "x86_64")]
    pub(crate) fn block_chain_constants(
        &self,
    ) -> Option<&crate::simd::chain_mass_matrix_avx2_blocks::BlockChainConstants> {
        self.plan.block_chain.as_ref()
    }

    /// What the kernels precompute of the model: its sparsity pattern, chain constants.
    pub fn plan(&self) -> &plan::Plan {
        &self.plan
    }

    /// The same model with forward dynamics computed by `methods` instead of the plan's
    /// choice (to compare the two methods: both give q̈ to rounding).
    pub fn with_forward_methods(
        mut self,
        methods: crate::algorithm::forward::ForwardMethods,
    ) -> Model {
        self.plan.forward = methods;
        self
    }

    /// Whether τ includes joint friction unless a request says otherwise: built with
    /// `BuildOptions::friction` from a file that gives some.
    pub fn has_friction(&self) -> bool {
        self.friction_by_default && self.gives_friction()
    }

    /// Whether the file gives any joint friction (applied by default or on request).
    pub fn gives_friction(&self) -> bool {
        self.friction_given
    }

    /// Where each link of [`Model::link_names`] is fixed (same order).
    pub fn link_frames(&self) -> &[LinkFrame] {
        &self.link_frames
    }

    /// The index of a link in [`Model::link_names`].
    pub fn link_index(&self, name: &str) -> Option<usize> {
        self.link_names.iter().position(|l| l == name)
    }

    /// The payloads attached with [`Model::with_payload`]: (link, mass properties in the link
    /// frame).
    pub fn payloads(&self) -> &[(String, Inertial)] {
        &self.payloads
    }

    /// Gravitational acceleration in the world (root) frame, m/s².
    pub fn gravity(&self) -> DVec3 {
        self.gravity
    }

    /// The joints, in dof order.
    pub fn joints(&self) -> &[JointInfo] {
        &self.joints
    }

    /// A name for every dof, in order: a free-flyer's six (`base_vx`, `base_vy`, `base_vz`,
    /// `base_wx`, `base_wy`, `base_wz`: linear then angular, base frame), then the joints'.
    pub fn dof_names(&self) -> Vec<String> {
        const BASE: [&str; 6] = [
            "base_vx", "base_vy", "base_vz", "base_wx", "base_wy", "base_wz",
        ];
        BASE[..self.base_dofs()]
            .iter()
            .map(|s| s.to_string())
            .chain(self.joints.iter().map(|j| j.name.clone()))
            .collect()
    }

    /// Joint names in dof order.
    pub fn joint_names(&self) -> impl Iterator<Item = &str> {
        self.joints.iter().map(|j| j.name.as_str())
    }

    /// What the kernels read, one record per joint body, in dof order (the base excluded).
    pub fn constants(&self) -> &[JointConstants] {
        &self.constants
    }

    /// The root link's name (welded to the world, or the floating base).
    pub fn root_link(&self) -> &str {
        &self.root_link
    }

    /// Every link of the file, merged ones included.
    pub fn link_names(&self) -> &[String] {
        &self.link_names
    }

    /// Mass of all links, the root's included (kg).
    pub fn total_mass(&self) -> f64 {
        self.total_mass
    }

    /// Mass of the bodies that move (the root link excluded unless it floats), kg.
    pub fn moving_mass(&self) -> f64 {
        self.base.as_ref().map_or(0.0, |b| b.mass)
            + self.constants.iter().map(|c| c.mass).sum::<f64>()
    }

    /// The order of the degrees of freedom.
    pub fn dof_order(&self) -> DofOrder {
        self.dof_order
    }

    /// What the load checks found suspicious but computable.
    pub fn warnings(&self) -> &[String] {
        &self.warnings
    }
}
