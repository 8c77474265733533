//! The hot paths never touch the heap: a counting global allocator sees zero allocations
//! while the kernels and the worker pool run on preallocated workspaces.
//! (Its own test binary, so no other test's allocations are counted.)

use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Arc;

use torqued_server::batch_json::Op;
use torqued_server::engine::{BatchEngine, KernelChoice};
use torqued_server::inputs::random_wire_batch;
use torqued_server::model::source::{load_model, LoadOptions};
use torqued_server::{gravity, rnea, Data};

struct Counting;

static ALLOCATIONS: AtomicUsize = AtomicUsize::new(0);

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        ALLOCATIONS.fetch_add(1, Ordering::Relaxed);
        // SAFETY: forwarded unchanged to the system allocator.
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: forwarded unchanged to the system allocator.
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        ALLOCATIONS.fetch_add(1, Ordering::Relaxed);
        // SAFETY: forwarded unchanged to the system allocator.
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

fn allocations_during(f: impl FnOnce()) -> usize {
    let before = ALLOCATIONS.load(Ordering::SeqCst);
    f();
    ALLOCATIONS.load(Ordering::SeqCst) - before
}

#[test]
fn kernels_and_pool_do_not_allocate() {
    for name in ["panda", "solo12", "puma560"] {
        let model = Arc::new(load_model(name, LoadOptions::default()).unwrap());
        let n = model.dof;
        let wire = random_wire_batch(&model, Op::Rnea, 256, 7);
        let gravity_wire = random_wire_batch(&model, Op::Gravity, 256, 8);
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
                engine.evaluate(Op::Rnea, &wire, &mut out);
                engine.evaluate(Op::Gravity, &gravity_wire, &mut out);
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
                    engine.evaluate(Op::Rnea, &wire, &mut out);
                    engine.evaluate(Op::Gravity, &gravity_wire, &mut out);
                }
            }
        });
        assert_eq!(count, 0, "{name}: {count} heap allocations on the hot path");
    }
}
