//! A robot as read from a file, before fixed joints are merged: links with their inertials and
//! joints with their placements. URDF and DH readers both produce this; `Model::build` consumes it.

use glam::{DAffine3, DMat3, DVec3};

/// A rigid transform `parent_from_child`: `x_parent = matrix3 · x_child + translation` (glam's
/// affine transform, restricted here to rotations and translations).
pub type Transform = DAffine3;

/// URDF `origin`: translation `xyz`, rotation from fixed-axis roll, pitch, yaw
/// (R = Rz(yaw) · Ry(pitch) · Rx(roll)).
pub fn from_xyz_rpy(xyz: [f64; 3], rpy: [f64; 3]) -> Transform {
    let rotation = DMat3::from_rotation_z(rpy[2])
        * DMat3::from_rotation_y(rpy[1])
        * DMat3::from_rotation_x(rpy[0]);
    Transform::from_mat3_translation(rotation, DVec3::from_array(xyz))
}

/// Reads a row-major 4×4 homogeneous matrix (the last row is ignored).
pub fn from_homogeneous_rows(rows: &[[f64; 4]; 4]) -> Transform {
    let rotation = DMat3::from_cols(
        DVec3::new(rows[0][0], rows[1][0], rows[2][0]),
        DVec3::new(rows[0][1], rows[1][1], rows[2][1]),
        DVec3::new(rows[0][2], rows[1][2], rows[2][2]),
    );
    Transform::from_mat3_translation(rotation, DVec3::new(rows[0][3], rows[1][3], rows[2][3]))
}

/// Mass properties of a body: the inertia tensor is about the centre of mass, in the axes of
/// the frame the centre of mass is expressed in.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Inertial {
    /// Mass (kg).
    pub mass: f64,
    /// Centre of mass (m), in the frame the inertial is expressed in.
    pub com: DVec3,
    /// Inertia about the centre of mass (kg·m²), in that frame's axes.
    pub inertia_about_com: DMat3,
}

impl Inertial {
    /// No mass, no inertia.
    pub const ZERO: Self = Self {
        mass: 0.0,
        com: DVec3::ZERO,
        inertia_about_com: DMat3::ZERO,
    };

    /// The same body expressed in another frame: `parent_from_self` maps this frame into it.
    /// The tensor turns with the axes (R I Rᵀ); the centre of mass moves with the frame.
    pub fn transformed(&self, parent_from_self: &Transform) -> Inertial {
        let r = parent_from_self.matrix3;
        Inertial {
            mass: self.mass,
            com: parent_from_self.transform_point3(self.com),
            inertia_about_com: r * self.inertia_about_com * r.transpose(),
        }
    }

    /// The inertia about `point` (same frame and axes) instead of the centre of mass.
    pub fn inertia_about_point(&self, point: DVec3) -> DMat3 {
        self.inertia_about_com + parallel_axis(self.mass, self.com - point)
    }

    /// Lumps two bodies expressed in the same frame into one (parallel-axis theorem).
    pub fn combined(&self, other: &Inertial) -> Inertial {
        let mass = self.mass + other.mass;
        // Massless parts may still carry rotational inertia (e.g. a motor rotor).
        let com = if mass > 0.0 {
            (self.com * self.mass + other.com * other.mass) / mass
        } else {
            DVec3::ZERO
        };
        let inertia_about_com = self.inertia_about_point(com) + other.inertia_about_point(com);
        Inertial {
            mass,
            com,
            inertia_about_com,
        }
    }
}

