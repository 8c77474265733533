//! Inverse dynamics by the recursive Newton–Euler algorithm (Craig, ch. 6): outward iteration
//! of body velocities and accelerations, the Newton and Euler equations of each body, inward
//! iteration of forces and moments, projection on the joint axis; gravity enters as an
//! acceleration −g of the fixed base. One text, `newton_euler`, for one configuration (`f64`)
//! and for the lane blocks of a batch.

use glam::{DMat3, DVec3};

use super::data::Data;
use super::free_flyer::{input_triple, world_from_base};
use super::input::{check_call, InputError};
use super::joint::{add_in_parent_axes, lever, to_joint_axes, turn_from_joint, turn_to_joint};
use super::workspace::{CosSin, Workspace};
use crate::loads::Loads;
use crate::model::{Model, Motion};
use crate::real::Real;
use crate::vec3::{const_mat_mul, V3};

/// τ = M(q) q̈ + C(q, q̇) q̇ + g(q). Checks every input; writes `tau`.
pub fn rnea(
    model: &Model,
    data: &mut Data,
    q: &[f64],
    qd: &[f64],
    qdd: &[f64],
    tau: &mut [f64],
) -> Result<(), InputError> {
    rnea_with_loads(model, data, q, qd, qdd, &Loads::NONE, tau)
}

/// [`rnea`] with external wrenches and the friction switch of `loads`: the torques that give
/// q̈ while the wrenches act.
pub fn rnea_with_loads(
    model: &Model,
    data: &mut Data,
    q: &[f64],
    qd: &[f64],
    qdd: &[f64],
    loads: &Loads,
    tau: &mut [f64],
) -> Result<(), InputError> {
    check_call(
        model,
        data,
        &[("q", q), ("qd", qd), ("qdd", qdd)],
        Some(("tau", tau.len())),
    )?;
    rnea_loaded_unchecked(model, data, q, qd, qdd, loads, tau);
    super::input::check_result(tau)
}

/// The kernel behind [`rnea`]; inputs must have `model.dof()` finite entries and `data` must
/// fit the model (slices are still bounds-checked, so a violation panics rather than misreads).
pub fn rnea_unchecked(
    model: &Model,
    data: &mut Data,
    q: &[f64],
    qd: &[f64],
    qdd: &[f64],
    tau: &mut [f64],
) {
    rnea_loaded_unchecked(model, data, q, qd, qdd, &Loads::NONE, tau)
}

/// The kernel behind [`rnea_with_loads`]; same contract as [`rnea_unchecked`].
pub fn rnea_loaded_unchecked(
    model: &Model,
    data: &mut Data,
    q: &[f64],
    qd: &[f64],
    qdd: &[f64],
    loads: &Loads,
    tau: &mut [f64],
) {
    let (n, nq) = (model.dof(), model.nq());
    let work = &mut data.work;
    work.input[..nq].copy_from_slice(&q[..nq]);
    work.input[nq..nq + n].copy_from_slice(&qd[..n]);
    work.input[nq + n..nq + 2 * n].copy_from_slice(&qdd[..n]);
    update_cos_sin(model, work);
    newton_euler(model, loads, work);
    add_joint_terms(model, loads, work);
    tau[..n].copy_from_slice(&work.tau[..n]);
}

/// cos q and sin q of every revolute joint, into `data.cos_sin`, by the number type's sin and
/// cos (an instruction set may have its own: `simd::instruction_set`).
#[inline(always)]
pub(crate) fn update_cos_sin<T: Real>(model: &Model, data: &mut Workspace<T>) {
    for (i, joint) in model.constants().iter().enumerate() {
        if joint.motion == Motion::Revolute {
            let (sin, cos) = data.q(i).sin_cos();
            data.cos_sin[i] = CosSin { cos, sin };
        }
    }
}

