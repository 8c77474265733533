//! Kinematics: where links are in the world, their frame Jacobians, and the centre of mass with
//! its Jacobian — one text for one configuration (`f64`) and for the lane blocks of a batch,
//! on the joint primitives of the dynamics (`algorithm::joint`, `algorithm::free_flyer`).
//!
//! Conventions are Pinocchio's. A placement is world_from_link: the link frame's axes (R) and
//! origin (p) in the world. A frame Jacobian J (6 × nv, rows [linear; angular]) maps q̇ to a
//! spatial velocity of the link, in one of three reference frames ([`Reference`]): `World`,
//! the velocity of the point of the link at the world origin, in world axes; `Local`, the
//! velocity of the link origin in the link's own axes; `LocalWorldAligned`, the velocity of the
//! link origin in world axes (what most controllers call the end-effector Jacobian). The centre
//! of mass is that of the moving bodies (a fixed root link excluded, a floating base included,
//! as Pinocchio's `centerOfMass`), in the world; its Jacobian is 3 × nv.

use std::str::FromStr;

use super::free_flyer::{base_position, world_from_base, Rotation};
use super::joint::turn_to_joint;
use super::workspace::{CosSin, Workspace};
use crate::model::{Model, Motion};
use crate::real::Real;
use crate::vec3::{const_tr_mul, V3};

/// A frame in which a Jacobian gives a link's velocity (Pinocchio's `ReferenceFrame`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Reference {
    /// World axes, at the point of the link that coincides with the world origin.
    World,
    /// The link's own axes, at its origin.
    Local,
    /// World axes, at the link's origin (the default).
    #[default]
    LocalWorldAligned,
}

impl Reference {
    /// The three, in their wire order.
    pub const ALL: [Reference; 3] = [
        Reference::World,
        Reference::Local,
        Reference::LocalWorldAligned,
    ];

    /// `world`, `local` or `local-world-aligned`.
    pub fn name(self) -> &'static str {
        match self {
            Reference::World => "world",
            Reference::Local => "local",
            Reference::LocalWorldAligned => "local-world-aligned",
        }
    }
}

impl FromStr for Reference {
    type Err = String;

    fn from_str(text: &str) -> Result<Reference, String> {
        Reference::ALL
            .into_iter()
            .find(|r| r.name() == text)
            .ok_or_else(|| {
                format!("unknown reference frame '{text}' (world, local or local-world-aligned)")
            })
    }
}

/// What a kinematics request computes per configuration, and its output layout.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum KinematicsQuery {
    /// world_from_link of each link (indices into `Model::link_names`): per link R (9 values,
    /// row-major) then p (3), m.
    Frames(Vec<usize>),
    /// The link's frame Jacobian, 6 × nv row-major, rows [linear (m/s); angular (rad/s)] per
    /// unit of q̇.
    Jacobian {
        /// Index into `Model::link_names`.
        link: usize,
        /// The frame its velocity is expressed in.
        reference: Reference,
    },
    /// The centre of mass in the world (3 values, m), then its Jacobian (3 × nv row-major).
    CenterOfMass,
}

impl KinematicsQuery {
    /// Result values per configuration for a model of `dof` degrees of freedom.
    pub fn output_stride(&self, dof: usize) -> usize {
        match self {
            KinematicsQuery::Frames(links) => 12 * links.len(),
            KinematicsQuery::Jacobian { .. } => 6 * dof,
            KinematicsQuery::CenterOfMass => 3 + 3 * dof,
        }
    }
}

/// A body's (or link's) placement in the world: its axes as the rows of world_from_body's
/// rotation, and its origin.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Placement<T> {
    pub(crate) rotation: Rotation<T>,
    pub(crate) origin: V3<T>,
}

impl<T: Real> Placement<T> {
    pub(crate) const IDENTITY: Placement<T> = Placement {
        rotation: Rotation {
            rows: [
                V3 {
                    x: T::ONE,
                    y: T::ZERO,
                    z: T::ZERO,
                },
                V3 {
                    x: T::ZERO,
                    y: T::ONE,
                    z: T::ZERO,
                },
                V3 {
                    x: T::ZERO,
                    y: T::ZERO,
                    z: T::ONE,
                },
            ],
        },
        origin: V3::ZERO,
    };