/// The parallel-axis term m ((d·d) 1 − d dᵀ): what a mass m at offset d adds to an inertia.
pub fn parallel_axis(mass: f64, d: DVec3) -> DMat3 {
    let outer = DMat3::from_cols(d * d.x, d * d.y, d * d.z);
    (DMat3::from_diagonal(DVec3::splat(d.length_squared())) - outer) * mass
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
/// A joint's type as a file gives it.
pub enum JointKind {
    /// Turns about its axis, within limits.
    Revolute,
    /// Revolute without position limits; one angle per dof.
    Continuous,
    /// Slides along its axis.
    Prismatic,
    /// Welds its child to its parent (merged at build time).
    Fixed,
}

impl JointKind {
    /// The URDF name of the type.
    pub fn name(self) -> &'static str {
        match self {
            JointKind::Revolute => "revolute",
            JointKind::Continuous => "continuous",
            JointKind::Prismatic => "prismatic",
            JointKind::Fixed => "fixed",
        }
    }
}

#[derive(Debug, Clone, Copy, PartialEq)]
/// Position limits of a joint (rad or m).
pub struct Limits {
    /// Lower limit.
    pub lower: f64,
    /// Upper limit.
    pub upper: f64,
}

#[derive(Debug, Clone)]
/// A link as a file describes it.
pub struct LinkDesc {
    /// The link's name.
    pub name: String,
    /// In the link's own frame.
    pub inertial: Inertial,
}

#[derive(Debug, Clone)]
/// A joint as a file describes it.
pub struct JointDesc {
    /// The joint's name.
    pub name: String,
    /// Its type.
    pub kind: JointKind,
    /// Index of the parent link in the description's links.
    pub parent_link: usize,
    /// Index of the child link.
    pub child_link: usize,
    /// Pose of the joint frame (at q = 0) in the parent link's frame.
    pub parent_from_joint: Transform,
    /// Unit axis in the joint frame (ignored for fixed joints).
    pub axis: DVec3,
    /// Position limits, if the file gives usable ones.
    pub limits: Option<Limits>,
    /// Reflected rotor inertia (armature, kg·m² or kg): G²·Jm from a DH table's motor
    /// columns, 0 where the file gives none. Used only when the model is built with
    /// `BuildOptions::armature`.
    pub armature: f64,
    /// Joint friction as the file gives it, 0 where it gives none. Applied when the model is
    /// built with `BuildOptions::friction` or a request switches it on.
    pub friction: Friction,
}

/// Joint friction, joint side: τ gains `viscous · q̇` plus `coulomb_positive` while q̇ > 0 or
/// `coulomb_negative` (≤ 0) while q̇ < 0, nothing at rest — the torque the actuator must add to
/// overcome it (N·m·s/rad and N·m; N·s/m and N for prismatic joints).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Friction {
    /// Viscous coefficient (≥ 0).
    pub viscous: f64,
    /// Coulomb friction while moving forward (≥ 0).
    pub coulomb_positive: f64,
    /// Coulomb friction while moving backward (≤ 0).
    pub coulomb_negative: f64,
}

impl Friction {
    /// The friction torque at velocity `qd`.
    #[inline(always)]
    pub fn torque(&self, qd: f64) -> f64 {
        let coulomb = if qd > 0.0 {
            self.coulomb_positive
        } else if qd < 0.0 {
            self.coulomb_negative
        } else {
            0.0
        };
        self.viscous * qd + coulomb
    }

    /// Whether it adds anything.
    pub fn is_zero(&self) -> bool {
        *self == Friction::default()
    }
}

/// A kinematic tree as a file describes it. Joints are listed in file order.
#[derive(Debug, Clone)]
pub struct RobotDescription {
    /// The robot's name.
    pub name: String,
    /// Every link.
    pub links: Vec<LinkDesc>,
    /// Every joint, in file order.
    pub joints: Vec<JointDesc>,
    /// Gravity in the world (root) frame (m/s²).
    pub gravity: DVec3,
    /// The file declares that its inertias are published values known to break the triangle
    /// inequality (`allow_nonphysical_inertia = true` in a DH table): loaded with warnings.
    pub declares_nonphysical_inertia: bool,
}

/// Gravity when a file gives none: [0, 0, −9.81] m/s².
pub const DEFAULT_GRAVITY: DVec3 = DVec3::new(0.0, 0.0, -9.81);
