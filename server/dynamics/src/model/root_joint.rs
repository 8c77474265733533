//! How the root link is joined to the world: welded (a fixed base, the default) or free in all
//! six directions (a free-flyer: legged robots, humanoids, anything that is not bolted down).
//!
//! A free-flyer follows Pinocchio's `JointModelFreeFlyer` exactly. Its configuration is seven
//! numbers [x, y, z, qx, qy, qz, qw]: the base origin in the world (m) and the unit quaternion
//! world_from_base (Hamilton, scalar last). Its velocity, acceleration and effort are six:
//! [linear, angular] velocity (m/s, rad/s) and acceleration (m/s², rad/s²) of the base, and the
//! wrench on it [force (N), moment about the base origin (N·m)], all **in the base frame**. The
//! base's entries come before every joint's, in q (7) as in q̇, q̈ and τ (6).

use std::fmt;
use std::str::FromStr;

use glam::{DMat3, DVec3};

/// The joint between the world and the root link.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum RootJoint {
    /// The root link is welded to the world (its inertia plays no part).
    #[default]
    Fixed,
    /// Pinocchio's free-flyer: 7 configuration values and 6 velocity values for the base.
    FreeFlyer,
}

impl RootJoint {
    /// `fixed` or `free-flyer`, as the command line and the configuration file spell it.
    pub fn name(self) -> &'static str {
        match self {
            RootJoint::Fixed => "fixed",
            RootJoint::FreeFlyer => "free-flyer",
        }
    }

    /// Entries of q that belong to the base (0 or 7).
    pub fn configuration_len(self) -> usize {
        match self {
            RootJoint::Fixed => 0,
            RootJoint::FreeFlyer => 7,
        }
    }

    /// Entries of q̇, q̈ and τ that belong to the base (0 or 6).
    pub fn velocity_len(self) -> usize {
        match self {
            RootJoint::Fixed => 0,
            RootJoint::FreeFlyer => 6,
        }
    }
}

impl fmt::Display for RootJoint {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for RootJoint {
    type Err = String;

    fn from_str(text: &str) -> Result<RootJoint, String> {
        match text {
            "fixed" => Ok(RootJoint::Fixed),
            "free-flyer" | "freeflyer" | "floating" => Ok(RootJoint::FreeFlyer),
            _ => Err(format!(
                "unknown root joint '{text}' (fixed: the root link welded to the world, or \
                 free-flyer: a floating base with Pinocchio's layout)"
            )),
        }
    }
}

/// The floating base body of a free-flyer model: the root link and every link fixed to it, in
/// the root link's frame.
#[derive(Debug, Clone, PartialEq)]
pub struct BaseBody {
    /// Mass (kg).
    pub mass: f64,
    /// mass · centre of mass, in the base frame (kg·m).
    pub mass_com: DVec3,
    /// Inertia about the base origin, base axes (kg·m²).
    pub inertia_about_origin: DMat3,
    /// Mass of the whole robot (kg).
    pub subtree_mass: f64,
}
