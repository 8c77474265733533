//! M(q) of one configuration of a chain of at most eight joints, the lanes across the joints
//! instead of across configurations (lane i: joint i and its body): eight lanes in one AVX-512
//! register, or in two AVX2 registers.
//!
//! The composite rigid body algorithm in the root frame: every joint's transform at q at
//! once, the poses root_from_joint_i = J_0 ∘ … ∘ J_i as a prefix scan over the lanes (three
//! rounds, each composing every lane with the one 1, 2 and 4 lanes before it), each body's
//! spatial inertia about the root origin in root axes, the composites as sums from each body
//! to the tip (three shifted additions), then each joint's unit motion S_i and the wrench
//! F_i = Ic_i S_i, and M[j][i] = S_j · F_i for j ≤ i. The body-frame recursion's chain of
//! transforms per pair of joints becomes a few dozen independent vector operations.
//!
//! Written with the intrinsics: the portable lane type's element loops are not turned back into
//! vector code reliably in a kernel this size (most of it came out scalar). The algorithm is
//! written once (`chain_kernel!`) over a few vector primitives, which `avx512` implements on
//! one 512-bit register and `avx2` on a pair of 256-bit ones.

#![cfg(target_arch = "x86_64")]

use super::lanes::{Lanes, W};
use super::Isa;
use crate::model::{JointConstants, Motion};

const _: () = assert!(W == 8, "the chain's lanes are eight doubles");

/// What the kernel reads of a chain model, joint i in lane i; lanes past the last joint hold
/// an identity joint with no body. Built once with the model.
#[derive(Debug, Clone)]
pub struct ChainConstants {
    /// `parent_from_joint` at q = 0: rotation entry (a, b) at 3a + b, and its origin.
    rotation: [Lanes; 9],
    translation: [Lanes; 3],
    /// Mass, centre of mass (body axes), inertia about it (xx, yy, zz, xy, xz, yz).
    body: [Lanes; 10],
    /// 1 for a revolute joint, 0 for a prismatic one (or none).
    revolute: Lanes,
    armature: Lanes,
}

impl ChainConstants {
    /// The constants of a chain (every joint's parent is the one before) of at most `W`
    /// joints; `None` for other models.
    pub(crate) fn of(joints: &[JointConstants]) -> Option<ChainConstants> {
        let chain = joints.iter().enumerate().all(|(i, j)| j.parent_slot == i);
        if !chain || joints.len() > W {
            return None;
        }
        let mut c = ChainConstants {
            rotation: [Lanes::ZERO; 9],
            translation: [Lanes::ZERO; 3],
            body: [Lanes::ZERO; 10],
            revolute: Lanes::ZERO,
            armature: Lanes::ZERO,
        };
        for a in 0..3 {
            c.rotation[4 * a] = Lanes::splat(1.0);
        }
        for (l, joint) in joints.iter().enumerate() {
            for a in 0..3 {
                for b in 0..3 {
                    c.rotation[3 * a + b].0[l] = joint.parent_from_joint_rotation.col(b)[a];
                }
                c.translation[a].0[l] = joint.parent_from_joint_translation[a];
                c.body[1 + a].0[l] = joint.com[a];
                for b in a..3 {
                    c.body[4 + super::data::SYM3_INDEX[a][b]].0[l] =
                        joint.inertia_about_com.col(b)[a];
                }
            }
            c.body[0].0[l] = joint.mass;
            c.revolute.0[l] = if joint.motion == Motion::Revolute {
                1.0
            } else {
                0.0
            };
            c.armature.0[l] = joint.armature;
        }
        Some(c)
    }
}