/// τ += armature · q̈ (q̈ from the input's third field) where the model was built with
/// armature, and friction(q̇) where `loads` apply it: the joint-side terms of τ.
#[inline(always)]
pub(crate) fn add_joint_terms<T: Real>(model: &Model, loads: &Loads, data: &mut Workspace<T>) {
    if model.has_armature() {
        for (j, joint) in model.constants().iter().enumerate() {
            let k = data.base_dofs + j;
            data.tau[k] = data.qdd(j).mul_add(T::splat(joint.armature), data.tau[k]);
        }
    }
    if loads.applies_friction(model) {
        // Its Coulomb part has a sign: element by element.
        for (j, joint) in model.constants().iter().enumerate() {
            let k = data.base_dofs + j;
            data.tau[k] = data.tau[k] + data.qd(j).map(|qd| joint.friction.torque(qd));
        }
    }
}

/// τ of the rigid bodies for the configuration(s) in `data.input` (`[q | q̇ | q̈]`), into
/// `data.tau`; `data.cos_sin` must hold cos q and sin q of the revolute joints. The joint-side
/// terms (armature, friction) are `add_joint_terms`'s.
///
/// Each body's Newton–Euler wrench is taken about the body-frame origin rather than the centre
/// of mass (inertia moved there by the parallel-axis theorem when the model is built):
/// f = m a + ω̇ × h + ω × (ω × h), n = I_o ω̇ + ω × (I_o ω) + h × a with h = m c — Craig's
/// equations with fewer operations, every product fused; a is the classical acceleration of
/// the body origin. The parent's motion is first read in the joint's zero-position axes (see
/// `algorithm::joint`), where the joint origin's acceleration is formed, then turned by q.
/// A free-flyer's base is the root body: its motion comes from the input, its wrench is τ's
/// first six entries (force, moment, base frame).
#[inline(always)]
pub(crate) fn newton_euler<T: Real>(model: &Model, loads: &Loads, data: &mut Workspace<T>) {
    let joints = model.constants();
    let base_dofs = model.base_dofs();
    start_at_root(model, data);
    for (i, joint) in joints.iter().enumerate() {
        let q = data.q(i);
        let (qd, qdd) = (data.qd(i), data.qdd(i));
        let parent = &data.bodies[joint.parent_slot];
        let w = to_joint_axes(joint, &parent.omega);
        let w_dot = to_joint_axes(joint, &parent.omega_dot);
        let accel_parent = to_joint_axes(joint, &parent.accel);
        // Acceleration of the joint origin. Constant zeros cannot be folded away by the
        // compiler (0 · x is not 0 for every x), so a joint at its parent's origin is spelled out.
        let accel_origin = if joint.at_parent_origin {
            accel_parent
        } else {
            let lever = lever(joint, q);
            w.cross_add(w.cross(lever), w_dot.cross_add(lever, accel_parent))
        };
        let (omega, omega_dot, accel) = match joint.motion {
            Motion::Revolute => {
                let CosSin { cos, sin } = data.cos_sin[i];
                let omega_in = turn_to_joint(cos, sin, w);
                let omega_dot_in = turn_to_joint(cos, sin, w_dot);
                (
                    V3 {
                        z: omega_in.z + qd,
                        ..omega_in
                    },
                    // ω_in × (q̇ z) + q̈ z
                    V3 {
                        x: omega_in.y.mul_add(qd, omega_dot_in.x),
                        y: omega_in.x.neg_mul_add(qd, omega_dot_in.y),
                        z: omega_dot_in.z + qdd,
                    },
                    turn_to_joint(cos, sin, accel_origin),
                )
            }
            Motion::Prismatic => {
                // 2 ω × (ḋ z) + d̈ z
                let twice_qd = qd + qd;
                let accel = V3 {
                    x: w.y.mul_add(twice_qd, accel_origin.x),
                    y: w.x.neg_mul_add(twice_qd, accel_origin.y),
                    z: accel_origin.z + qdd,
                };
                (w, w_dot, accel)
            }
        };
        let body = &mut data.bodies[i + 1];
        body.omega = omega;
        body.omega_dot = omega_dot;
        body.accel = accel;
        (body.force, body.moment) = body_wrench(
            joint.mass,
            joint.mass_com,
            &joint.inertia_about_origin,
            omega,
            omega_dot,
            accel,
        );
    }
    // What the environment applies to a body, it need not get from its joint.
    for wrench in loads.wrenches() {
        let body = &mut data.bodies[wrench.body];
        body.force = V3::splat(-wrench.force) + body.force;
        body.moment = V3::splat(-wrench.moment) + body.moment;
    }
    let floating = base_dofs > 0;
    for (i, joint) in joints.iter().enumerate().rev() {
        let body = &data.bodies[i + 1];
        let (force, moment) = (body.force, body.moment);
        let (force_zero, moment_zero) = match joint.motion {
            Motion::Revolute => {
                data.tau[base_dofs + i] = moment.z;
                let CosSin { cos, sin } = data.cos_sin[i];
                (
                    turn_from_joint(cos, sin, force),
                    turn_from_joint(cos, sin, moment),
                )
            }
            Motion::Prismatic => {
                data.tau[base_dofs + i] = force.z;
                (force, moment)
            }
        };
        if joint.parent_slot == 0 && !floating {
            continue; // the fixed base takes the wrench; nothing is computed for it
        }
        // The wrench about the parent's origin, still in the joint's zero-position axes.
        let moment_zero = if joint.at_parent_origin {
            moment_zero
        } else {
            lever(joint, data.q(i)).cross_add(force_zero, moment_zero)
        };
        let parent = &mut data.bodies[joint.parent_slot];
        add_in_parent_axes(joint, force_zero, &mut parent.force);
        add_in_parent_axes(joint, moment_zero, &mut parent.moment);
    }
    if floating {
        let root = &data.bodies[0];
        let (force, moment) = (root.force, root.moment);
        data.tau[..6].copy_from_slice(&[force.x, force.y, force.z, moment.x, moment.y, moment.z]);
    }
}

