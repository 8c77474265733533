//! Behaviour of the worker pool between batches.

use std::sync::Arc;

use torqued_dynamics::inputs::random_wire_batch;
use torqued_dynamics::model::builtin::builtin;
use torqued_dynamics::Operation;
use torqued_dynamics::{BatchEngine, KernelChoice};

/// Workers kept busy by batch after batch must not go to sleep in the short gaps between
/// them: each sleep costs a wake-up (tens of microseconds on a virtual machine) at the start
/// of the next batch. A sleep is allowed where the test thread loses its core for a while,
/// hence the margin.
#[test]
fn workers_stay_awake_between_back_to_back_batches() {
    let model = Arc::new(builtin("panda", Default::default()).unwrap().unwrap());
    let count = 4096;
    let input = random_wire_batch(&model, Operation::InverseDynamics, count, 3);
    let mut output = vec![0.0; count * model.dof()];
    let mut engine = BatchEngine::new(model.clone(), 2, KernelChoice::Simd);
    // Longer than the idle spin of a worker, so that a worker that measured its idle time
    // from the moment it woke up would fall asleep after every batch.
    let batches = 400;
    let before = engine.worker_sleeps();
    for _ in 0..batches {
        assert!(engine.evaluate(Operation::InverseDynamics, &input, &mut output));
    }
    let sleeps = engine.worker_sleeps() - before;
    assert!(
        sleeps < batches / 4,
        "workers fell asleep {sleeps} times in {batches} back-to-back batches"
    );
}

/// Several batches running at once on more threads than there are cores (so that threads
/// are descheduled and others take over their segments): every batch gets exactly its own
/// results, and a non-finite input is reported for its batch only, wherever it lies.
#[test]
fn concurrent_batches_on_many_threads_are_complete_and_separate() {
    use torqued_dynamics::algorithm::batch::evaluate_scalar;
    use torqued_dynamics::pool::Pool;
    use torqued_dynamics::Data;

    let models: Vec<Arc<_>> = ["panda", "chain17", "ur5"]
        .iter()
        .map(|name| Arc::new(builtin(name, Default::default()).unwrap().unwrap()))
        .collect();
    let mut pool = Pool::new(models.clone(), 4, KernelChoice::Auto);
    for round in 0..6u64 {
        // Sizes with uneven and empty segments, and one above the largest claim.
        let sizes = [257usize, 1000, 4099, 300, 2050];
        let batches: Vec<(usize, Vec<f64>)> = sizes
            .iter()
            .enumerate()
            .map(|(k, &count)| {
                let model = k % models.len();
                let mut input = random_wire_batch(
                    &models[model],
                    Operation::InverseDynamics,
                    count,
                    round * 10 + k as u64,
                );
                if (k as u64 + round).is_multiple_of(3) {
                    // Somewhere in a different segment each round.
                    let at = (input.len() / 7) * (round as usize % 7) + k;
                    input[at] = f64::NAN;
                }
                (model, input)
            })
            .collect();
        let mut outputs: Vec<Vec<f64>> = batches
            .iter()
            .zip(sizes)
            .map(|((model, _), count)| vec![f64::NAN; count * models[*model].dof()])
            .collect();
        let tickets: Vec<_> = batches
            .iter()
            .zip(outputs.iter_mut())
            .zip(sizes)
            .map(|(((model, input), output), count)| {
                // SAFETY: inputs and outputs outlive the batches, which are all waited for
                // below before either is touched.
                unsafe {
                    pool.submit(
                        *model,
                        Operation::InverseDynamics,
                        &torqued_dynamics::loads::Loads::NONE,
                        input.as_ptr(),
                        count,
                        output.as_mut_ptr(),
                    )
                    .expect("a free slot")
                }
            })
            .collect();
        while tickets.iter().any(|&t| !pool.is_done(t)) {
            pool.help(64);
        }
        for (k, (((model, input), output), ticket)) in
            batches.iter().zip(&outputs).zip(&tickets).enumerate()
        {
            let finite = input.iter().all(|v| v.is_finite());
            assert_eq!(
                pool.values_finite(*ticket),
                finite,
                "round {round} batch {k}"
            );
            if !finite {
                continue;
            }
            let model = &models[*model];
            let mut expected = vec![0.0; output.len()];
            evaluate_scalar(
                model,
                &mut Data::new(model),
                Operation::InverseDynamics,
                input,
                &mut expected,
            );
            let scale = expected.iter().fold(1.0f64, |m, v| m.max(v.abs()));
            for (i, (a, b)) in expected.iter().zip(output).enumerate() {
                assert!(
                    (a - b).abs() <= 1e-12 * scale,
                    "round {round} batch {k} value {i}: {a} vs {b}"
                );
            }
        }
    }
}

