//! Behaviour of the worker pool between batches.

use std::sync::Arc;

use torqued_server::batch_json::Op;
use torqued_server::engine::{BatchEngine, KernelChoice};
use torqued_server::inputs::random_wire_batch;
use torqued_server::model::builtin::builtin;

/// Workers kept busy by batch after batch must not go to sleep in the short gaps between
/// them: each sleep costs a wake-up (tens of microseconds on a virtual machine) at the start
/// of the next batch. A sleep is allowed where the test thread loses its core for a while,
/// hence the margin.
#[test]
fn workers_stay_awake_between_back_to_back_batches() {
    let model = Arc::new(builtin("panda").unwrap().unwrap());
    let count = 4096;
    let input = random_wire_batch(&model, Op::Rnea, count, 3);
    let mut output = vec![0.0; count * model.dof];
    let mut engine = BatchEngine::new(model.clone(), 2, KernelChoice::Simd);
    // Longer than the idle spin of a worker, so that a worker that measured its idle time
    // from the moment it woke up would fall asleep after every batch.
    let batches = 400;
    let before = engine.worker_sleeps();
    for _ in 0..batches {
        assert!(engine.evaluate(Op::Rnea, &input, &mut output));
    }
    let sleeps = engine.worker_sleeps() - before;
    assert!(
        sleeps < batches / 4,
        "workers fell asleep {sleeps} times in {batches} back-to-back batches"
    );
}
