//! The hot paths never touch the heap: a counting global allocator sees zero allocations
//! while the kernels and the worker pool run on preallocated workspaces.
//! (Its own test binary, so no other test's allocations are counted.)

use std::sync::Arc;

use torqued_dynamics::inputs::random_wire_batch;
use torqued_dynamics::model::source::{load_model, LoadOptions};
use torqued_dynamics::Operation;
use torqued_dynamics::{gravity, rnea, Data};
use torqued_dynamics::{BatchEngine, KernelChoice};
use torqued_tests::CountingAllocator;

#[global_allocator]
static GLOBAL: CountingAllocator = CountingAllocator;

fn allocations_during(f: impl FnOnce()) -> usize {
    CountingAllocator::during(f)
}

#[test]
fn kernels_and_pool_do_not_allocate() {
    for name in ["panda", "solo12", "puma560"] {
        let model = Arc::new(load_model(name, LoadOptions::default()).unwrap());
        let n = model.dof();
        let wire = random_wire_batch(&model, Operation::InverseDynamics, 256, 7);
        let gravity_wire = random_wire_batch(&model, Operation::Gravity, 256, 8);
        // Every other operation, with its own input and output sizes.
        let others: Vec<(Operation, Vec<f64>, Vec<f64>)> = [
            Operation::MassMatrix,
            Operation::NonlinearEffects,
            Operation::ForwardDynamics,
        ]
        .into_iter()
        .map(|op| {
            (
                op,
                random_wire_batch(&model, op, 256, 9),
                vec![0.0; 256 * op.output_stride(n)],
            )
        })
        .collect();
        let mut others = others;
        // A wrench on the last link and friction switched on: the loaded paths too.
        let mut loads = torqued_dynamics::loads::Loads::default();
        loads.friction = torqued_dynamics::loads::FrictionSwitch::On;
        loads
            .add_link_wrench(
                &model,
                model.link_names().len() - 1,
                glam::DVec3::new(1.0, -2.0, 3.0),
                glam::DVec3::new(0.1, 0.2, -0.3),
            )
            .unwrap();
        let mut data = Data::new(&model);
        let mut tau = vec![0.0; n];
        let mut out = vec![0.0; 256 * n];
        let mut engines: Vec<BatchEngine> = [1, 2]
            .iter()
            .flat_map(|&t| {
                [KernelChoice::Scalar, KernelChoice::Auto]
                    .map(|k| BatchEngine::new(model.clone(), t, k))
            })
            .collect();
        // Warm-up: first use of channels and thread-locals may allocate once.
        for engine in &mut engines {
            for _ in 0..4 {
                engine.evaluate(Operation::InverseDynamics, &wire, &mut out);
                engine.evaluate(Operation::Gravity, &gravity_wire, &mut out);
                for (op, input, output) in &mut others {
                    engine.evaluate(*op, input, output);
                    engine.evaluate_loaded(*op, &loads, input, output);
                }
            }
        }
        let count = allocations_during(|| {
            for k in 0..64 {
                let c = &wire[k * 3 * n..(k + 1) * 3 * n];
                rnea(
                    &model,
                    &mut data,
                    &c[..n],
                    &c[n..2 * n],
                    &c[2 * n..],
                    &mut tau,
                )
                .unwrap();
                gravity(
                    &model,
                    &mut data,
                    &gravity_wire[k * n..(k + 1) * n],
                    &mut tau,
                )
                .unwrap();
            }
            for engine in &mut engines {
                for _ in 0..16 {
                    engine.evaluate(Operation::InverseDynamics, &wire, &mut out);
                    engine.evaluate(Operation::Gravity, &gravity_wire, &mut out);
                    for (op, input, output) in &mut others {
                        engine.evaluate(*op, input, output);
                        engine.evaluate_loaded(*op, &loads, input, output);
                    }
                }
            }
        });
        assert_eq!(count, 0, "{name}: {count} heap allocations on the hot path");
    }
}
