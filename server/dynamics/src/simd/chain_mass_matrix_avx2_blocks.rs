//! M(q) of a chain for a block of configurations (one per lane) on AVX2, with the body frames
//! re-chosen so that every joint is the same three cheap steps.
//!
//! A joint's constant rotation splits as Rz(α) Rx(β) Rz(γ) (z-x-z angles). Rz(γ) turns about
//! the joint's own axis, so it joins the joint's turn by q; Rz(α) turns about the parent's
//! axis, so the parent's frame can be turned by α about its own z without changing anything M
//! depends on (its joint axis stays z). In those frames child → parent is always: a turn about
//! z by q plus a constant, a constant tilt Rx(β) (none, a quarter turn, or general), and a
//! shift by a constant lever (plus q along the tilted z for a prismatic joint): the
//! modified Denavit–Hartenberg form, found for any chain.
//!
//! The recursion is the lane CRBA's (composites carried to the parent, each joint's wrench
//! carried to the root), written with the intrinsics on one 256-bit register per value (four
//! configurations; a block's eight lanes are two passes), so that a composite and a wrench
//! stay in registers instead of going through the workspace as pairs of registers.

#![cfg(target_arch = "x86_64")]

use std::arch::x86_64::*;

use glam::{DMat3, DVec3};

use super::data::{CosSin, SimdData};
use super::lanes::Lanes;
use crate::model::{JointConstants, Motion};

/// The constant rotation Rx(β) between a joint's parent axis and its own.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Tilt {
    /// β = 0: the axes are parallel.
    None,
    /// β = 90°: (x, y, z) ↦ (x, −z, y).
    Quarter,
    /// Any other β, with cos β, sin β, cos 2β and sin 2β.
    General([f64; 4]),
}

/// Joint i of the chain: how body i's (re-chosen) frame sits in body i − 1's, and what body
/// i − 1 adds to the composite carried into it.
#[derive(Debug, Clone)]
struct Step {
    revolute: bool,
    /// cos and sin of the constant turn about z: added to q (revolute) or the whole turn
    /// (prismatic); `None` for no turn.
    turn_offset: Option<[f64; 2]>,
    tilt: Tilt,
    /// The origin of body i's frame in body i − 1's (m), at q = 0 for a prismatic joint.
    lever: [f64; 3],
    /// Where a prismatic joint moves that origin per unit q: the tilted z axis.
    slide: [f64; 3],
    /// Mass of body i and everything it carries (kg).
    composite_mass: f64,
    /// Body i − 1's rotational inertia about its origin (xx, yy, zz, xy, xz, yz), plus for a
    /// revolute joint the constant part of the shift by the lever: m (|p|² E − p pᵀ).
    parent_inertia: [f64; 6],
    /// Body i − 1's first mass moment, plus for a revolute joint m p.
    parent_first_moment: [f64; 3],
    armature: f64,
}

/// What the kernel reads of a chain model; built once with the model.
#[derive(Debug, Clone)]
pub struct BlockChainConstants {
    steps: Vec<Step>,
    /// The last body's inertia about its origin and first mass moment, in its frame.
    tip_inertia: [f64; 6],
    tip_first_moment: [f64; 3],
}

/// R = Rz(α) Rx(β) Rz(γ): (cos α, sin α), (cos β, sin β), (cos γ, sin γ), with sin β ≥ 0.
/// α is read from R's third column and γ from what is left once Rz(α) Rx(β) is taken out, so
/// the product reproduces R to rounding even where β is tiny and α poorly defined.
fn z_x_z(r: DMat3) -> ([f64; 2], [f64; 2], [f64; 2]) {
    let axis = r.z_axis;
    let sin_beta = axis.x.hypot(axis.y);
    let cos_beta = axis.z;
    let alpha = if sin_beta == 0.0 {
        [1.0, 0.0]
    } else {
        [-axis.y / sin_beta, axis.x / sin_beta]
    };
    let rest = rot_x(cos_beta, sin_beta).transpose() * rot_z(alpha[0], alpha[1]).transpose() * r;
    let gamma_norm = rest.x_axis.x.hypot(rest.x_axis.y);
    let gamma = [rest.x_axis.x / gamma_norm, rest.x_axis.y / gamma_norm];
    (alpha, [cos_beta, sin_beta], gamma)
}

