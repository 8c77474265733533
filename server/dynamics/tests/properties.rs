//! Properties of inverse dynamics that hold for any configuration (proptest):
//! τ(q, 0, 0) = g(q); τ is affine in q̈ with a symmetric positive-definite coefficient M(q);
//! splitting a body across a fixed joint changes nothing.

use glam::DVec3;
use proptest::prelude::*;
use torqued_dynamics::model::builtin::chain_description;
use torqued_dynamics::model::description::{Inertial, JointDesc, JointKind, LinkDesc, Transform};
use torqued_dynamics::model::source::{load_model, LoadOptions};
use torqued_dynamics::{gravity, rnea, Data, Model};

fn models() -> Vec<Model> {
    ["panda", "ur5", "solo12", "puma560", "chain9"]
        .iter()
        .map(|name| load_model(name, LoadOptions::default()).unwrap())
        .collect()
}

fn vector(n: usize, range: f64) -> impl Strategy<Value = Vec<f64>> {
    proptest::collection::vec(-range..range, n)
}

fn max_abs(v: &[f64]) -> f64 {
    v.iter().fold(0.0, |m, x| m.max(x.abs()))
}

/// Columns of M from differences of RNEA calls: M e_j = τ(q, q̇, e_j) − τ(q, q̇, 0).
fn mass_matrix_by_differences(model: &Model, q: &[f64], qd: &[f64]) -> Vec<Vec<f64>> {
    let n = model.dof();
    let mut data = Data::new(model);
    let mut bias = vec![0.0; n];
    rnea(model, &mut data, q, qd, &vec![0.0; n], &mut bias).unwrap();
    (0..n)
        .map(|j| {
            let mut unit = vec![0.0; n];
            unit[j] = 1.0;
            let mut tau = vec![0.0; n];
            rnea(model, &mut data, q, qd, &unit, &mut tau).unwrap();
            tau.iter().zip(&bias).map(|(t, b)| t - b).collect()
        })
        .collect()
}

/// Cholesky factorisation succeeds iff the symmetric matrix is positive definite.
fn is_positive_definite(m: &[Vec<f64>]) -> bool {
    let n = m.len();
    let mut l = vec![vec![0.0; n]; n];
    for i in 0..n {
        for j in 0..=i {
            let s: f64 = (0..j).map(|k| l[i][k] * l[j][k]).sum();
            if i == j {
                let d = m[i][i] - s;
                if d <= 0.0 {
                    return false;
                }
                l[i][i] = d.sqrt();
            } else {
                l[i][j] = (m[i][j] - s) / l[j][j];
            }
        }
    }
    true
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(48))]

    #[test]
    fn rnea_at_rest_is_gravity(seed in 0usize..5, q in vector(12, 3.0)) {
        let model = &models()[seed];
        let n = model.dof();
        let mut data = Data::new(model);
        let (mut tau, mut g) = (vec![0.0; n], vec![0.0; n]);
        rnea(model, &mut data, &q[..n], &vec![0.0; n], &vec![0.0; n], &mut tau).unwrap();
        gravity(model, &mut data, &q[..n], &mut g).unwrap();
        for (a, b) in tau.iter().zip(&g) {
            prop_assert!((a - b).abs() <= 1e-12 * (1.0 + max_abs(&g)));
        }
    }

    #[test]
    fn rnea_is_affine_in_acceleration_with_spd_mass_matrix(
        seed in 0usize..5, q in vector(12, 3.0), qd in vector(12, 2.0), qdd in vector(12, 5.0)
    ) {
        let model = &models()[seed];
        let n = model.dof();
        let (q, qd, qdd) = (&q[..n], &qd[..n], &qdd[..n]);
        let m = mass_matrix_by_differences(model, q, qd);
        // Columns: m[j] = M e_j, so M[i][j] = m[j][i].
        let scale = m.iter().map(|c| max_abs(c)).fold(0.0, f64::max);
        for i in 0..n {
            for j in 0..n {
                prop_assert!((m[j][i] - m[i][j]).abs() <= 1e-10 * scale, "M not symmetric");
            }
        }
        prop_assert!(is_positive_definite(&m), "M not positive definite");
        // Affine: τ(q̈) = τ(0) + M q̈.
        let mut data = Data::new(model);
        let (mut tau, mut bias) = (vec![0.0; n], vec![0.0; n]);
        rnea(model, &mut data, q, qd, qdd, &mut tau).unwrap();
        rnea(model, &mut data, q, qd, &vec![0.0; n], &mut bias).unwrap();
        for i in 0..n {
            let predicted = bias[i] + (0..n).map(|j| m[j][i] * qdd[j]).sum::<f64>();
            prop_assert!((tau[i] - predicted).abs() <= 1e-9 * (1.0 + max_abs(&tau)));
        }
    }

    #[test]
    fn splitting_a_body_across_a_fixed_joint_changes_nothing(
        body in 0usize..6,
        xyz in proptest::array::uniform3(-0.3f64..0.3),
        rpy in proptest::array::uniform3(-3.0f64..3.0),
        share in 0.05f64..0.95,
        q in vector(6, 3.0), qd in vector(6, 2.0), qdd in vector(6, 5.0),
    ) {
        let whole = chain_description(6);
        // Link `body + 1` keeps part of its mass; a new link on a fixed joint at an arbitrary
        // pose carries the rest, and the next moving joint hangs off the new link.
        let mut split = whole.clone();
        let link = body + 1;
        let original = whole.links[link].inertial;
        let link_from_piece = torqued_dynamics::model::description::from_xyz_rpy(xyz, rpy);
        // Same centre of mass for both parts, so mass and tensor split in the same ratio.
        let part = |f: f64| Inertial {
            mass: original.mass * f,
            com: original.com,
            inertia_about_com: original.inertia_about_com * f,
        };
        let (kept, moved) = (part(share), part(1.0 - share));
        // Express the moved part in the new link's frame: piece_from_link = inverse(link_from_piece).
        let r_t = link_from_piece.matrix3.transpose();
        let piece_from_link = Transform::from_mat3_translation(r_t, -(r_t * link_from_piece.translation));
        split.links[link].inertial = kept;
        let piece = split.links.len();
        split.links.push(LinkDesc { name: "piece".into(), inertial: moved.transformed(&piece_from_link) });
        split.joints.push(JointDesc {
            armature: 0.0,
            friction: Default::default(),
            name: "weld".into(),
            kind: JointKind::Fixed,
            parent_link: link,
            child_link: piece,
            parent_from_joint: link_from_piece,
            axis: DVec3::Z,
            limits: None,
        });
        if let Some(next) = split.joints.iter_mut().find(|j| j.parent_link == link && j.kind != JointKind::Fixed) {
            next.parent_link = piece;
            next.parent_from_joint = piece_from_link * next.parent_from_joint;
        }
        let a = Model::build(&whole).unwrap();
        let b = Model::build(&split).unwrap();
        prop_assert_eq!(a.dof(), b.dof());
        let (mut da, mut db) = (Data::new(&a), Data::new(&b));
        let (mut ta, mut tb) = (vec![0.0; 6], vec![0.0; 6]);
        rnea(&a, &mut da, &q, &qd, &qdd, &mut ta).unwrap();
        rnea(&b, &mut db, &q, &qd, &qdd, &mut tb).unwrap();
        for i in 0..6 {
            prop_assert!((ta[i] - tb[i]).abs() <= 1e-10 * (1.0 + max_abs(&ta)), "{:?} vs {:?}", ta, tb);
        }
    }
}
