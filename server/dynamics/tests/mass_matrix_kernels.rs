//! The kernel for chains of up to eight joints (lanes across the joints), in each variant this
//! processor runs (AVX-512, AVX2), gives the body-frame recursion's M to 1e-12 relative:
//! revolute and prismatic joints, skewed joint axes, armature, angles far outside ±π; and it
//! is the kernel taken here for such chains.

mod common;

use torqued_dynamics::algorithm::crba::{
    mass_matrix_by_recursion, mass_matrix_with_chain_kernel, uses_chain_kernel,
};
use torqued_dynamics::model::source::{load_model, LoadOptions};
use torqued_dynamics::simd::{detected_isa, Isa};
use torqued_dynamics::{mass_matrix, Data, Model};

fn models() -> Vec<Model> {
    let mut models: Vec<Model> = ["panda", "ur5", "puma560", "double_pendulum"]
        .iter()
        .map(|name| load_model(name, LoadOptions::default()).unwrap())
        .collect();
    let mut with_rotors = common::nonphysical_allowed();
    with_rotors.build.armature = true;
    let puma = common::load_file("dh_puma560_mdh.json", with_rotors);
    assert!(puma.has_armature());
    models.push(puma);
    models.push(common::load_file(
        "dh_stanford_std.json",
        common::nonphysical_allowed(),
    ));
    models.push(common::skewed_chain());
    models
}

#[test]
fn chain_kernel_matches_the_body_frame_recursion() {
    let variants: Vec<Isa> = [Isa::Avx512, Isa::Avx2]
        .into_iter()
        .filter(|isa| isa.supported())
        .collect();
    for model in models() {
        let n = model.dof();
        let mut data = Data::new(&model);
        let mut checked = nalgebra::DMatrix::zeros(n, n);
        let mut fast = vec![f64::NAN; n * n];
        let mut reference = vec![0.0; n * n];
        for k in 0..200 {
            // Angles up to ±60 rad (and slides up to ±0.6 m on prismatic joints' scale).
            let scale = if k % 10 == 0 { 60.0 } else { 3.0 };
            let q: Vec<f64> = (0..n)
                .map(|i| {
                    scale * ((k * 13 + i * 7) as f64 * 0.61).sin()
                        / if k % 2 == 0 { 1.0 } else { 5.0 }
                })
                .collect();
            mass_matrix_by_recursion(&model, &mut data, &q, &mut reference);
            let norm = reference.iter().fold(0.0f64, |m, v| m.max(v.abs()));
            let compare = |what: &str, values: &[f64]| {
                for (i, (a, b)) in values.iter().zip(&reference).enumerate() {
                    assert!(
                        (a - b).abs() <= 1e-12 * norm,
                        "{} ({what}): M[{}][{}] = {a} against {b} at q = {q:?}",
                        model.name(),
                        i / n,
                        i % n
                    );
                }
            };
            // The checked entry point, whichever kernel it takes here.
            mass_matrix(&model, &mut data, &q, &mut checked).unwrap();
            compare("mass_matrix", checked.as_slice());
            for &isa in &variants {
                fast.fill(f64::NAN);
                assert!(mass_matrix_with_chain_kernel(&model, isa, &q, &mut fast));
                compare(isa.name(), &fast);
            }
        }
    }
    if variants.is_empty() {
        eprintln!("neither AVX-512 nor AVX2 here: only the body-frame recursion was run");
    }
}

#[test]
fn chain_kernel_is_taken_for_short_chains_with_avx2_or_avx512() {
    let vectors = matches!(detected_isa(), Isa::Avx512 | Isa::Avx2);
    for model in models() {
        assert_eq!(uses_chain_kernel(&model), vectors, "{}", model.name());
        let mut out = vec![0.0; model.dof() * model.dof()];
        let q = vec![0.1; model.dof()];
        assert!(!mass_matrix_with_chain_kernel(
            &model,
            Isa::Portable,
            &q,
            &mut out
        ));
    }
    for tree in ["solo12", "chain17"] {
        let model = load_model(tree, LoadOptions::default()).unwrap();
        assert!(!uses_chain_kernel(&model), "{tree}");
        let mut out = vec![0.0; model.dof() * model.dof()];
        let q = vec![0.1; model.dof()];
        for isa in [Isa::Avx512, Isa::Avx2] {
            assert!(
                !mass_matrix_with_chain_kernel(&model, isa, &q, &mut out),
                "{tree}"
            );
        }
    }
    if !vectors {
        eprintln!("neither AVX-512 nor AVX2 here: the chain kernel was not run");
    }
}