/// The algorithm over the primitives of the module it is expanded in (`V`, `load`,
/// `load_prefix`, `store`, `fma`, `mul`, `fmsub`, `fnmadd`, `add`, `sub`, `splat`, `zero`,
/// `shifted_up`, `sums_to_tip`, `spread`, `lane`, `store_row`), compiled for `$features`.
/// `store_row` may write past row j into row j + 1: the rows are stored in order.
macro_rules! chain_kernel {
    ($features:literal) => {
        #[inline]
        #[target_feature(enable = $features)]
        fn cross(a: &[V; 3], b: &[V; 3]) -> [V; 3] {
            [
                fmsub(a[1], b[2], mul(a[2], b[1])),
                fmsub(a[2], b[0], mul(a[0], b[2])),
                fmsub(a[0], b[1], mul(a[1], b[0])),
            ]
        }

        /// Poses per lane: rotation entry (a, b) at 3a + b, and the origin.
        #[derive(Clone, Copy)]
        struct Poses {
            rotation: [V; 9],
            origin: [V; 3],
        }

        /// `a ∘ b` lane by lane: b's pose seen from a's parent frame.
        #[inline]
        #[target_feature(enable = $features)]
        fn then(a: &Poses, b: &Poses) -> Poses {
            let (ra, rb) = (&a.rotation, &b.rotation);
            let mut rotation = ra.to_owned();
            let mut origin = a.origin;
            for i in 0..3 {
                for j in 0..3 {
                    rotation[3 * i + j] = fma(
                        ra[3 * i + 2],
                        rb[6 + j],
                        fma(ra[3 * i + 1], rb[3 + j], mul(ra[3 * i], rb[j])),
                    );
                }
                origin[i] = fma(
                    ra[3 * i + 2],
                    b.origin[2],
                    fma(
                        ra[3 * i + 1],
                        b.origin[1],
                        fma(ra[3 * i], b.origin[0], a.origin[i]),
                    ),
                );
            }
            Poses { rotation, origin }
        }

        /// Every lane composed with the one S lanes before it (the first S lanes: with the identity).
        #[inline]
        #[target_feature(enable = $features)]
        fn scan_round<const S: usize>(poses: &Poses) -> Poses {
            let (one, zero) = (splat(1.0), zero());
            let mut before = *poses;
            for (k, entry) in before.rotation.iter_mut().enumerate() {
                *entry = shifted_up::<S>(*entry, if k % 4 == 0 { one } else { zero });
            }
            for entry in &mut before.origin {
                *entry = shifted_up::<S>(*entry, zero);
            }
            then(&before, poses)
        }

        /// M(q) row-major into `out` (n · n values, n = `q.len()` ≤ 8, the chain's length).
        #[target_feature(enable = $features)]
        pub(super) fn mass_matrix_chain(k: &ChainConstants, q: &[f64], out: &mut [f64]) {
            let n = q.len();
            assert!(n <= W && out.len() >= n * n);
            // The angles in lanes 0..n, zero past them (a masked load: no library copy).
            let angle = load_prefix(q);
            let mut angles = Lanes::ZERO;
            store(&mut angles, angle);
            let (sin, cos) = lanes_sin_cos(angles);
            let (sin, cos) = (load(&sin), load(&cos));
            let one = splat(1.0);
            let revolute = load(&k.revolute);
            // A prismatic joint (or a lane past the last) does not turn: cos 1, sin 0; it slides q.
            let cos = fma(sub(cos, one), revolute, one);
            let sin = mul(sin, revolute);
            let slide = fnmadd(angle, revolute, angle);
            // parent_from_joint = r0 Rz(q), its origin moved by the slide along r0's z.
            let mut r0 = [one; 9];
            for (value, lanes) in r0.iter_mut().zip(&k.rotation) {
                *value = load(lanes);
            }
            let mut rotation = r0;
            let mut origin = [zero(); 3];
            for a in 0..3 {
                rotation[3 * a] = fma(r0[3 * a], cos, mul(r0[3 * a + 1], sin));
                rotation[3 * a + 1] = fmsub(r0[3 * a + 1], cos, mul(r0[3 * a], sin));
                origin[a] = fma(r0[3 * a + 2], slide, load(&k.translation[a]));
            }
            let mut poses = Poses { rotation, origin };
            poses = scan_round::<1>(&poses);
            poses = scan_round::<2>(&poses);
            poses = scan_round::<4>(&poses);
            let (r, p) = (&poses.rotation, &poses.origin);

            // Each body's spatial inertia about the root origin, in root axes.
            let mut body = [one; 10];
            for (value, lanes) in body.iter_mut().zip(&k.body) {
                *value = load(lanes);
            }
            let mass = body[0];
            let mut com = [mass; 3];
            let mut h = [mass; 3];
            for a in 0..3 {
                com[a] = fma(
                    r[3 * a + 2],
                    body[3],
                    fma(r[3 * a + 1], body[2], fma(r[3 * a], body[1], p[a])),
                );
                h[a] = mul(mass, com[a]);
            }
            // (R I)[a][b], then (R I Rᵀ)[a][b] = Σ_c (R I)[a][c] R[b][c].
            let mut ri = [[mass; 3]; 3];
            for a in 0..3 {
                for b in 0..3 {
                    ri[a][b] = fma(
                        r[3 * a + 2],
                        body[4 + SYM[2][b]],
                        fma(
                            r[3 * a + 1],
                            body[4 + SYM[1][b]],
                            mul(r[3 * a], body[4 + SYM[0][b]]),
                        ),
                    );
                }
            }
            let h_dot_c = fma(h[2], com[2], fma(h[1], com[1], mul(h[0], com[0])));
            // About the origin: + m(|c|² E − c cᵀ) = (h·c) E − h cᵀ; then summed to the tip.
            let mut inertia = [mass; 6];
            for a in 0..3 {
                for b in a..3 {
                    let rotated = fma(
                        ri[a][2],
                        r[3 * b + 2],
                        fma(ri[a][1], r[3 * b + 1], mul(ri[a][0], r[3 * b])),
                    );
                    let mut value = fnmadd(h[a], com[b], rotated);
                    if a == b {
                        value = add(value, h_dot_c);
                    }
                    inertia[SYM[a][b]] = sums_to_tip(value);
                }
            }
            let mass = sums_to_tip(mass);
            for value in &mut h {
                *value = sums_to_tip(*value);
            }

            // Unit motion: revolute ω = z, v = p × z; prismatic ω = 0, v = z.
            let axis = [r[2], r[5], r[8]];
            let p_cross_z = cross(p, &axis);
            let mut omega = axis;
            let mut v = axis;
            for a in 0..3 {
                omega[a] = mul(axis[a], revolute);
                v[a] = fma(sub(p_cross_z[a], axis[a]), revolute, axis[a]);
            }
            // The wrench for it: force m v + ω × h, moment about the origin h × v + I ω.
            let omega_cross_h = cross(&omega, &h);
            let h_cross_v = cross(&h, &v);
            let mut force = v;
            let mut moment = v;
            for a in 0..3 {
                force[a] = fma(mass, v[a], omega_cross_h[a]);
                moment[a] = fma(
                    inertia[SYM[a][2]],
                    omega[2],
                    fma(
                        inertia[SYM[a][1]],
                        omega[1],
                        fma(inertia[SYM[a][0]], omega[0], h_cross_v[a]),
                    ),
                );
            }

            // Row j of M: S_j · F_i for i ≥ j (j is i's ancestor); the entries left of the
            // diagonal are copied from the rows above afterwards (M is symmetric).
            let motion = [omega[0], omega[1], omega[2], v[0], v[1], v[2]];
            let wrench = [
                moment[0], moment[1], moment[2], force[0], force[1], force[2],
            ];
            let armature = load(&k.armature);
            // In a form whose lanes are cheap to broadcast.
            let motion_lanes = [
                spread(motion[0]),
                spread(motion[1]),
                spread(motion[2]),
                spread(motion[3]),
                spread(motion[4]),
                spread(motion[5]),
            ];
            let rows = &mut out[..n * n];
            for j in 0..n {
                let mut s_dot_f = zero();
                for x in 0..6 {
                    s_dot_f = fma(lane(&motion_lanes[x], j), wrench[x], s_dot_f);
                }
                store_row(rows, n, j, s_dot_f, armature);
            }
            // Lanes i < j of row j hold S_j · F_i, which is not M there: M[j][i] = M[i][j].
            for j in 1..n {
                for i in 0..j {
                    rows[j * n + i] = rows[i * n + j];
                }
            }
        }
    };
}