fn rot_z(cos: f64, sin: f64) -> DMat3 {
    DMat3::from_cols(
        DVec3::new(cos, sin, 0.0),
        DVec3::new(-sin, cos, 0.0),
        DVec3::Z,
    )
}

fn rot_x(cos: f64, sin: f64) -> DMat3 {
    DMat3::from_cols(
        DVec3::X,
        DVec3::new(0.0, cos, sin),
        DVec3::new(0.0, -sin, cos),
    )
}

/// The product of two turns given as (cos, sin).
fn compose(a: [f64; 2], b: [f64; 2]) -> [f64; 2] {
    [a[0] * b[0] - a[1] * b[1], a[1] * b[0] + a[0] * b[1]]
}

/// (xx, yy, zz, xy, xz, yz) of a symmetric matrix.
fn sym(m: DMat3) -> [f64; 6] {
    SYM_ENTRIES.map(|(a, b)| m.col(b)[a])
}

impl BlockChainConstants {
    /// The constants of a chain (every joint's parent is the one before); `None` for a tree.
    pub(crate) fn of(joints: &[JointConstants]) -> Option<BlockChainConstants> {
        let n = joints.len();
        if n == 0 || !joints.iter().enumerate().all(|(i, j)| j.parent_slot == i) {
            return None;
        }
        let angles: Vec<_> = joints
            .iter()
            .map(|j| z_x_z(j.parent_from_joint_rotation))
            .collect();
        // Body i's frame is turned by α of joint i + 1 (the tip's by nothing): its
        // constants in that frame.
        let frame_turn = |i: usize| {
            if i + 1 < n {
                angles[i + 1].0
            } else {
                [1.0, 0.0]
            }
        };
        let body = |i: usize| {
            let [c, s] = frame_turn(i);
            let body_from_frame = rot_z(c, s);
            let j = &joints[i];
            (
                sym(body_from_frame.transpose() * j.inertia_about_origin * body_from_frame),
                (body_from_frame.transpose() * j.mass_com).to_array(),
            )
        };
        let mut composite_mass = vec![0.0; n];
        for i in (0..n).rev() {
            composite_mass[i] = joints[i].mass + composite_mass.get(i + 1).copied().unwrap_or(0.0);
        }
        let steps = (0..n)
            .map(|i| {
                let j = &joints[i];
                let (alpha, [cos_beta, sin_beta], gamma) = angles[i];
                let parent_turn = if i == 0 { [1.0, 0.0] } else { alpha };
                let lever = rot_z(parent_turn[0], parent_turn[1]).transpose()
                    * j.parent_from_joint_translation;
                let turn = compose(gamma, frame_turn(i));
                let tilt = if cos_beta == 1.0 && sin_beta == 0.0 {
                    Tilt::None
                } else if cos_beta == 0.0 && sin_beta == 1.0 {
                    Tilt::Quarter
                } else {
                    let [cos2, sin2] = compose([cos_beta, sin_beta], [cos_beta, sin_beta]);
                    Tilt::General([cos_beta, sin_beta, cos2, sin2])
                };
                let revolute = j.motion == Motion::Revolute;
                let (mut parent_inertia, mut parent_first_moment) = if i == 0 {
                    ([0.0; 6], [0.0; 3])
                } else {
                    body(i - 1)
                };
                let m = composite_mass[i];
                if revolute {
                    let p = lever.to_array();
                    let p_squared = lever.length_squared();
                    for (k, (a, b)) in SYM_ENTRIES.into_iter().enumerate() {
                        let diagonal = if a == b { p_squared } else { 0.0 };
                        parent_inertia[k] += m * (diagonal - p[a] * p[b]);
                    }
                    for a in 0..3 {
                        parent_first_moment[a] += m * p[a];
                    }
                }
                Step {
                    revolute,
                    turn_offset: (turn != [1.0, 0.0]).then_some(turn),
                    tilt,
                    lever: lever.to_array(),
                    slide: [0.0, -sin_beta, cos_beta],
                    composite_mass: m,
                    parent_inertia,
                    parent_first_moment,
                    armature: j.armature,
                }
            })
            .collect();
        let (tip_inertia, tip_first_moment) = body(n - 1);
        Some(BlockChainConstants {
            steps,
            tip_inertia,
            tip_first_moment,
        })
    }

    fn dof(&self) -> usize {
        self.steps.len()
    }
}

