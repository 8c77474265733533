//! Kernel benchmarks: one configuration at a time, single thread, varied inputs.
//! `cargo bench -p torqued-dynamics --bench kernels`

use criterion::{black_box, criterion_group, criterion_main, Criterion};
use torqued_dynamics::algorithm::crba::{
    mass_matrix_by_recursion, mass_matrix_with_chain_kernel, uses_chain_kernel,
};
use torqued_dynamics::algorithm::gravity::gravity_unchecked;
use torqued_dynamics::algorithm::rnea::rnea_unchecked;
use torqued_dynamics::inputs::random_wire_batch;
use torqued_dynamics::model::source::{load_model, LoadOptions};
use torqued_dynamics::Data;
use torqued_dynamics::Operation;
use torqued_dynamics::{BatchEngine, KernelChoice};

/// Deterministic pseudo-random inputs in [-1, 1).
fn inputs(count: usize, seed: u64) -> Vec<f64> {
    // One "configuration" of `count` values, each within (-1, 1).
    torqued_dynamics::inputs::random_batch_within(
        &vec![(-1.0, 1.0); count],
        Operation::Gravity,
        1,
        seed,
    )
}

fn single_configuration(c: &mut Criterion) {
    const SETS: usize = 256;
    for name in ["panda", "ur5", "solo12", "puma560"] {
        let model = load_model(name, LoadOptions::default()).unwrap();
        let n = model.dof();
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
        // M by the generic recursion, and by the chain kernel (one joint per lane) where the
        // model is a chain it takes: the measurement that decides whether it stays.
        let mut m = vec![0.0; n * n];
        c.bench_function(&format!("mass_matrix/{name}/recursion"), |b| {
            b.iter(|| {
                k = (k + 1) % SETS;
                mass_matrix_by_recursion(&model, &mut data, &q[k * n..(k + 1) * n], &mut m);
                black_box(&m);
            })
        });
        if uses_chain_kernel(&model) {
            let isa = torqued_dynamics::simd::detected_isa();
            c.bench_function(&format!("mass_matrix/{name}/chain-kernel"), |b| {
                b.iter(|| {
                    k = (k + 1) % SETS;
                    mass_matrix_with_chain_kernel(&model, isa, &q[k * n..(k + 1) * n], &mut m);
                    black_box(&m);
                })
            });
        }
    }
}

/// Batches of 4096 Panda configurations in the wire layout: scalar vs lanes, 1 vs 2 threads.
/// Throughput is reported per configuration.
fn batches(c: &mut Criterion) {
    const COUNT: usize = 4096;
    let model = std::sync::Arc::new(load_model("panda", LoadOptions::default()).unwrap());
    let mut group = c.benchmark_group("batch4096/panda");
    group.throughput(criterion::Throughput::Elements(COUNT as u64));
    for op in [Operation::InverseDynamics, Operation::Gravity] {
        let input = random_wire_batch(&model, op, COUNT, 5);
        let mut output = vec![0.0; COUNT * model.dof()];
        for (kernel, threads) in [
            (KernelChoice::Scalar, 1),
            (KernelChoice::Simd, 1),
            (KernelChoice::Simd, 2),
        ] {
            let mut engine = BatchEngine::new(model.clone(), threads, kernel);
            let name = format!("{}/{:?}/{}t", op.name(), kernel, threads).to_lowercase();
            group.bench_function(name, |b| {
                b.iter(|| {
                    engine.evaluate(op, &input, &mut output);
                    black_box(&output);
                })
            });
        }
    }
    // The layout work alone: wire layout into lanes and back, no dynamics.
    let input = random_wire_batch(&model, Operation::InverseDynamics, COUNT, 5);
    let mut output = vec![0.0; COUNT * model.dof()];
    let mut lanes = torqued_dynamics::simd::SimdData::new(&model);
    group.bench_function("rnea/transpose-only/1t", |b| {
        b.iter(|| {
            torqued_dynamics::simd::transpose_only(
                &model,
                &mut lanes,
                Operation::InverseDynamics,
                &input,
                &mut output,
            );
            black_box(&output);
        })
    });
    group.finish();
}

criterion_group!(benches, single_configuration, batches);
criterion_main!(benches);