/// M(q) of the chain row-major into `out` (n · n values, n = `q.len()` ≤ 8) with the kernel
/// compiled for `isa`; false, with nothing written, where this processor cannot run it or
/// `isa` is the portable one (the caller then takes the body-frame recursion).
pub(crate) fn mass_matrix_chain_on(
    isa: Isa,
    k: &ChainConstants,
    q: &[f64],
    out: &mut [f64],
) -> bool {
    if !isa.supported() {
        return false;
    }
    match isa {
        // SAFETY: the processor reported AVX-512 F, VL, DQ and FMA (`Isa::supported`), every
        // feature the function is compiled for.
        Isa::Avx512 => unsafe { avx512::mass_matrix_chain(k, q, out) },
        // SAFETY: the processor reported AVX2 and FMA (and so AVX), as above.
        Isa::Avx2 => unsafe { avx2::mass_matrix_chain(k, q, out) },
        Isa::Portable => return false,
    }
    true
}

/// The primitives on one 512-bit register.
mod avx512 {
    use std::arch::x86_64::*;

    use crate::simd::data::SYM3_INDEX as SYM;
    use crate::simd::lanes::{lanes_sin_cos, Lanes, W};

    use super::ChainConstants;

    type V = __m512d;

    #[inline]
    #[target_feature(enable = "avx512f")]
    fn load(l: &Lanes) -> V {
        // SAFETY: `Lanes` is 64 bytes, 64-byte aligned.
        unsafe { _mm512_load_pd(l.0.as_ptr()) }
    }