/// M(q) for the block in `data.input`, row-major into `data.mass`, for the chain `k` of the
/// block's model. `data.cos_sin` must hold cos q and sin q of every revolute joint (see
/// `InstructionSet::update_cos_sin`).
///
/// # Safety
/// The processor must have AVX2 and FMA.
#[target_feature(enable = "avx2,fma,avx")]
pub(crate) unsafe fn mass_matrix_block(k: &BlockChainConstants, data: &mut SimdData) {
    let n = k.dof();
    assert!(
        data.cos_sin.len() == n
            && data.chain_cos_sin.len() == n
            && data.mass.len() >= n * n
            && data.bodies.len() > n,
        "workspace made for another model"
    );
    for (i, step) in k.steps.iter().enumerate() {
        data.chain_cos_sin[i] = match (step.revolute, step.turn_offset) {
            (true, None) => data.cos_sin[i],
            (true, Some([c, s])) => {
                let CosSin { cos, sin } = data.cos_sin[i];
                CosSin {
                    cos: cos.mul_sub(Lanes::splat(c), sin * Lanes::splat(s)),
                    sin: sin.mul_add(Lanes::splat(c), cos * Lanes::splat(s)),
                }
            }
            (false, offset) => {
                let [c, s] = offset.unwrap_or([1.0, 0.0]);
                CosSin {
                    cos: Lanes::splat(c),
                    sin: Lanes::splat(s),
                }
            }
        };
    }
    for half in [0, 4] {
        composites(k, data, half);
    }
    columns(k, data);
}

#[derive(Clone, Copy)]
struct V3 {
    x: __m256d,
    y: __m256d,
    z: __m256d,
}

/// A symmetric 3 × 3 matrix: xx, yy, zz, xy, xz, yz.
#[derive(Clone, Copy)]
struct Sym([__m256d; 6]);

#[inline]
#[target_feature(enable = "avx")]
fn splat(v: f64) -> __m256d {
    _mm256_set1_pd(v)
}

#[inline]
#[target_feature(enable = "avx")]
fn splat3(v: &[f64; 3]) -> V3 {
    V3 {
        x: splat(v[0]),
        y: splat(v[1]),
        z: splat(v[2]),
    }
}

#[inline]
#[target_feature(enable = "avx")]
fn splat6(v: &[f64; 6]) -> [__m256d; 6] {
    [
        splat(v[0]),
        splat(v[1]),
        splat(v[2]),
        splat(v[3]),
        splat(v[4]),
        splat(v[5]),
    ]
}

#[inline]
#[target_feature(enable = "avx")]
fn neg(v: __m256d) -> __m256d {
    _mm256_xor_pd(v, _mm256_set1_pd(-0.0))
}

/// Four lanes of `lanes`, starting at lane `half` (0 or 4).
#[inline]
#[target_feature(enable = "avx")]
fn load(lanes: &Lanes, half: usize) -> __m256d {
    assert!(half <= 4);
    // SAFETY: `Lanes` is eight doubles, so lanes half..half + 4 (half ≤ 4) are inside it; an
    // unaligned load has no alignment requirement (half 0 and 4, the callers', are aligned).
    unsafe { _mm256_loadu_pd(lanes.0.as_ptr().add(half)) }
}

#[inline]
#[target_feature(enable = "avx")]
fn store(lanes: &mut Lanes, half: usize, v: __m256d) {
    assert!(half <= 4);
    // SAFETY: as in `load`.
    unsafe { _mm256_storeu_pd(lanes.0.as_mut_ptr().add(half), v) }
}

/// Rz v: (c x − s y, s x + c y, z).
#[inline]
#[target_feature(enable = "avx,fma")]
fn turn(c: __m256d, s: __m256d, v: V3) -> V3 {
    V3 {
        x: _mm256_fmsub_pd(c, v.x, _mm256_mul_pd(s, v.y)),
        y: _mm256_fmadd_pd(s, v.x, _mm256_mul_pd(c, v.y)),
        z: v.z,
    }
}

/// Rx(β) v.
#[inline]
#[target_feature(enable = "avx,fma")]
fn tilt(t: Tilt, v: V3) -> V3 {
    match t {
        Tilt::None => v,
        Tilt::Quarter => V3 {
            x: v.x,
            y: neg(v.z),
            z: v.y,
        },
        Tilt::General([c, s, ..]) => {
            let (c, s) = (splat(c), splat(s));
            V3 {
                x: v.x,
                y: _mm256_fmsub_pd(c, v.y, _mm256_mul_pd(s, v.z)),
                z: _mm256_fmadd_pd(s, v.y, _mm256_mul_pd(c, v.z)),
            }
        }
    }
}

