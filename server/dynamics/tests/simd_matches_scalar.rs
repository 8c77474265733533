//! The lane kernels give the scalar kernel's results to 1e-12 relative, for every operation,
//! every joint type, trees and chains, URDF and DH models (one with armature and friction), and
//! any batch size (partial last blocks included), also when the batch is split over worker
//! threads.

mod common;

use std::sync::Arc;

use proptest::prelude::*;
use torqued_dynamics::algorithm::batch::evaluate_scalar;
use torqued_dynamics::inputs::random_wire_batch;
use torqued_dynamics::model::source::{load_model, LoadOptions};
use torqued_dynamics::model::urdf::{parse_urdf, UrdfOptions};
use torqued_dynamics::simd::{evaluate_simd_on, Isa, SimdData};
use torqued_dynamics::Operation;
use torqued_dynamics::{mass_matrix, Data, Model};
use torqued_dynamics::{BatchEngine, KernelChoice};

/// A tree with revolute, continuous, prismatic and fixed joints on skewed axes.
const MIXED_URDF: &str = r#"<robot name="mixed">
  <link name="base"/>
  <link name="slider"><inertial><origin xyz="0.01 0.02 0.03" rpy="0.3 -0.2 0.1"/><mass value="2.0"/>
    <inertia ixx="0.02" ixy="0.001" ixz="-0.002" iyy="0.03" iyz="0.0005" izz="0.015"/></inertial></link>
  <link name="arm"><inertial><origin xyz="0.2 0 0.05" rpy="0 0.4 0"/><mass value="1.5"/>
    <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.04" iyz="0" izz="0.035"/></inertial></link>
  <link name="tool"><inertial><origin xyz="0 0.03 0"/><mass value="0.4"/>
    <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.001" iyz="0" izz="0.002"/></inertial></link>
  <link name="wheel"><inertial><mass value="0.7"/>
    <inertia ixx="0.003" ixy="0" ixz="0" iyy="0.003" iyz="0" izz="0.005"/></inertial></link>
  <link name="telescope"><inertial><origin xyz="0 0 0.1"/><mass value="0.9"/>
    <inertia ixx="0.004" ixy="0" ixz="0" iyy="0.004" iyz="0" izz="0.001"/></inertial></link>
  <joint name="lift" type="prismatic"><parent link="base"/><child link="slider"/>
    <origin xyz="0.1 0 0.2" rpy="0.1 0.2 0.3"/><axis xyz="0.3 -0.5 0.8"/>
    <limit lower="-0.5" upper="0.5" effort="1" velocity="1"/></joint>
  <joint name="shoulder" type="revolute"><parent link="slider"/><child link="arm"/>
    <origin xyz="0 0.1 0.05" rpy="-0.4 0 0.7"/><axis xyz="0 1 0"/>
    <limit lower="-2" upper="2" effort="1" velocity="1"/></joint>
  <joint name="weld" type="fixed"><parent link="arm"/><child link="tool"/>
    <origin xyz="0.4 0 0" rpy="0 0 1.2"/></joint>
  <joint name="spin" type="continuous"><parent link="tool"/><child link="wheel"/>
    <origin xyz="0 0 0.1"/><axis xyz="1 1 0"/></joint>
  <joint name="extend" type="prismatic"><parent link="slider"/><child link="telescope"/>
    <origin xyz="0 -0.1 0" rpy="0 0.5 0"/><axis xyz="0 0 -1"/>
    <limit lower="0" upper="0.3" effort="1" velocity="1"/></joint>
</robot>"#;

