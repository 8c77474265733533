//! Kernel benchmarks: one configuration at a time, single thread, varied inputs.
//! `cargo bench -p torqued-server --bench kernels`

use criterion::{black_box, criterion_group, criterion_main, Criterion};
use torqued_server::dynamics::gravity::gravity_unchecked;
use torqued_server::dynamics::rnea::rnea_unchecked;
use torqued_server::model::source::{load_model, LoadOptions};
use torqued_server::Data;

/// Deterministic pseudo-random inputs in [-1, 1) (splitmix64).
fn inputs(count: usize, seed: u64) -> Vec<f64> {
    let mut state = seed;
    (0..count)
        .map(|_| {
            state = state.wrapping_add(0x9E37_79B9_7F4A_7C15);
            let mut z = state;
            z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
            z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
            z ^= z >> 31;
            (z >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
        })
        .collect()
}

fn single_configuration(c: &mut Criterion) {
    const SETS: usize = 256;
    for name in ["panda", "ur5", "solo12", "puma560"] {
        let model = load_model(name, LoadOptions::default()).unwrap();
        let n = model.dof;
        let q = inputs(SETS * n, 1);
        let qd = inputs(SETS * n, 2);
        let qdd = inputs(SETS * n, 3);
        let mut data = Data::new(&model);
        let mut tau = vec![0.0; n];
        let mut k = 0usize;
        c.bench_function(&format!("rnea/{name}"), |b| {
            b.iter(|| {
                k = (k + 1) % SETS;
                let r = k * n..(k + 1) * n;
                rnea_unchecked(
                    &model,
                    &mut data,
                    &q[r.clone()],
                    &qd[r.clone()],
                    &qdd[r],
                    &mut tau,
                );
                black_box(&tau);
            })
        });
        c.bench_function(&format!("gravity/{name}"), |b| {
            b.iter(|| {
                k = (k + 1) % SETS;
                gravity_unchecked(&model, &mut data, &q[k * n..(k + 1) * n], &mut tau);
                black_box(&tau);
            })
        });
    }
}

criterion_group!(benches, single_configuration);
criterion_main!(benches);