/// A symmetric matrix turned by an angle (cos c, sin s; cos2, sin2 of twice it) in the plane
/// of two of its axes a and b: its entries aa, bb, ab in that plane turn by twice the angle
/// (through their mean and half difference), ac and bc towards the third axis by the angle.
/// Returns aa, bb, ab, ac, bc.
#[inline]
#[target_feature(enable = "avx,fma")]
fn turn_in_plane(
    [aa, bb, ab, ac, bc]: [__m256d; 5],
    c: __m256d,
    s: __m256d,
    cos2: __m256d,
    sin2: __m256d,
) -> [__m256d; 5] {
    let half = splat(0.5);
    let mean = _mm256_mul_pd(_mm256_add_pd(aa, bb), half);
    let half_difference = _mm256_mul_pd(_mm256_sub_pd(aa, bb), half);
    let along = _mm256_fmsub_pd(half_difference, cos2, _mm256_mul_pd(ab, sin2));
    [
        _mm256_add_pd(mean, along),
        _mm256_sub_pd(mean, along),
        _mm256_fmadd_pd(half_difference, sin2, _mm256_mul_pd(ab, cos2)),
        _mm256_fmsub_pd(ac, c, _mm256_mul_pd(bc, s)),
        _mm256_fmadd_pd(ac, s, _mm256_mul_pd(bc, c)),
    ]
}

/// Rz S Rzᵀ: the xy plane turns.
#[inline]
#[target_feature(enable = "avx,fma")]
fn turn_sym(c: __m256d, s: __m256d, m: Sym) -> Sym {
    let [xx, yy, zz, xy, xz, yz] = m.0;
    let cos2 = _mm256_fmsub_pd(c, c, _mm256_mul_pd(s, s));
    let sin2 = _mm256_mul_pd(_mm256_add_pd(c, c), s);
    let [xx, yy, xy, xz, yz] = turn_in_plane([xx, yy, xy, xz, yz], c, s, cos2, sin2);
    Sym([xx, yy, zz, xy, xz, yz])
}

/// Rx(β) S Rx(β)ᵀ: the yz plane turns.
#[inline]
#[target_feature(enable = "avx,fma")]
fn tilt_sym(t: Tilt, m: Sym) -> Sym {
    let [xx, yy, zz, xy, xz, yz] = m.0;
    match t {
        Tilt::None => m,
        Tilt::Quarter => Sym([xx, zz, yy, neg(xz), xy, neg(yz)]),
        Tilt::General([c, s, cos2, sin2]) => {
            let [yy, zz, yz, xy, xz] = turn_in_plane(
                [yy, zz, yz, xy, xz],
                splat(c),
                splat(s),
                splat(cos2),
                splat(sin2),
            );
            Sym([xx, yy, zz, xy, xz, yz])
        }
    }
}

/// a × b.
#[inline]
#[target_feature(enable = "avx,fma")]
fn cross(a: V3, b: V3) -> V3 {
    V3 {
        x: _mm256_fmsub_pd(a.y, b.z, _mm256_mul_pd(a.z, b.y)),
        y: _mm256_fmsub_pd(a.z, b.x, _mm256_mul_pd(a.x, b.z)),
        z: _mm256_fmsub_pd(a.x, b.y, _mm256_mul_pd(a.y, b.x)),
    }
}

/// Body i's origin in body i − 1's frame.
#[inline]
#[target_feature(enable = "avx,fma")]
fn lever(step: &Step, q: __m256d) -> V3 {
    let p = splat3(&step.lever);
    if step.revolute {
        p
    } else {
        V3 {
            x: p.x,
            y: _mm256_fmadd_pd(splat(step.slide[1]), q, p.y),
            z: _mm256_fmadd_pd(splat(step.slide[2]), q, p.z),
        }
    }
}

/// cos and sin of joint j's turn, lanes `half..half + 4`.
#[inline]
#[target_feature(enable = "avx")]
fn turn_of(data: &SimdData, j: usize, half: usize) -> (__m256d, __m256d) {
    let t = &data.chain_cos_sin[j];
    (load(&t.cos, half), load(&t.sin, half))
}