/// Batches of one model evaluated with different versions of it (the model with a payload,
/// given by the caller) side by side: each batch gets its version's results, the pool's own
/// model is unchanged, and a submitted batch keeps its version alive after the caller drops
/// it.
#[test]
fn batches_are_evaluated_with_the_version_given() {
    use std::mem::MaybeUninit;

    use glam::{DMat3, DVec3};
    use torqued_dynamics::algorithm::batch::evaluate_scalar;
    use torqued_dynamics::loads::Loads;
    use torqued_dynamics::model::Inertial;
    use torqued_dynamics::pool::Pool;
    use torqued_dynamics::Data;

    let rigid = Arc::new(builtin("panda", Default::default()).unwrap().unwrap());
    let payload = Inertial {
        mass: 5.0,
        com: DVec3::new(0.0, 0.02, 0.1),
        inertia_about_com: DMat3::from_diagonal(DVec3::new(0.02, 0.02, 0.01)),
    };
    let loaded = Arc::new(rigid.with_payload("panda_hand", Some(payload)).unwrap());
    let mut pool = Pool::new(vec![rigid.clone()], 3, KernelChoice::Auto);
    let op = Operation::Gravity;
    let expected = |model: &torqued_dynamics::model::Model, input: &[f64]| {
        let mut out = vec![0.0; input.len()];
        evaluate_scalar(model, &mut Data::new(model), op, input, &mut out);
        out
    };
    let close = |a: &[f64], b: &[f64], what: &str| {
        let scale = b.iter().fold(1.0f64, |m, v| m.max(v.abs()));
        for (i, (x, y)) in a.iter().zip(b).enumerate() {
            assert!(
                (x - y).abs() <= 1e-12 * scale,
                "{what} value {i}: {x} vs {y}"
            );
        }
    };
    for count in [3usize, 64, 4099] {
        let input = random_wire_batch(&rigid, op, count, count as u64);
        let (want_rigid, want_loaded) = (expected(&rigid, &input), expected(&loaded, &input));
        assert!(want_rigid != want_loaded);
        let mut out = vec![MaybeUninit::new(f64::NAN); want_rigid.len()];
        let read = |out: &[MaybeUninit<f64>]| -> Vec<f64> {
            out.iter().map(|v| unsafe { v.assume_init() }).collect()
        };
        assert!(pool.evaluate_loaded_as(0, Some(&loaded), op, &Loads::NONE, &input, &mut out));
        close(&read(&out), &want_loaded, "evaluate_loaded_as");
        assert!(pool.evaluate_loaded(0, op, &Loads::NONE, &input, &mut out));
        close(&read(&out), &want_rigid, "the pool's own model");
        assert!(pool.evaluate_here_loaded_as(0, Some(&loaded), op, &Loads::NONE, &input, &mut out));
        close(&read(&out), &want_loaded, "evaluate_here_loaded_as");
        // Two batches at once, one per version; the caller's reference to the loaded one
        // dropped while they run.
        let version = Arc::new(rigid.with_payload("panda_hand", Some(payload)).unwrap());
        let mut a = vec![f64::NAN; want_rigid.len()];
        let mut b = vec![f64::NAN; want_rigid.len()];
        // SAFETY: the inputs and outputs outlive the batches, waited for below before any is
        // read.
        let tickets = unsafe {
            [
                pool.submit_as(
                    0,
                    Some(&version),
                    op,
                    &Loads::NONE,
                    input.as_ptr(),
                    count,
                    a.as_mut_ptr(),
                ),
                pool.submit(0, op, &Loads::NONE, input.as_ptr(), count, b.as_mut_ptr()),
            ]
        }
        .map(|t| t.expect("a free slot"));
        let weak = Arc::downgrade(&version);
        drop(version);
        while tickets.iter().any(|&t| !pool.is_done(t)) {
            pool.help(64);
        }
        // The pool let it go once done.
        assert!(weak.upgrade().is_none());
        close(&a, &want_loaded, "submit_as");
        close(&b, &want_rigid, "submit");
    }
    assert!(pool.models()[0].payloads().is_empty());
}
