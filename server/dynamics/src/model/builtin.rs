//! Models compiled into the binary, available by name.

use glam::{DMat3, DVec3};

use super::description::{
    Inertial, JointDesc, JointKind, Limits, LinkDesc, RobotDescription, DEFAULT_GRAVITY,
};
use super::dh::DhTable;
use super::urdf::{parse_urdf, UrdfOptions};
use super::{BuildOptions, Model, ModelError};

enum Source {
    Urdf(&'static str),
    DhToml(&'static str),
}

const BUILTINS: &[(&str, Source)] = &[
    (
        "panda",
        Source::Urdf(include_str!("../../models/panda_arm.urdf")),
    ),
    ("ur5", Source::Urdf(include_str!("../../models/ur5.urdf"))),
    (
        "solo12",
        Source::Urdf(include_str!("../../models/solo12_fixed.urdf")),
    ),
    (
        "double_pendulum",
        Source::Urdf(include_str!("../../models/double_pendulum.urdf")),
    ),
    (
        "puma560",
        Source::DhToml(include_str!("../../models/puma560.toml")),
    ),
];

/// Largest N accepted for the synthetic `chain<N>` models.
pub const MAX_CHAIN_LINKS: usize = 256;

/// Names of the built-in models (the `chain<N>` family is listed as `chain<N>`).
pub fn builtin_names() -> Vec<&'static str> {
    let mut names: Vec<&'static str> = BUILTINS.iter().map(|(name, _)| *name).collect();
    names.push("chain<N>");
    names
}

/// The built-in models served by default.
pub fn default_model_names() -> Vec<&'static str> {
    BUILTINS.iter().map(|(name, _)| *name).collect()
}

/// Builds a built-in model by name; `None` if no built-in has that name.
pub fn builtin(name: &str, options: BuildOptions) -> Option<Result<Model, ModelError>> {
    if let Some(n) = name.strip_prefix("chain") {
        let links: usize = n.parse().ok()?;
        if links == 0 || links > MAX_CHAIN_LINKS {
            return Some(Err(ModelError::Invalid(format!(
                "chain<N> takes N from 1 to {MAX_CHAIN_LINKS}, not {links}"
            ))));
        }
        return Some(Model::build_with(&chain_description(links), options));
    }
    let (_, source) = BUILTINS.iter().find(|(n, _)| *n == name)?;
    let description = match source {
        Source::Urdf(text) => parse_urdf(text, UrdfOptions::default()),
        Source::DhToml(text) => DhTable::parse_toml(text).and_then(|t| t.to_description(name)),
    };
    Some(description.and_then(|mut d| {
        d.name = name.to_string();
        Model::build_with(&d, options)
    }))
}

/// A synthetic serial arm of `links` revolute joints whose axes cycle through z, y, x, with
/// offsets and off-axis centres of mass so that no term of the dynamics vanishes.
pub fn chain_description(links: usize) -> RobotDescription {
    let mut link_descs = vec![LinkDesc {
        name: "base".into(),
        inertial: Inertial::ZERO,
    }];
    let mut joints = Vec::with_capacity(links);
    for i in 0..links {
        let k = i as f64;
        let mass = 1.0 + 0.1 * (i % 5) as f64;
        link_descs.push(LinkDesc {
            name: format!("link{}", i + 1),
            inertial: Inertial {
                mass,
                com: DVec3::new(0.01 * (i % 3) as f64, -0.005, 0.1),
                inertia_about_com: DMat3::from_diagonal(DVec3::new(0.01, 0.012, 0.004) * mass),
            },
        });
        let axis = match i % 3 {
            0 => DVec3::Z,
            1 => DVec3::Y,
            _ => DVec3::X,
        };
        joints.push(JointDesc {
            armature: 0.0,
            friction: Default::default(),
            name: format!("joint{}", i + 1),
            kind: JointKind::Revolute,
            parent_link: i,
            child_link: i + 1,
            parent_from_joint: super::description::from_xyz_rpy(
                [0.0, 0.02, if i == 0 { 0.1 } else { 0.2 }],
                [0.05 * k.sin(), 0.0, 0.1],
            ),
            axis,
            limits: Some(Limits {
                lower: -2.9,
                upper: 2.9,
            }),
        });
    }
    RobotDescription {
        name: format!("chain{links}"),
        links: link_descs,
        joints,
        gravity: DEFAULT_GRAVITY,
        declares_nonphysical_inertia: false,
    }
}