#[inline]
#[target_feature(enable = "avx")]
fn load3(v: &crate::vec3::V3, half: usize) -> V3 {
    V3 {
        x: load(&v.x, half),
        y: load(&v.y, half),
        z: load(&v.z, half),
    }
}

#[inline]
#[target_feature(enable = "avx")]
fn store3(v: &mut crate::vec3::V3, half: usize, x: V3) {
    store(&mut v.x, half, x.x);
    store(&mut v.y, half, x.y);
    store(&mut v.z, half, x.z);
}

/// The composites from the tip to the root, lanes `half..half + 4`: for each joint i, M[i][i]
/// and the wrench F_i (force, moment about body i's origin) that gives the composite the
/// joint's unit motion, kept in `data.bodies[i + 1]` (i ≥ 1) for [`columns`].
#[inline]
#[target_feature(enable = "avx2,fma,avx")]
fn composites(k: &BlockChainConstants, data: &mut SimdData, half: usize) {
    let n = k.dof();
    let mut first_moment = splat3(&k.tip_first_moment);
    let mut inertia = Sym(splat6(&k.tip_inertia));
    for i in (0..n).rev() {
        let step = &k.steps[i];
        let [_, _, zz, _, xz, yz] = inertia.0;
        let zero = _mm256_setzero_pd();
        let (force, moment) = if step.revolute {
            (
                V3 {
                    x: neg(first_moment.y),
                    y: first_moment.x,
                    z: zero,
                },
                V3 {
                    x: xz,
                    y: yz,
                    z: zz,
                },
            )
        } else {
            (
                V3 {
                    x: zero,
                    y: zero,
                    z: splat(step.composite_mass),
                },
                V3 {
                    x: first_moment.y,
                    y: neg(first_moment.x),
                    z: zero,
                },
            )
        };
        let diagonal = if step.revolute { moment.z } else { force.z };
        store(
            &mut data.mass[i * n + i],
            half,
            _mm256_add_pd(diagonal, splat(step.armature)),
        );
        if i == 0 {
            // F_0 is carried nowhere: only M[0][0] is needed of body 0's composite.
            break;
        }
        let body = &mut data.bodies[i + 1];
        store3(&mut body.force, half, force);
        store3(&mut body.moment, half, moment);
        // The composite into body i − 1's frame, about its origin, plus body i − 1; the
        // joint's kind and the tilt's picked once per step, so that each step is straight-line
        // code.
        let (c, s) = turn_of(data, i, half);
        let q = load(&data.input[i], half);
        (inertia, first_moment) = if step.revolute {
            carry_composite_tilted::<true>(step, c, s, q, inertia, first_moment)
        } else {
            carry_composite_tilted::<false>(step, c, s, q, inertia, first_moment)
        };
    }
}

/// [`carry_composite`] for the joint's kind (`REVOLUTE` or prismatic) and its tilt's.
#[inline]
#[target_feature(enable = "avx2,fma,avx")]
fn carry_composite_tilted<const REVOLUTE: bool>(
    step: &Step,
    c: __m256d,
    s: __m256d,
    q: __m256d,
    inertia: Sym,
    first_moment: V3,
) -> (Sym, V3) {
    // One instantiation per kind: with the kind a constant, `tilt` and `tilt_sym` reduce to
    // its own operations (none for `Tilt::None`).
    macro_rules! with_tilt {
        ($kind:expr) => {
            carry_composite::<REVOLUTE>(
                step,
                c,
                s,
                q,
                inertia,
                first_moment,
                |v| tilt($kind, v),
                |m| tilt_sym($kind, m),
            )
        };
    }
    match step.tilt {
        Tilt::None => with_tilt!(Tilt::None),
        Tilt::Quarter => with_tilt!(Tilt::Quarter),
        kind => with_tilt!(kind),
    }
}

