//! [`SpatialInertia`]: a symmetric 6 × 6 inertia of a body or an articulated body, at the body
//! origin in body axes, and how it crosses a joint (the articulated-body algorithm's inward
//! pass). Motion is [v; ω] (the origin's linear velocity first, then the angular one, as a
//! free-flyer's dofs), the wrench it needs [f; n] (force, moment about the origin):
//! f = A v + B ω, n = Bᵀ v + C ω. A rigid body of mass m, first mass moment h and inertia I_o
//! about its origin is A = m E, B = −[h]×, C = I_o.
//!
//! Crossing a joint is the two steps of `algorithm::joint` read backwards: the turn Rz(q) into
//! the joint's zero-position axes, the shift to the parent's origin (the joint origin sits at
//! the lever there), then the constant rotation into the parent's axes.

use super::joint::turn_from_joint;
use super::workspace::Sym3;
use crate::model::{JointAxes, JointConstants};
use crate::real::Real;
use crate::vec3::{const_mat_mul, V3};

/// A symmetric 6 × 6 spatial inertia [[A, B], [Bᵀ, C]]; B by columns.
#[derive(Debug, Clone, Copy)]
pub(crate) struct SpatialInertia<T> {
    pub(crate) a: Sym3<T>,
    pub(crate) b: [V3<T>; 3],
    pub(crate) c: Sym3<T>,
}

impl<T: Real> SpatialInertia<T> {
    /// Zero in every entry.
    pub(crate) const ZERO: SpatialInertia<T> = SpatialInertia {
        a: Sym3([T::ZERO; 6]),
        b: [V3::ZERO; 3],
        c: Sym3([T::ZERO; 6]),
    };

    /// A rigid body's: A = m E, B = −[h]×, C = I_o.
    #[inline(always)]
    pub(crate) fn rigid(mass: T, first_moment: V3<T>, inertia_about_origin: Sym3<T>) -> Self {
        let h = first_moment;
        let zero = T::ZERO;
        SpatialInertia {
            a: Sym3([mass, mass, mass, zero, zero, zero]),
            b: [
                V3 {
                    x: zero,
                    y: -h.z,
                    z: h.y,
                },
                V3 {
                    x: h.z,
                    y: zero,
                    z: -h.x,
                },
                V3 {
                    x: -h.y,
                    y: h.x,
                    z: zero,
                },
            ],
            c: inertia_about_origin,
        }
    }

    /// The wrench [f; n] = I [v; ω].
    #[inline(always)]
    pub(crate) fn apply(&self, v: V3<T>, omega: V3<T>) -> (V3<T>, V3<T>) {
        let force = mat_vec_add(&self.b, omega, sym_vec(&self.a, v));
        let moment = V3 {
            x: dot(&self.b[0], &v),
            y: dot(&self.b[1], &v),
            z: dot(&self.b[2], &v),
        } + sym_vec(&self.c, omega);
        (force, moment)
    }

    /// I − s · U Uᵀ for U = [u_force; u_moment].
    #[inline(always)]
    pub(crate) fn minus_outer(
        mut self,
        u_force: V3<T>,
        u_moment: V3<T>,
        s: T,
    ) -> SpatialInertia<T> {
        let (scaled_force, scaled_moment) = (u_force.times(s), u_moment.times(s));
        sym_minus_outer(&mut self.a, &scaled_force, &u_force);
        sym_minus_outer(&mut self.c, &scaled_moment, &u_moment);
        for (k, column) in self.b.iter_mut().enumerate() {
            // B's column k loses s · u_force · u_moment[k].
            *column = u_force.times_add(-*scaled_moment.component(k), *column);
        }
        self
    }

    /// Rz(q) I Rz(q)ᵀ, blockwise: from the joint frame at q into its zero-position axes.
    #[inline(always)]
    pub(crate) fn turned_about_z(self, cos: T, sin: T) -> SpatialInertia<T> {
        // No closure here: a closure in lane code is compiled for the baseline instruction set.
        let b0 = turn_from_joint(cos, sin, self.b[0]);
        let b1 = turn_from_joint(cos, sin, self.b[1]);
        let b2 = turn_from_joint(cos, sin, self.b[2]);
        // Then B Rzᵀ: columns 0 and 1 mix as a vector turned by q does.
        SpatialInertia {
            a: self.a.turned_about_z(cos, sin),
            b: [
                V3 {
                    x: b0.x.mul_sub(cos, b1.x * sin),
                    y: b0.y.mul_sub(cos, b1.y * sin),
                    z: b0.z.mul_sub(cos, b1.z * sin),
                },
                V3 {
                    x: b0.x.mul_add(sin, b1.x * cos),
                    y: b0.y.mul_add(sin, b1.y * cos),
                    z: b0.z.mul_add(sin, b1.z * cos),
                },
                b2,
            ],
            c: self.c.turned_about_z(cos, sin),
        }
    }

    /// The same inertia about a point from which the body origin sits at `r` (same axes):
    /// A' = A, B' = B − A [r]×, C' = C + [r]× B + ([r]× B)ᵀ − [r]× A [r]×.
    #[inline(always)]
    pub(crate) fn shifted(self, r: V3<T>) -> SpatialInertia<T> {
        let zero = T::ZERO;
        // r × e_k for the three axes: the columns of [r]×.
        let r_cross = [
            V3 {
                x: zero,
                y: r.z,
                z: -r.y,
            },
            V3 {
                x: -r.z,
                y: zero,
                z: r.x,
            },
            V3 {
                x: r.y,
                y: -r.x,
                z: zero,
            },
        ];
        let a_r = [
            sym_vec(&self.a, r_cross[0]),
            sym_vec(&self.a, r_cross[1]),
            sym_vec(&self.a, r_cross[2]),
        ];
        let r_b = [r.cross(self.b[0]), r.cross(self.b[1]), r.cross(self.b[2])];
        let r_a_r = [r.cross(a_r[0]), r.cross(a_r[1]), r.cross(a_r[2])];
        let mut c = self.c;
        for a in 0..3 {
            for b in a..3 {
                // Entry (a, b): column b's component a.
                let entry = *r_b[b].component(a) + *r_b[a].component(b) - *r_a_r[b].component(a);
                *c.get_mut(a, b) = c.get(a, b) + entry;
            }
        }
        SpatialInertia {
            a: self.a,
            b: [self.b[0] - a_r[0], self.b[1] - a_r[1], self.b[2] - a_r[2]],
            c,
        }
    }