/// The root body's motion (and, for a free-flyer's base, its own wrench): the fixed world
/// accelerates by −g (gravity as a base acceleration); a free-flyer's base moves as q̇[0..6],
/// q̈[0..6] say, in its own frame, and its origin's classical acceleration is
/// a + ω × v − Rᵀ g.
#[inline(always)]
fn start_at_root<T: Real>(model: &Model, data: &mut Workspace<T>) {
    let gravity = V3::splat(-model.gravity());
    let Some(base) = model.base() else {
        let root = &mut data.bodies[0];
        root.omega = V3::ZERO;
        root.omega_dot = V3::ZERO;
        root.accel = gravity;
        return;
    };
    let base_from_world_gravity = world_from_base(data).apply_transposed(gravity);
    // The base's q̇ and q̈ follow q (nq values) and q̇ (nv).
    let (second, third) = (data.nq, data.nq + data.tau.len());
    let velocity = input_triple(data, second);
    let omega = input_triple(data, second + 3);
    let accel = input_triple(data, third);
    let omega_dot = input_triple(data, third + 3);
    let accel = omega.cross_add(velocity, accel) + base_from_world_gravity;
    let root = &mut data.bodies[0];
    root.omega = omega;
    root.omega_dot = omega_dot;
    root.accel = accel;
    (root.force, root.moment) = body_wrench(
        base.mass,
        base.mass_com,
        &base.inertia_about_origin,
        omega,
        omega_dot,
        accel,
    );
}

/// The Newton–Euler wrench (force, moment about the origin) that gives a rigid body of `mass`,
/// first mass moment h and inertia I_o about its origin the motion (ω, ω̇, a).
#[inline(always)]
fn body_wrench<T: Real>(
    mass: f64,
    mass_com: DVec3,
    inertia_about_origin: &DMat3,
    omega: V3<T>,
    omega_dot: V3<T>,
    accel: V3<T>,
) -> (V3<T>, V3<T>) {
    let first_moment = V3::splat(mass_com);
    let linear = accel.times(T::splat(mass));
    let force = omega.cross_add(
        omega.cross(first_moment),
        omega_dot.cross_add(first_moment, linear),
    );
    let moment = first_moment.cross_add(
        accel,
        omega.cross_add(
            const_mat_mul(inertia_about_origin, omega),
            const_mat_mul(inertia_about_origin, omega_dot),
        ),
    );
    (force, moment)
}