/// Body i's composite (inertia about its origin, first mass moment, in its frame) carried
/// across joint i into body i − 1's frame and origin, plus body i − 1. `REVOLUTE`: whether
/// the joint is (`step.revolute`); `tilted`, `tilted_sym`: the joint's tilt on a vector and on
/// a symmetric matrix.
#[allow(clippy::too_many_arguments)]
#[inline]
#[target_feature(enable = "avx2,fma,avx")]
fn carry_composite<const REVOLUTE: bool>(
    step: &Step,
    c: __m256d,
    s: __m256d,
    q: __m256d,
    inertia: Sym,
    first_moment: V3,
    tilted: impl Fn(V3) -> V3,
    tilted_sym: impl Fn(Sym) -> Sym,
) -> (Sym, V3) {
    let zero = _mm256_setzero_pd();
    let h = tilted(turn(c, s, first_moment));
    let turned = tilted_sym(turn_sym(c, s, inertia));
    let p = if REVOLUTE {
        splat3(&step.lever)
    } else {
        lever(step, q)
    };
    let mut constant = splat6(&step.parent_inertia);
    let mut carried = splat3(&step.parent_first_moment);
    if !REVOLUTE {
        // The lever moves with q: the mass terms of the shift, m (|p|² E − p pᵀ), and
        // m p are computed here.
        let m = splat(step.composite_mass);
        let squared = _mm256_fmadd_pd(p.x, p.x, _mm256_fmadd_pd(p.y, p.y, _mm256_mul_pd(p.z, p.z)));
        let pa = [p.x, p.y, p.z];
        for (index, (a, b)) in SYM_ENTRIES.into_iter().enumerate() {
            let mut term = neg(_mm256_mul_pd(pa[a], pa[b]));
            if a == b {
                term = _mm256_add_pd(term, squared);
            }
            constant[index] = _mm256_fmadd_pd(m, term, constant[index]);
        }
        carried = V3 {
            x: _mm256_fmadd_pd(m, p.x, carried.x),
            y: _mm256_fmadd_pd(m, p.y, carried.y),
            z: _mm256_fmadd_pd(m, p.z, carried.z),
        };
    }
    // I + K − p hᵀ − h pᵀ + 2 (p · h) E, and h + m p + the parent's first moment.
    let p_dot_h = _mm256_fmadd_pd(p.x, h.x, _mm256_fmadd_pd(p.y, h.y, _mm256_mul_pd(p.z, h.z)));
    let twice = _mm256_add_pd(p_dot_h, p_dot_h);
    let pa = [p.x, p.y, p.z];
    let ha = [h.x, h.y, h.z];
    let mut next = [zero; 6];
    for (index, (a, b)) in SYM_ENTRIES.into_iter().enumerate() {
        let mut value = _mm256_add_pd(turned.0[index], constant[index]);
        if a == b {
            value = _mm256_add_pd(value, twice);
        }
        next[index] = _mm256_fnmadd_pd(ha[a], pa[b], _mm256_fnmadd_pd(pa[a], ha[b], value));
    }
    (
        Sym(next),
        V3 {
            x: _mm256_add_pd(h.x, carried.x),
            y: _mm256_add_pd(h.y, carried.y),
            z: _mm256_add_pd(h.z, carried.z),
        },
    )
}

/// The entries (a, b) of a [`Sym`], in its order.
const SYM_ENTRIES: [(usize, usize); 6] = [(0, 0), (1, 1), (2, 2), (0, 1), (0, 2), (1, 2)];

/// M's off-diagonal entries: every wrench F_i carried down the chain, one joint at a time for
/// all the wrenches that have reached it (independent of each other, so they overlap in the
/// pipelines, where one wrench's walk to the root is a chain of dependent steps), both halves
/// of the block in the same pass.
#[inline]
#[target_feature(enable = "avx2,fma,avx")]
fn columns(k: &BlockChainConstants, data: &mut SimdData) {
    let n = k.dof();
    for j in (2..n).rev() {
        carry_across_joint::<true>(k, data, j);
    }
    if n > 1 {
        // Into body 0: the wrenches go no further.
        carry_across_joint::<false>(k, data, 1);
    }
}

/// [`carry_across`] for joint j, its kind and its tilt's picked once.
#[inline]
#[target_feature(enable = "avx2,fma,avx")]
fn carry_across_joint<const CARRIED_ON: bool>(
    k: &BlockChainConstants,
    data: &mut SimdData,
    j: usize,
) {
    let across = &k.steps[j];
    let halves = [0, 4].map(|half| {
        let (cos, sin) = turn_of(data, j, half);
        HalfStep {
            cos,
            sin,
            lever: lever(across, load(&data.input[j], half)),
        }
    });
    let parent_revolute = k.steps[j - 1].revolute;
    macro_rules! with_tilt {
        ($tilted:expr) => {
            if across.revolute {
                carry_across::<true, CARRIED_ON>(k, data, j, &halves, parent_revolute, $tilted)
            } else {
                carry_across::<false, CARRIED_ON>(k, data, j, &halves, parent_revolute, $tilted)
            }
        };
    }
    match across.tilt {
        Tilt::None => with_tilt!(|v| v),
        Tilt::Quarter => with_tilt!(|v| tilt(Tilt::Quarter, v)),
        kind => with_tilt!(|v| tilt(kind, v)),
    }
}