    /// Column k of the rotation: the body's axis k in the world.
    #[inline(always)]
    fn axis(&self, k: usize) -> V3<T> {
        let [r0, r1, r2] = &self.rotation.rows;
        V3 {
            x: *r0.component(k),
            y: *r1.component(k),
            z: *r2.component(k),
        }
    }

    /// This placement followed by the constant transform `frame_from_child` (rotation, then
    /// translation in this frame): world_from_child.
    #[inline(always)]
    fn then(&self, rotation: &glam::DMat3, translation: glam::DVec3) -> Placement<T> {
        // No closures here or below: a closure is compiled for the baseline instruction set,
        // not for the lane kernel's that inlines this text (fused operations become calls).
        let [r0, r1, r2] = &self.rotation.rows;
        Placement {
            rotation: Rotation {
                rows: [
                    const_tr_mul(rotation, *r0),
                    const_tr_mul(rotation, *r1),
                    const_tr_mul(rotation, *r2),
                ],
            },
            origin: self.rotation.apply(V3::splat(translation)) + self.origin,
        }
    }
}

/// world_from_body of every body into `data.placements` (slot 0 the root: the world, or a
/// free-flyer's base at q[0..7]); `data.cos_sin` must hold cos q and sin q.
#[inline(always)]
pub(crate) fn forward_kinematics<T: Real>(model: &Model, data: &mut Workspace<T>) {
    data.placements[0] = match model.base() {
        Some(_) => Placement {
            rotation: world_from_base(data),
            origin: base_position(data),
        },
        None => Placement::IDENTITY,
    };
    for (i, joint) in model.constants().iter().enumerate() {
        let parent = &data.placements[joint.parent_slot];
        // The joint frame at q = 0, then the joint's motion along or about its z axis.
        let mut placement = parent.then(
            &joint.parent_from_joint_rotation,
            joint.parent_from_joint_translation,
        );
        match joint.motion {
            Motion::Revolute => {
                let CosSin { cos, sin } = data.cos_sin[i];
                let [r0, r1, r2] = placement.rotation.rows;
                placement.rotation.rows = [
                    turn_to_joint(cos, sin, r0),
                    turn_to_joint(cos, sin, r1),
                    turn_to_joint(cos, sin, r2),
                ];
            }
            Motion::Prismatic => {
                placement.origin = placement.axis(2).times_add(data.q(i), placement.origin);
            }
        }
        data.placements[i + 1] = placement;
    }
}

/// world_from_link of link `link`, after [`forward_kinematics`].
#[inline(always)]
pub(crate) fn link_placement<T: Real>(
    model: &Model,
    data: &Workspace<T>,
    link: usize,
) -> Placement<T> {
    let frame = &model.link_frames()[link];
    let slot = frame.body.map_or(0, |b| b + 1);
    data.placements[slot].then(
        &frame.body_from_link.matrix3,
        frame.body_from_link.translation,
    )
}

/// Writes R (row-major) and p of each placement, 12 values each.
#[inline(always)]
fn write_placement<T: Real>(placement: &Placement<T>, out: &mut [T]) {
    for (k, row) in placement.rotation.rows.iter().enumerate() {
        out[3 * k..3 * k + 3].copy_from_slice(&[row.x, row.y, row.z]);
    }
    let p = placement.origin;
    out[9..12].copy_from_slice(&[p.x, p.y, p.z]);
}

/// One configuration's (or lane block's) answer to `query` into `out`
/// (`query.output_stride(nv)` values), from q in `data.input`.
#[inline(always)]
pub(crate) fn kinematics<T: Real>(
    model: &Model,
    data: &mut Workspace<T>,
    query: &KinematicsQuery,
    out: &mut [T],
) {
    forward_kinematics(model, data);
    match query {
        KinematicsQuery::Frames(links) => {
            for (k, &link) in links.iter().enumerate() {
                let placement = link_placement(model, data, link);
                write_placement(&placement, &mut out[12 * k..12 * k + 12]);
            }
        }
        KinematicsQuery::Jacobian { link, reference } => {
            frame_jacobian(model, data, *link, *reference, out)
        }
        KinematicsQuery::CenterOfMass => center_of_mass(model, data, out),
    }
}