    /// The n ≤ 8 values of `values` in lanes 0..n, zero in the others.
    #[inline]
    #[target_feature(enable = "avx512f")]
    fn load_prefix(values: &[f64]) -> V {
        let n = values.len();
        assert!(n <= W);
        let mask = ((1u32 << n) - 1) as __mmask8;
        // SAFETY: the mask reads the first n lanes, the n values of `values`; masked-off
        // lanes are not accessed.
        unsafe { _mm512_maskz_loadu_pd(mask, values.as_ptr()) }
    }

    #[inline]
    #[target_feature(enable = "avx512f")]
    fn store(l: &mut Lanes, x: V) {
        // SAFETY: `Lanes` is 64 bytes, 64-byte aligned.
        unsafe { _mm512_store_pd(l.0.as_mut_ptr(), x) }
    }

    #[inline]
    #[target_feature(enable = "avx512f")]
    fn fma(a: V, b: V, c: V) -> V {
        _mm512_fmadd_pd(a, b, c)
    }

    #[inline]
    #[target_feature(enable = "avx512f")]
    fn mul(a: V, b: V) -> V {
        _mm512_mul_pd(a, b)
    }

    /// Lane l gets lane l − S of x; the first S lanes get `fill`.
    #[inline]
    #[target_feature(enable = "avx512f")]
    fn shifted_up<const S: usize>(x: V, fill: V) -> V {
        const { assert!(S == 1 || S == 2 || S == 4, "the scan shifts by 1, 2 and 4") };
        let (x, fill) = (_mm512_castpd_si512(x), _mm512_castpd_si512(fill));
        _mm512_castsi512_pd(match S {
            1 => _mm512_alignr_epi64::<7>(x, fill),
            2 => _mm512_alignr_epi64::<6>(x, fill),
            _ => _mm512_alignr_epi64::<4>(x, fill),
        })
    }

    /// Lane l gets the sum of lanes l.. of x.
    #[inline]
    #[target_feature(enable = "avx512f")]
    fn sums_to_tip(x: V) -> V {
        let zero = _mm512_setzero_si512();
        let cast = _mm512_castpd_si512;
        let x = _mm512_add_pd(
            x,
            _mm512_castsi512_pd(_mm512_alignr_epi64::<1>(zero, cast(x))),
        );
        let x = _mm512_add_pd(
            x,
            _mm512_castsi512_pd(_mm512_alignr_epi64::<2>(zero, cast(x))),
        );
        _mm512_add_pd(
            x,
            _mm512_castsi512_pd(_mm512_alignr_epi64::<4>(zero, cast(x))),
        )
    }

    /// A vector kept for [`lane`]: in its register.
    type Spread = V;

    #[inline]
    #[target_feature(enable = "avx512f")]
    fn spread(x: V) -> Spread {
        x
    }