    /// target += r I rᵀ for the joint's constant rotation r (joint axes → parent axes).
    #[inline(always)]
    pub(crate) fn add_in_parent_axes(&self, joint: &JointConstants, target: &mut Self) {
        add_sym_in_parent_axes(joint, &self.a, &mut target.a);
        add_sym_in_parent_axes(joint, &self.c, &mut target.c);
        match joint.axes {
            JointAxes::SignedPermutation { source, sign } => {
                // Entry (a, b) of the joint's axes is the parent's (source[a], source[b]).
                for b in 0..3 {
                    let column = &mut target.b[source[b]];
                    let from = &self.b[b];
                    for a in 0..3 {
                        let entry = component_mut(column, source[a]);
                        *entry = from
                            .component(a)
                            .mul_add(T::splat(sign[a] * sign[b]), *entry);
                    }
                }
            }
            JointAxes::General => {
                let r = &joint.parent_from_joint_rotation;
                // r B: its columns; then (r B) rᵀ: column k is Σ_j (r B)_j r[k][j].
                let rb = [
                    const_mat_mul(r, self.b[0]),
                    const_mat_mul(r, self.b[1]),
                    const_mat_mul(r, self.b[2]),
                ];
                for (k, column) in target.b.iter_mut().enumerate() {
                    let row = r.row(k);
                    *column = rb[2].times_add(
                        T::splat(row.z),
                        rb[1].times_add(T::splat(row.y), rb[0].times_add(T::splat(row.x), *column)),
                    );
                }
            }
        }
    }
}

/// target += r S rᵀ for a symmetric S in the joint's axes (r: joint axes → parent axes).
#[inline(always)]
pub(crate) fn add_sym_in_parent_axes<T: Real>(
    joint: &JointConstants,
    s: &Sym3<T>,
    target: &mut Sym3<T>,
) {
    match joint.axes {
        JointAxes::SignedPermutation { source, sign } => {
            // Axis k of the joint is the parent's axis source[k] times sign[k].
            for a in 0..3 {
                for b in a..3 {
                    let entry = target.get_mut(source[a], source[b]);
                    *entry = s.get(a, b).mul_add(T::splat(sign[a] * sign[b]), *entry);
                }
            }
        }
        JointAxes::General => {
            let r = &joint.parent_from_joint_rotation;
            // r S rᵀ: first r S (full 3 × 3), then its products with r's rows.
            let mut r_s = [[T::ZERO; 3]; 3];
            for (a, row) in r_s.iter_mut().enumerate() {
                for (b, value) in row.iter_mut().enumerate() {
                    *value = s.get(2, b).mul_add(
                        T::splat(r.col(2)[a]),
                        s.get(1, b)
                            .mul_add(T::splat(r.col(1)[a]), s.get(0, b).scale(r.col(0)[a])),
                    );
                }
            }
            for a in 0..3 {
                for b in a..3 {
                    let entry = target.get_mut(a, b);
                    *entry = r_s[a][2].mul_add(
                        T::splat(r.col(2)[b]),
                        r_s[a][1].mul_add(
                            T::splat(r.col(1)[b]),
                            r_s[a][0].mul_add(T::splat(r.col(0)[b]), *entry),
                        ),
                    );
                }
            }
        }
    }
}

#[inline(always)]
fn component_mut<T>(v: &mut V3<T>, k: usize) -> &mut T {
    match k {
        0 => &mut v.x,
        1 => &mut v.y,
        _ => &mut v.z,
    }
}

/// a · b.
#[inline(always)]
pub(crate) fn dot<T: Real>(a: &V3<T>, b: &V3<T>) -> T {
    a.z.mul_add(b.z, a.y.mul_add(b.y, a.x * b.x))
}

/// S v for a symmetric S.
#[inline(always)]
fn sym_vec<T: Real>(s: &Sym3<T>, v: V3<T>) -> V3<T> {
    let [xx, yy, zz, xy, xz, yz] = s.0;
    V3 {
        x: xz.mul_add(v.z, xy.mul_add(v.y, xx * v.x)),
        y: yz.mul_add(v.z, yy.mul_add(v.y, xy * v.x)),
        z: zz.mul_add(v.z, yz.mul_add(v.y, xz * v.x)),
    }
}

/// acc + M v for M given by its columns.
#[inline(always)]
fn mat_vec_add<T: Real>(columns: &[V3<T>; 3], v: V3<T>, acc: V3<T>) -> V3<T> {
    columns[2].times_add(
        v.z,
        columns[1].times_add(v.y, columns[0].times_add(v.x, acc)),
    )
}

/// S −= x yᵀ (S symmetric: x yᵀ must be, as s u uᵀ is).
#[inline(always)]
fn sym_minus_outer<T: Real>(s: &mut Sym3<T>, x: &V3<T>, y: &V3<T>) {
    for a in 0..3 {
        for b in a..3 {
            let entry = s.get_mut(a, b);
            *entry = x.component(a).neg_mul_add(*y.component(b), *entry);
        }
    }
}