/// Writes column `dof` of a 6 × n Jacobian (rows [linear; angular]), row-major.
#[inline(always)]
fn write_column<T: Real>(out: &mut [T], n: usize, dof: usize, linear: V3<T>, angular: V3<T>) {
    let values = [
        linear.x, linear.y, linear.z, angular.x, angular.y, angular.z,
    ];
    for (row, value) in values.into_iter().enumerate() {
        out[row * n + dof] = value;
    }
}

/// The Jacobian column of a dof moving along or about `axis` through `origin` (world), for
/// the velocity of `point` (world); in the link's axes for `Local`.
#[inline(always)]
fn jacobian_column<T: Real>(
    axis: V3<T>,
    origin: V3<T>,
    revolute: bool,
    point: V3<T>,
    link: &Placement<T>,
    reference: Reference,
) -> (V3<T>, V3<T>) {
    let (linear, angular) = if revolute {
        (axis.cross(point - origin), axis)
    } else {
        (axis, V3::ZERO)
    };
    match reference {
        Reference::Local => (
            link.rotation.apply_transposed(linear),
            link.rotation.apply_transposed(angular),
        ),
        _ => (linear, angular),
    }
}

/// The 6 × nv frame Jacobian of `link` in `reference`, row-major into `out`: a column for each
/// joint on the way to the root, then a free-flyer's six (its linear ones slides along the base
/// axes, its angular ones turns about them through the base origin).
#[inline(always)]
fn frame_jacobian<T: Real>(
    model: &Model,
    data: &Workspace<T>,
    link: usize,
    reference: Reference,
    out: &mut [T],
) {
    let n = model.dof();
    let joints = model.constants();
    let base_dofs = model.base_dofs();
    out[..6 * n].fill(T::ZERO);
    let placement = link_placement(model, data, link);
    // The point whose velocity the linear rows give: the link origin, or the world origin.
    let point = match reference {
        Reference::World => V3::ZERO,
        Reference::Local | Reference::LocalWorldAligned => placement.origin,
    };
    let mut slot = model.link_frames()[link].body.map_or(0, |b| b + 1);
    while slot > 0 {
        let i = slot - 1;
        let body = &data.placements[slot];
        let revolute = joints[i].motion == Motion::Revolute;
        let (linear, angular) = jacobian_column(
            body.axis(2),
            body.origin,
            revolute,
            point,
            &placement,
            reference,
        );
        write_column(out, n, base_dofs + i, linear, angular);
        slot = joints[i].parent_slot;
    }
    if base_dofs > 0 {
        let base = &data.placements[0];
        for k in 0..3 {
            let axis = base.axis(k);
            let (linear, angular) =
                jacobian_column(axis, base.origin, false, point, &placement, reference);
            write_column(out, n, k, linear, angular);
            let (linear, angular) =
                jacobian_column(axis, base.origin, true, point, &placement, reference);
            write_column(out, n, 3 + k, linear, angular);
        }
    }
}

/// A body's first mass moment m (p + R c) in the world.
#[inline(always)]
fn world_first_moment<T: Real>(
    placement: &Placement<T>,
    mass: f64,
    mass_com: glam::DVec3,
) -> V3<T> {
    placement.rotation.apply(V3::splat(mass_com)) + placement.origin.times(T::splat(mass))
}

/// Writes column `dof` of a 3 × n Jacobian, row-major.
#[inline(always)]
fn write_com_column<T: Real>(out: &mut [T], n: usize, dof: usize, column: V3<T>) {
    out[dof] = column.x;
    out[n + dof] = column.y;
    out[2 * n + dof] = column.z;
}