fn models() -> Vec<Arc<Model>> {
    let mut models: Vec<Arc<Model>> = [
        "panda",
        "ur5",
        "solo12",
        "puma560",
        "double_pendulum",
        "chain17",
    ]
    .iter()
    .map(|name| Arc::new(load_model(name, LoadOptions::default()).unwrap()))
    .collect();
    let mixed = parse_urdf(MIXED_URDF, UrdfOptions::default()).unwrap();
    models.push(Arc::new(Model::build(&mixed).unwrap()));
    let mut with_rotors = common::nonphysical_allowed();
    with_rotors.build.armature = true;
    with_rotors.build.friction = true;
    let puma = common::load_file("dh_puma560_mdh.json", with_rotors);
    assert!(puma.has_armature() && puma.has_friction());
    models.push(Arc::new(puma));
    // Chains with prismatic joints and frames that are not quarter turns (the mass-matrix
    // kernel for chains re-chooses their frames).
    models.push(Arc::new(common::skewed_chain()));
    models.push(Arc::new(common::load_file(
        "dh_stanford_std.json",
        common::nonphysical_allowed(),
    )));
    // Floating bases: a quadruped, and the mixed tree (prismatic and skewed joints) on one.
    let mut floating = LoadOptions::default();
    floating.build.root_joint = torqued_dynamics::model::RootJoint::FreeFlyer;
    models.push(Arc::new(load_model("solo12", floating).unwrap()));
    // (Its base carries mass: a massless base with a slide beside it would make M singular.)
    let heavy_base = MIXED_URDF.replace(
        r#"<link name="base"/>"#,
        r#"<link name="base"><inertial><origin xyz="0.05 -0.02 0.01"/><mass value="3.0"/>
        <inertia ixx="0.05" ixy="0.002" ixz="0" iyy="0.06" iyz="0.001" izz="0.04"/></inertial></link>"#,
    );
    let heavy_base = parse_urdf(&heavy_base, UrdfOptions::default()).unwrap();
    models.push(Arc::new(
        Model::build_with(&heavy_base, floating.build).unwrap(),
    ));
    models
}

/// The 2-norm condition number of M(q).
fn condition_number(model: &Model, q: &[f64]) -> f64 {
    let n = model.dof();
    let mut m = nalgebra::DMatrix::zeros(n, n);
    mass_matrix(model, &mut Data::new(model), q, &mut m).unwrap();
    let singular = m.singular_values();
    singular.max() / singular.min()
}

fn check(model: &Model, op: Operation, count: usize, seed: u64) -> Result<(), TestCaseError> {
    let n = op.output_stride(model.dof());
    let input = random_wire_batch(model, op, count, seed);
    let mut scalar = vec![0.0; count * n];
    evaluate_scalar(model, &mut Data::new(model), op, &input, &mut scalar);
    let scale = scalar.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    // Every variant this processor can run: the one dispatch picks and the narrower ones a
    // binary may pick on another machine.
    for isa in [Isa::Avx512, Isa::Avx2, Isa::Portable]
        .into_iter()
        .filter(|i| i.supported())
    {
        let mut lanes = vec![f64::NAN; count * n];
        evaluate_simd_on(
            isa,
            model,
            &mut SimdData::new(model),
            op,
            &input,
            &mut lanes,
        );
        for (k, (a, b)) in scalar.chunks(n).zip(lanes.chunks(n)).enumerate() {
            // q̈ = M⁻¹ (τ − nle) magnifies M's rounding by up to M's condition number; the
            // two paths compute M in a different order.
            let magnification = if op == Operation::ForwardDynamics {
                let q = &input[k * model.input_stride(op)..][..model.nq()];
                condition_number(model, q)
            } else {
                1.0
            };
            for j in 0..n {
                prop_assert!(
                    (a[j] - b[j]).abs() <= 1e-12 * scale * magnification,
                    "{} {:?} {:?} count {} config {} dof {}: scalar {} simd {}",
                    model.name(),
                    isa,
                    op,
                    count,
                    k,
                    j,
                    a[j],
                    b[j]
                );
            }
        }
    }
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    #[test]
    fn lanes_match_scalar(which in 0usize..12, count in 1usize..41, seed in 0u64..1000, which_op in 0usize..5) {
        let models = models();
        prop_assert_eq!(models.len(), 12, "the range of `which` must cover every model");
        check(&models[which], Operation::ALL[which_op], count, seed)?;
    }
}

/// Every chain model, M and forward dynamics, full and partial blocks, every variant.
#[test]
fn chains_match_scalar_for_mass_matrix_and_forward_dynamics() {
    let mut chains = 0;
    for model in models() {
        let is_chain = model
            .constants()
            .iter()
            .enumerate()
            .all(|(i, joint)| joint.parent_slot == i);
        if !is_chain {
            continue;
        }
        chains += 1;
        for op in [Operation::MassMatrix, Operation::ForwardDynamics] {
            for (count, seed) in [(1, 1), (8, 2), (13, 3), (40, 4)] {
                check(&model, op, count, seed).unwrap();
            }
        }
    }
    assert_eq!(chains, 8, "panda, ur5, puma560, double_pendulum, chain17, the DH Puma 560, the skewed chain and the DH Stanford arm");
}

