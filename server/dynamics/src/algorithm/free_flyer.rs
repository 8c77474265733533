//! How a free-flyer moves the base, for every recursion and number type (the layout is
//! `model::root_joint`'s, Pinocchio's): the quaternion's rotation world_from_base, and the
//! base's motion in the base frame, the body frame the recursions start from.

use super::workspace::Workspace;
use crate::real::Real;
use crate::vec3::V3;

/// A rotation as its three rows (one lane each per configuration).
#[derive(Debug, Clone, Copy)]
pub(crate) struct Rotation<T> {
    pub(crate) rows: [V3<T>; 3],
}

impl<T: Real> Rotation<T> {
    /// R v.
    #[inline(always)]
    pub(crate) fn apply(&self, v: V3<T>) -> V3<T> {
        V3 {
            x: dot(&self.rows[0], &v),
            y: dot(&self.rows[1], &v),
            z: dot(&self.rows[2], &v),
        }
    }

    /// Rᵀ v.
    #[inline(always)]
    pub(crate) fn apply_transposed(&self, v: V3<T>) -> V3<T> {
        let [r0, r1, r2] = &self.rows;
        r2.times_add(v.z, r1.times_add(v.y, r0.times(v.x)))
    }
}

#[inline(always)]
pub(crate) fn dot<T: Real>(a: &V3<T>, b: &V3<T>) -> T {
    a.x.mul_add(b.x, a.y.mul_add(b.y, a.z * b.z))
}

/// world_from_base from q[3..7] = (qx, qy, qz, qw). Divided by the quaternion's squared norm,
/// so a quaternion the input checks let through (norm within 1e-6 of 1) counts as normalised.
#[inline(always)]
pub(crate) fn world_from_base<T: Real>(data: &Workspace<T>) -> Rotation<T> {
    let (x, y, z, w) = (data.input[3], data.input[4], data.input[5], data.input[6]);
    let norm_squared = x.mul_add(x, y.mul_add(y, z.mul_add(z, w * w)));
    let s = norm_squared.positive_recip().scale(2.0);
    let (xs, ys, zs) = (x * s, y * s, z * s);
    let (xx, yy, zz) = (x * xs, y * ys, z * zs);
    let (xy, xz, yz) = (x * ys, x * zs, y * zs);
    let (wx, wy, wz) = (w * xs, w * ys, w * zs);
    let one = T::splat(1.0);
    Rotation {
        rows: [
            V3 {
                x: one - (yy + zz),
                y: xy - wz,
                z: xz + wy,
            },
            V3 {
                x: xy + wz,
                y: one - (xx + zz),
                z: yz - wx,
            },
            V3 {
                x: xz - wy,
                y: yz + wx,
                z: one - (xx + yy),
            },
        ],
    }
}

/// The base origin in the world, q[0..3].
#[inline(always)]
pub(crate) fn base_position<T: Real>(data: &Workspace<T>) -> V3<T> {
    V3 {
        x: data.input[0],
        y: data.input[1],
        z: data.input[2],
    }
}

/// Three consecutive entries of the input, from `first`, as a vector.
#[inline(always)]
pub(crate) fn input_triple<T: Real>(data: &Workspace<T>, first: usize) -> V3<T> {
    V3 {
        x: data.input[first],
        y: data.input[first + 1],
        z: data.input[first + 2],
    }
}