/// The centre of mass (3) and its 3 × nv Jacobian (row-major) into `out`. Subtree sums of the
/// first mass moment (in the world) travel from the leaves to the root in
/// `data.bodies[..].force` — a column is axis × (h − M p) / M_total for a turn, axis · M /
/// M_total for a slide.
#[inline(always)]
fn center_of_mass<T: Real>(model: &Model, data: &mut Workspace<T>, out: &mut [T]) {
    let n = model.dof();
    let joints = model.constants();
    let base = model.base();
    let base_dofs = model.base_dofs();
    let total = joints.iter().map(|j| j.mass).sum::<f64>() + base.map_or(0.0, |b| b.mass);
    data.bodies[0].force = match base {
        Some(b) => world_first_moment(&data.placements[0], b.mass, b.mass_com),
        None => V3::ZERO,
    };
    for (i, joint) in joints.iter().enumerate() {
        data.bodies[i + 1].force =
            world_first_moment(&data.placements[i + 1], joint.mass, joint.mass_com);
    }
    for (i, joint) in joints.iter().enumerate().rev() {
        let h = data.bodies[i + 1].force;
        let parent = &mut data.bodies[joint.parent_slot];
        parent.force = parent.force + h;
    }
    let scale = if total > 0.0 { 1.0 / total } else { 0.0 };
    let com = data.bodies[0].force.times(T::splat(scale));
    out[..3].copy_from_slice(&[com.x, com.y, com.z]);
    let jacobian = &mut out[3..3 + 3 * n];
    jacobian.fill(T::ZERO);
    for (i, joint) in joints.iter().enumerate() {
        let placement = &data.placements[i + 1];
        let axis = placement.axis(2);
        let share = T::splat(joint.subtree_mass * scale);
        let column = match joint.motion {
            // axis × (h / M_total − (M / M_total) p): the subtree turns about the joint axis.
            Motion::Revolute => axis.cross(
                data.bodies[i + 1].force.times(T::splat(scale)) - placement.origin.times(share),
            ),
            Motion::Prismatic => axis.times(share),
        };
        write_com_column(jacobian, n, base_dofs + i, column);
    }
    if base.is_some() {
        let placement = data.placements[0];
        let lever = com - placement.origin;
        for k in 0..3 {
            let axis = placement.axis(k);
            write_com_column(jacobian, n, k, axis);
            write_com_column(jacobian, n, 3 + k, axis.cross(lever));
        }
    }
}

/// A link index that names no link of the model.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("link {link} does not exist (the model has {links} links)")]
pub struct NoSuchLink {
    /// The index asked for.
    pub link: usize,
    /// The model's links.
    pub links: usize,
}

impl KinematicsQuery {
    /// Whether every link it names exists in `model`.
    pub fn check(&self, model: &Model) -> Result<(), NoSuchLink> {
        let links = model.link_names().len();
        let bad = match self {
            KinematicsQuery::Frames(list) => list.iter().copied().find(|&l| l >= links),
            KinematicsQuery::Jacobian { link, .. } => (*link >= links).then_some(*link),
            KinematicsQuery::CenterOfMass => None,
        };
        match bad {
            Some(link) => Err(NoSuchLink { link, links }),
            None => Ok(()),
        }
    }
}

/// `query` at one configuration q (nq values; checked, a free-flyer's quaternion too) into
/// `out` (`query.output_stride(dof)` values). The query's links must exist
/// ([`KinematicsQuery::check`]; a missing one panics).
pub fn kinematics_at(
    model: &Model,
    data: &mut super::Data,
    q: &[f64],
    query: &KinematicsQuery,
    out: &mut [f64],
) -> Result<(), super::InputError> {
    super::input::check_call(model, data, &[("q", q)], None)?;
    super::input::check_length("out", out.len(), query.output_stride(model.dof()))?;
    kinematics_unchecked(model, data, q, query, out);
    super::input::check_result(out)
}

/// The kernel behind [`kinematics_at`]: q must have nq finite values (a unit quaternion).
pub fn kinematics_unchecked(
    model: &Model,
    data: &mut super::Data,
    q: &[f64],
    query: &KinematicsQuery,
    out: &mut [f64],
) {
    let nq = model.nq();
    let work = &mut data.work;
    work.input[..nq].copy_from_slice(&q[..nq]);
    super::rnea::update_cos_sin(model, work);
    kinematics(model, work, query, out);
}

/// The placement world_from_link of link `link` at q: (R, p).
pub fn frame_placement(
    model: &Model,
    data: &mut super::Data,
    q: &[f64],
    link: usize,
) -> Result<(glam::DMat3, glam::DVec3), super::InputError> {
    let mut out = [0.0; 12];
    let query = KinematicsQuery::Frames(vec![link]);
    assert!(query.check(model).is_ok(), "link {link} does not exist");
    kinematics_at(model, data, q, &query, &mut out)?;
    let rotation = glam::DMat3::from_cols_array(&[
        out[0], out[3], out[6], out[1], out[4], out[7], out[2], out[5], out[8],
    ]);
    Ok((rotation, glam::DVec3::new(out[9], out[10], out[11])))
}