    /// Lane `l` of x in every lane.
    #[inline]
    #[target_feature(enable = "avx512f")]
    fn lane(x: &Spread, l: usize) -> V {
        _mm512_permutexvar_pd(_mm512_set1_epi64(l as i64), *x)
    }

    #[inline]
    #[target_feature(enable = "avx512f")]
    fn fmsub(a: V, b: V, c: V) -> V {
        _mm512_fmsub_pd(a, b, c)
    }

    /// c − a b.
    #[inline]
    #[target_feature(enable = "avx512f")]
    fn fnmadd(a: V, b: V, c: V) -> V {
        _mm512_fnmadd_pd(a, b, c)
    }

    #[inline]
    #[target_feature(enable = "avx512f")]
    fn add(a: V, b: V) -> V {
        _mm512_add_pd(a, b)
    }

    #[inline]
    #[target_feature(enable = "avx512f")]
    fn sub(a: V, b: V) -> V {
        _mm512_sub_pd(a, b)
    }

    #[inline]
    #[target_feature(enable = "avx512f")]
    fn splat(v: f64) -> V {
        _mm512_set1_pd(v)
    }

    #[inline]
    #[target_feature(enable = "avx512f")]
    fn zero() -> V {
        _mm512_setzero_pd()
    }

    /// Row j of the n × n matrix `rows` (row-major): `values`, the armature added on the
    /// diagonal.
    #[inline]
    #[target_feature(enable = "avx512f")]
    fn store_row(rows: &mut [f64], n: usize, j: usize, values: V, armature: V) {
        assert!(n <= W && rows.len() == n * n);
        let row = &mut rows[j * n..][..n];
        let mask = ((1u32 << n) - 1) as __mmask8;
        let values = _mm512_mask_add_pd(values, (1u32 << j) as __mmask8, values, armature);
        // SAFETY: the mask writes the first n lanes, the n values of `row`.
        unsafe { _mm512_mask_storeu_pd(row.as_mut_ptr(), mask, values) };
    }

    chain_kernel!("avx512f,avx512dq,fma");
}

/// The primitives on a pair of 256-bit registers: lanes 0–3 and 4–7.
mod avx2 {
    use std::arch::x86_64::*;

    use crate::simd::data::SYM3_INDEX as SYM;
    use crate::simd::lanes::{lanes_sin_cos, Lanes, W};

    use super::ChainConstants;

    #[derive(Clone, Copy)]
    struct V {
        lo: __m256d,
        hi: __m256d,
    }

    #[inline]
    #[target_feature(enable = "avx")]
    fn load(l: &Lanes) -> V {
        // SAFETY: `Lanes` is eight doubles aligned to 64 bytes: two aligned 32-byte loads.
        unsafe {
            V {
                lo: _mm256_load_pd(l.0.as_ptr()),
                hi: _mm256_load_pd(l.0.as_ptr().add(4)),
            }
        }
    }

    /// Lane indices 0–3 and 4–7.
    #[inline]
    #[target_feature(enable = "avx")]
    fn lane_indices() -> V {
        V {
            lo: _mm256_set_pd(3.0, 2.0, 1.0, 0.0),
            hi: _mm256_set_pd(7.0, 6.0, 5.0, 4.0),
        }
    }

    /// All bits set in the lanes below n (n ≤ 8), clear above: a mask for `vmaskmovpd`.
    #[inline]
    #[target_feature(enable = "avx")]
    fn lanes_below(n: usize) -> (__m256i, __m256i) {
        let (index, n) = (lane_indices(), _mm256_set1_pd(n as f64));
        (
            _mm256_castpd_si256(_mm256_cmp_pd::<_CMP_LT_OQ>(index.lo, n)),
            _mm256_castpd_si256(_mm256_cmp_pd::<_CMP_LT_OQ>(index.hi, n)),
        )
    }