#[test]
fn mixed_model_has_every_joint_type() {
    let model = &models()[6];
    assert_eq!(model.dof(), 4, "the fixed joint is merged");
    for count in [1, 7, 8, 9, 100] {
        for (seed, op) in Operation::ALL.into_iter().enumerate() {
            check(model, op, count, seed as u64).unwrap();
        }
    }
}

#[test]
fn split_over_workers_matches_one_thread() {
    for model in models() {
        for op in Operation::ALL {
            let n = op.output_stride(model.dof());
            for count in [1, 63, 64, 129, 1000, 4099] {
                let input = random_wire_batch(&model, op, count, 11);
                let mut one = vec![0.0; count * n];
                let mut two = vec![f64::NAN; count * n];
                BatchEngine::new(model.clone(), 1, KernelChoice::Scalar)
                    .evaluate(op, &input, &mut one);
                BatchEngine::new(model.clone(), 2, KernelChoice::Auto)
                    .evaluate(op, &input, &mut two);
                let scale = one.iter().fold(0.0f64, |m, v| m.max(v.abs()));
                for (k, (a, b)) in one.chunks(n).zip(two.chunks(n)).enumerate() {
                    // As in `check`.
                    let magnification = if op == Operation::ForwardDynamics {
                        let q = &input[k * model.input_stride(op)..][..model.nq()];
                        condition_number(&model, q)
                    } else {
                        1.0
                    };
                    for (a, b) in a.iter().zip(b) {
                        assert!(
                            (a - b).abs() <= 1e-12 * scale * magnification,
                            "{} {op} count {count}",
                            model.name()
                        );
                    }
                }
            }
        }
    }
}

#[test]
fn every_kernel_reports_a_non_finite_input_anywhere_in_the_batch() {
    let models = models();
    let model = &models[5]; // chain17: a configuration spans several transposition groups
    let n = model.dof();
    for op in Operation::ALL {
        let stride = model.input_stride(op);
        for count in [1, 8, 13, 300] {
            let clean = random_wire_batch(model, op, count, 5);
            let mut out = vec![0.0; count * op.output_stride(n)];
            for isa in [Isa::Avx512, Isa::Avx2, Isa::Portable]
                .into_iter()
                .filter(|i| i.supported())
            {
                let mut data = SimdData::new(model);
                assert!(evaluate_simd_on(
                    isa, model, &mut data, op, &clean, &mut out
                ));
                for at in (0..count * stride).step_by(if count > 100 { 101 } else { 7 }) {
                    for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
                        let mut input = clean.clone();
                        input[at] = bad;
                        assert!(
                            !evaluate_simd_on(isa, model, &mut data, op, &input, &mut out),
                            "{isa:?} {op:?} count {count} value {at} = {bad}"
                        );
                    }
                }
            }
            for choice in [KernelChoice::Scalar, KernelChoice::Auto] {
                let mut engine = BatchEngine::new(models[5].clone(), 2, choice);
                assert!(engine.evaluate(op, &clean, &mut out));
                let mut input = clean.clone();
                input[count * stride - 1] = f64::NAN;
                assert!(!engine.evaluate(op, &input, &mut out), "{choice:?} {count}");
            }
        }
    }
}

/// The agreement tests above run every lane variant this processor supports. One it lacks is
/// not tested here, and that is reported as a failure rather than skipped in silence; set
/// `TORQUED_ALLOW_MISSING_ISA=1` to accept a machine without it knowingly.
#[test]
fn every_lane_variant_is_tested_on_this_machine() {
    let missing: Vec<Isa> = [Isa::Avx512, Isa::Avx2, Isa::Portable]
        .into_iter()
        .filter(|i| !i.supported())
        .collect();
    if missing.is_empty() {
        return;
    }
    let message = format!(
        "this processor lacks {missing:?}: those lane kernels are NOT tested on this machine"
    );
    if std::env::var_os("TORQUED_ALLOW_MISSING_ISA").is_some() {
        eprintln!("warning: {message} (accepted by TORQUED_ALLOW_MISSING_ISA)");
    } else {
        panic!("{message}; set TORQUED_ALLOW_MISSING_ISA=1 to accept that knowingly");
    }
}