/// Joint j's turn and lever for four lanes of the block.
struct HalfStep {
    cos: __m256d,
    sin: __m256d,
    lever: V3,
}

/// Every wrench F_i (i ≥ j) across joint j into body j − 1; M[i][j − 1] and M[j − 1][i].
/// `REVOLUTE`: whether joint j is (then both halves have the same lever); `CARRIED_ON`:
/// whether the wrenches are kept for the next joint (j > 1).
#[inline]
#[target_feature(enable = "avx2,fma,avx")]
fn carry_across<const REVOLUTE: bool, const CARRIED_ON: bool>(
    k: &BlockChainConstants,
    data: &mut SimdData,
    j: usize,
    halves: &[HalfStep; 2],
    parent_revolute: bool,
    tilted: impl Fn(V3) -> V3,
) {
    let n = k.dof();
    let column = j - 1;
    // Row j − 1 from column j on, and rows j.. whole: M[j − 1][i] and M[i][j − 1], i = j..n.
    let (above, below) = data.mass[..n * n].split_at_mut(j * n);
    let row_of_parent = &mut above[column * n + j..];
    let rows = below.chunks_exact_mut(n);
    let wrenches = data.bodies[j + 1..=n].iter_mut();
    for ((body, parent_entry), row) in wrenches.zip(row_of_parent).zip(rows) {
        for (step, half) in halves.iter().zip([0, 4]) {
            let lever = if REVOLUTE {
                halves[0].lever
            } else {
                step.lever
            };
            let force = tilted(turn(step.cos, step.sin, load3(&body.force, half)));
            let lever_moment = cross(lever, force);
            let turned = tilted(turn(step.cos, step.sin, load3(&body.moment, half)));
            let moment = V3 {
                x: _mm256_add_pd(turned.x, lever_moment.x),
                y: _mm256_add_pd(turned.y, lever_moment.y),
                z: _mm256_add_pd(turned.z, lever_moment.z),
            };
            if CARRIED_ON {
                store3(&mut body.force, half, force);
                store3(&mut body.moment, half, moment);
            }
            let value = if parent_revolute { moment.z } else { force.z };
            store(parent_entry, half, value);
            store(&mut row[column], half, value);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn rotation(roll: f64, pitch: f64, yaw: f64) -> DMat3 {
        DMat3::from_rotation_z(yaw) * DMat3::from_rotation_y(pitch) * DMat3::from_rotation_x(roll)
    }

    fn reassembled(r: DMat3) -> DMat3 {
        let (alpha, beta, gamma) = z_x_z(r);
        rot_z(alpha[0], alpha[1]) * rot_x(beta[0], beta[1]) * rot_z(gamma[0], gamma[1])
    }

    #[test]
    fn z_x_z_reassembles_the_rotation() {
        let mut cases = vec![DMat3::IDENTITY, rot_x(-1.0, 0.0), rot_z(0.0, 1.0)];
        for k in 0..200 {
            let f = k as f64;
            cases.push(rotation(0.37 * f, -0.91 * f + 0.2, 1.3 * f));
            // Axes nearly parallel: β tiny, α and γ poorly defined one by one.
            cases.push(rotation(1e-9 * f, -3e-10 * f, 0.7 * f));
        }
        for r in cases {
            let error = (reassembled(r) - r).to_cols_array().map(f64::abs);
            let worst = error.iter().fold(0.0f64, |m, v| m.max(*v));
            assert!(worst <= 4e-16, "{r:?}: off by {worst}");
            let (_, [_, sin_beta], _) = z_x_z(r);
            assert!(sin_beta >= 0.0);
        }
    }

    #[test]
    fn quarter_turns_give_exact_angles() {
        // Rx(±90°), as URDF files write them (after snapping).
        for sign in [1.0, -1.0] {
            let r = rot_x(0.0, sign);
            let (alpha, beta, gamma) = z_x_z(r);
            assert_eq!(beta, [0.0, 1.0]);
            assert!(alpha
                .iter()
                .chain(&gamma)
                .all(|v| [0.0, 1.0, -1.0].contains(v)));
            assert_eq!(reassembled(r), r);
        }
    }
}