    /// The n ≤ 8 values of `values` in lanes 0..n, zero in the others.
    #[inline]
    #[target_feature(enable = "avx")]
    fn load_prefix(values: &[f64]) -> V {
        let n = values.len();
        assert!(n <= W);
        let (lo, hi) = lanes_below(n);
        let at = values.as_ptr();
        // SAFETY: `vmaskmovpd` reads only the lanes whose mask is set, the first n values of
        // `values` (the masked-off ones are not accessed and cannot fault); the upper half's
        // address is formed only where `values` reaches past it.
        unsafe {
            V {
                lo: _mm256_maskload_pd(at, lo),
                hi: if n > 4 {
                    _mm256_maskload_pd(at.add(4), hi)
                } else {
                    _mm256_setzero_pd()
                },
            }
        }
    }

    #[inline]
    #[target_feature(enable = "avx")]
    fn store(l: &mut Lanes, x: V) {
        // SAFETY: as in `load`, two aligned 32-byte stores.
        unsafe {
            _mm256_store_pd(l.0.as_mut_ptr(), x.lo);
            _mm256_store_pd(l.0.as_mut_ptr().add(4), x.hi);
        }
    }

    #[inline]
    #[target_feature(enable = "avx,fma")]
    fn fma(a: V, b: V, c: V) -> V {
        V {
            lo: _mm256_fmadd_pd(a.lo, b.lo, c.lo),
            hi: _mm256_fmadd_pd(a.hi, b.hi, c.hi),
        }
    }

    #[inline]
    #[target_feature(enable = "avx,fma")]
    fn fmsub(a: V, b: V, c: V) -> V {
        V {
            lo: _mm256_fmsub_pd(a.lo, b.lo, c.lo),
            hi: _mm256_fmsub_pd(a.hi, b.hi, c.hi),
        }
    }

    /// c − a b.
    #[inline]
    #[target_feature(enable = "avx,fma")]
    fn fnmadd(a: V, b: V, c: V) -> V {
        V {
            lo: _mm256_fnmadd_pd(a.lo, b.lo, c.lo),
            hi: _mm256_fnmadd_pd(a.hi, b.hi, c.hi),
        }
    }

    #[inline]
    #[target_feature(enable = "avx")]
    fn mul(a: V, b: V) -> V {
        V {
            lo: _mm256_mul_pd(a.lo, b.lo),
            hi: _mm256_mul_pd(a.hi, b.hi),
        }
    }

    #[inline]
    #[target_feature(enable = "avx")]
    fn add(a: V, b: V) -> V {
        V {
            lo: _mm256_add_pd(a.lo, b.lo),
            hi: _mm256_add_pd(a.hi, b.hi),
        }
    }

    #[inline]
    #[target_feature(enable = "avx")]
    fn sub(a: V, b: V) -> V {
        V {
            lo: _mm256_sub_pd(a.lo, b.lo),
            hi: _mm256_sub_pd(a.hi, b.hi),
        }
    }

    #[inline]
    #[target_feature(enable = "avx")]
    fn splat(v: f64) -> V {
        V {
            lo: _mm256_set1_pd(v),
            hi: _mm256_set1_pd(v),
        }
    }

    #[inline]
    #[target_feature(enable = "avx")]
    fn zero() -> V {
        splat(0.0)
    }

    /// Lane l gets lane l − S of x; the first S lanes get `fill` (a constant in every lane).
    #[inline]
    #[target_feature(enable = "avx2")]
    fn shifted_up<const S: usize>(x: V, fill: V) -> V {
        const { assert!(S == 1 || S == 2 || S == 4, "the scan shifts by 1, 2 and 4") };
        match S {
            1 => {
                // Each half turned up by one lane; lane 0 of each from below it.
                let lo = _mm256_permute4x64_pd::<0b10_01_00_11>(x.lo);
                let hi = _mm256_permute4x64_pd::<0b10_01_00_11>(x.hi);
                V {
                    lo: _mm256_blend_pd::<0b0001>(lo, fill.lo),
                    hi: _mm256_blend_pd::<0b0001>(hi, lo),
                }
            }
            2 => V {
                lo: _mm256_permute2f128_pd::<0x20>(fill.lo, x.lo),
                hi: _mm256_permute2f128_pd::<0x21>(x.lo, x.hi),
            },
            _ => V {
                lo: fill.lo,
                hi: x.lo,
            },
        }
    }

