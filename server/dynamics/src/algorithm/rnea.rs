//! Inverse dynamics by the recursive Newton–Euler algorithm (Craig, ch. 6): outward iteration
//! of body velocities and accelerations, the Newton and Euler equations of each body, inward
//! iteration of forces and moments, projection on the joint axis; gravity enters as an
//! acceleration −g of the fixed base. One text, `newton_euler`, for one configuration (`f64`)
//! and for the lane blocks of a batch.

use super::data::Data;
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
    let n = model.dof();
    let work = &mut data.work;
    work.input[..n].copy_from_slice(&q[..n]);
    work.input[n..2 * n].copy_from_slice(&qd[..n]);
    work.input[2 * n..3 * n].copy_from_slice(&qdd[..n]);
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
            data.tau[j] = data.qdd(j).mul_add(T::splat(joint.armature), data.tau[j]);
        }
    }
    if loads.applies_friction(model) {
        // Its Coulomb part has a sign: element by element.
        for (j, joint) in model.constants().iter().enumerate() {
            data.tau[j] = data.tau[j] + data.qd(j).map(|qd| joint.friction.torque(qd));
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
/// equations with fewer operations, every product fused. The parent's motion is first read in
/// the joint's zero-position axes (see `algorithm::joint`), where the joint origin's
/// acceleration is formed, then turned by q.
#[inline(always)]
pub(crate) fn newton_euler<T: Real>(model: &Model, loads: &Loads, data: &mut Workspace<T>) {
    let n = model.dof();
    let joints = &model.constants()[..n];
    data.bodies[0].omega = V3::ZERO;
    data.bodies[0].omega_dot = V3::ZERO;
    data.bodies[0].accel = V3::splat(-model.gravity());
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

        let mass = T::splat(joint.mass);
        let first_moment = V3::splat(joint.mass_com);
        let inertia = &joint.inertia_about_origin;
        let linear = accel.times(mass);
        let body = &mut data.bodies[i + 1];
        body.omega = omega;
        body.omega_dot = omega_dot;
        body.accel = accel;
        body.force = omega.cross_add(
            omega.cross(first_moment),
            omega_dot.cross_add(first_moment, linear),
        );
        body.moment = first_moment.cross_add(
            accel,
            omega.cross_add(
                const_mat_mul(inertia, omega),
                const_mat_mul(inertia, omega_dot),
            ),
        );
    }
    // What the environment applies to a body, it need not get from its joint.
    for wrench in loads.wrenches() {
        let body = &mut data.bodies[wrench.body + 1];
        body.force = V3::splat(-wrench.force) + body.force;
        body.moment = V3::splat(-wrench.moment) + body.moment;
    }
    for (i, joint) in joints.iter().enumerate().rev() {
        let body = &data.bodies[i + 1];
        let (force, moment) = (body.force, body.moment);
        let (force_zero, moment_zero) = match joint.motion {
            Motion::Revolute => {
                data.tau[i] = moment.z;
                let CosSin { cos, sin } = data.cos_sin[i];
                (
                    turn_from_joint(cos, sin, force),
                    turn_from_joint(cos, sin, moment),
                )
            }
            Motion::Prismatic => {
                data.tau[i] = force.z;
                (force, moment)
            }
        };
        if joint.parent_slot == 0 {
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
}