    /// Lane l gets the sum of lanes l.. of x.
    #[inline]
    #[target_feature(enable = "avx2")]
    fn sums_to_tip(x: V) -> V {
        let zero = _mm256_setzero_pd();
        // Lane l + 1 into lane l.
        let lo = _mm256_permute4x64_pd::<0b00_11_10_01>(x.lo);
        let hi = _mm256_permute4x64_pd::<0b00_11_10_01>(x.hi);
        let x = add(
            x,
            V {
                lo: _mm256_blend_pd::<0b1000>(lo, hi),
                hi: _mm256_blend_pd::<0b1000>(hi, zero),
            },
        );
        // Lane l + 2 into lane l.
        let x = add(
            x,
            V {
                lo: _mm256_permute2f128_pd::<0x21>(x.lo, x.hi),
                hi: _mm256_permute2f128_pd::<0x21>(x.hi, zero),
            },
        );
        // Lane l + 4 into lane l.
        add(x, V { lo: x.hi, hi: zero })
    }

    /// A vector kept for [`lane`]: in memory, where one value broadcasts with one load (a
    /// lane-crossing permute of a register pair would cost more).
    type Spread = Lanes;

    #[inline]
    #[target_feature(enable = "avx")]
    fn spread(x: V) -> Spread {
        let mut lanes = Lanes::ZERO;
        store(&mut lanes, x);
        lanes
    }

    /// Lane `l` of x in every lane.
    #[inline]
    #[target_feature(enable = "avx")]
    fn lane(x: &Spread, l: usize) -> V {
        splat(x.0[l])
    }

    /// Row j of the n × n matrix `rows` (row-major): `values`, the armature added on the
    /// diagonal. Rows whose eight lanes end inside `rows` are stored whole (the lanes past the
    /// row land on the start of row j + 1, which the next row's store overwrites), the others
    /// with masked stores: a full store is cheaper than a masked one, and a masked store for
    /// every row was no faster than a copy through memory (bench/history/journal.md).
    #[inline]
    #[target_feature(enable = "avx")]
    fn store_row(rows: &mut [f64], n: usize, j: usize, values: V, armature: V) {
        assert!(n <= W && rows.len() == n * n);
        let (index, j_lanes) = (lane_indices(), _mm256_set1_pd(j as f64));
        let lo = with_armature(index.lo, j_lanes, values.lo, armature.lo);
        let hi = with_armature(index.hi, j_lanes, values.hi, armature.hi);
        if j * n + W <= rows.len() {
            let at = rows[j * n..][..W].as_mut_ptr();
            // SAFETY: `at` starts eight values of `rows`: two unaligned 32-byte stores.
            unsafe {
                _mm256_storeu_pd(at, lo);
                _mm256_storeu_pd(at.add(4), hi);
            }
        } else {
            store_row_masked(&mut rows[j * n..][..n], lo, hi);
        }
    }

    /// The first `row.len()` ≤ 8 lanes of (lo, hi) into `row`.
    #[inline]
    #[target_feature(enable = "avx")]
    fn store_row_masked(row: &mut [f64], lo: __m256d, hi: __m256d) {
        let n = row.len();
        assert!(n <= W);
        let (lo_mask, hi_mask) = lanes_below(n);
        let at = row.as_mut_ptr();
        // SAFETY: `vmaskmovpd` writes only the lanes whose mask is set, the first n values of
        // `row` (masked-off lanes are not accessed); the upper half's address is formed only
        // where `row` reaches past it.
        unsafe {
            _mm256_maskstore_pd(at, lo_mask, lo);
            if n > 4 {
                _mm256_maskstore_pd(at.add(4), hi_mask, hi);
            }
        }
    }

    /// Four lanes of a row, plus `armature` in lane j.
    #[inline]
    #[target_feature(enable = "avx")]
    fn with_armature(index: __m256d, j: __m256d, values: __m256d, armature: __m256d) -> __m256d {
        let at_j = _mm256_cmp_pd::<_CMP_EQ_OQ>(index, j);
        _mm256_add_pd(values, _mm256_and_pd(at_j, armature))
    }

    chain_kernel!("avx2,fma,avx");
}
