//! The server's request path adds no allocation in steady state. A counting allocator, armed
//! only on the service thread after a warm-up, counts while a client sends requests. iceoryx2
//! 0.10 itself allocates a little per request (a reference-counted state for every loaned
//! response), so each kind of request is compared with the same number of `echo` requests of
//! the same size, which take the same receive/loan/send path with no computation: validation,
//! the kernels and the hand-off to the worker pool must add nothing. (The pool's threads are
//! covered by the engine's allocation test.)

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

use torqued_client::{Client, ModelHandle, Operation, Payload};
use torqued_dynamics::model::source::{load_model, LoadOptions};
use torqued_server::config::{Mode, Settings};
use torqued_server::service::Server;
use torqued_tests::CountingAllocator;

#[global_allocator]
static GLOBAL: CountingAllocator = CountingAllocator;

/// Allocations on the service thread while `f` runs.
fn counted(f: impl FnOnce()) -> usize {
    CountingAllocator::marked_threads_during(f)
}

fn batches(panda: &ModelHandle, operation: Operation, count: usize, times: usize) {
    for _ in 0..times {
        let mut request = panda.batch(operation, count).unwrap();
        request.values_mut().fill(0.25);
        let response = request.send().unwrap();
        assert_eq!(response.count(), count);
    }
}

#[test]
fn answering_requests_does_not_allocate_on_the_service_thread() {
    let instance = torqued_tests::unique_instance("noalloc");
    let settings = Settings {
        models: vec![torqued_server::config::ModelChoice {
            spec: "panda".into(),
            root_joint: None,
        }],
        root_joints: Vec::new(),
        mode: Mode::Spin,
        workers: 2,
        max_batch: 1 << 16,
        capacity: Default::default(),
        load: LoadOptions::default(),
        // Dead-client clean-up (which allocates) must not run during the measurement.
        housekeeping_period: Duration::from_secs(3600),
        pin_cores: false,
        group: None,
        max_shared_memory: torqued_server::config::DEFAULT_MAX_SHARED_MEMORY_MIB << 20,
        realtime_priority: None,
        shared_payloads: false,
        zenoh: None,
    };
    let shutdown = Arc::new(AtomicBool::new(false));
    let stop = shutdown.clone();
    let server_instance = instance.clone();
    // iceoryx2 ports are not Send: the server is built on its own thread.
    let thread = std::thread::spawn(move || {
        let model = Arc::new(load_model("panda", LoadOptions::default()).unwrap());
        let server = Server::new(&server_instance, vec![model], &settings).unwrap();
        CountingAllocator::mark_current_thread();
        server.serve(&stop).unwrap();
    });

    let deadline = Instant::now() + Duration::from_secs(30);
    let client = loop {
        match Client::connect(&instance) {
            Ok(client) => break client,
            Err(e) => {
                assert!(Instant::now() < deadline, "server did not come up: {e}");
                std::thread::sleep(Duration::from_millis(20));
            }
        }
    };
    let panda = client.model("panda").unwrap();
    // A handle with a payload of its own: its requests are evaluated with its own version of
    // the model, which must cost no allocation either.
    let loaded = client.model("panda").unwrap();
    let payload = Payload {
        mass: 2.0,
        com: [0.0, 0.0, 0.1],
        inertia: [0.01, 0.0, 0.0, 0.01, 0.0, 0.005],
    };
    assert_eq!(loaded.set_payload("panda_hand", payload).unwrap(), 1);
    let (q, qd, qdd) = ([0.2; 7], [0.1; 7], [-0.3; 7]);
    let mut tau = [0.0; 7];
    // Warm-up: every path once, so that pools and buffers have their final size.
    for _ in 0..200 {
        for handle in [&panda, &loaded] {
            handle.echo(&q, &mut tau).unwrap();
            handle.inverse_dynamics(&q, &qd, &qdd, &mut tau).unwrap();
            handle.gravity(&q, &mut tau).unwrap();
        }
    }
    for count in [64, 2048] {
        for handle in [&panda, &loaded] {
            batches(handle, Operation::Echo, count, 10);
            batches(handle, Operation::InverseDynamics, count, 10);
        }
    }
    const SINGLES: usize = 2000;
    let echo = counted(|| (0..SINGLES).for_each(|_| panda.echo(&q, &mut tau).unwrap()));
    let rnea = counted(|| {
        (0..SINGLES).for_each(|_| panda.inverse_dynamics(&q, &qd, &qdd, &mut tau).unwrap())
    });
    let gravity = counted(|| (0..SINGLES).for_each(|_| panda.gravity(&q, &mut tau).unwrap()));
    // 64 configurations run on the service thread, 2048 are shared with the pool.
    let echo_small = counted(|| batches(&panda, Operation::Echo, 64, 50));
    let rnea_small = counted(|| batches(&panda, Operation::InverseDynamics, 64, 50));
    let echo_large = counted(|| batches(&panda, Operation::Echo, 2048, 50));
    let rnea_large = counted(|| batches(&panda, Operation::InverseDynamics, 2048, 50));
    let own_echo = counted(|| (0..SINGLES).for_each(|_| loaded.echo(&q, &mut tau).unwrap()));
    let own_rnea = counted(|| {
        (0..SINGLES).for_each(|_| loaded.inverse_dynamics(&q, &qd, &qdd, &mut tau).unwrap())
    });
    let own_echo_large = counted(|| batches(&loaded, Operation::Echo, 2048, 50));
    let own_rnea_large = counted(|| batches(&loaded, Operation::InverseDynamics, 2048, 50));
    assert_eq!(loaded.model_version(), 1);
    eprintln!(
        "service-thread allocations: echo {echo}, rnea {rnea}, gravity {gravity} per {SINGLES} singles; \
         batches of 64: echo {echo_small}, rnea {rnea_small}; of 2048: echo {echo_large}, rnea {rnea_large} per 50; \
         a handle with its own payload: echo {own_echo}, rnea {own_rnea} per {SINGLES} singles, \
         echo {own_echo_large}, rnea {own_rnea_large} per 50 batches of 2048"
    );
    // Everything beyond iceoryx2's own share would be ours, and must be zero.
    assert_eq!(rnea, echo, "inverse dynamics allocates");
    assert_eq!(gravity, echo, "gravity allocates");
    assert_eq!(rnea_small, echo_small, "small batches allocate");
    assert_eq!(rnea_large, echo_large, "pool-shared batches allocate");
    assert_eq!(own_rnea, own_echo, "a handle's own model version allocates");
    assert_eq!(
        own_rnea_large, own_echo_large,
        "pool-shared batches with a handle's own model version allocate"
    );
    shutdown.store(true, Ordering::SeqCst);
    thread.join().unwrap();
    drop((panda, loaded, client));
    // The server ran in this process, whose nodes were still alive when it stopped.
    let removal = torqued_server::leftovers::cleanup(&instance, Duration::from_secs(2)).unwrap();
    assert_eq!(removal.live_nodes, 0, "{removal:?}");
    assert_eq!(torqued_tests::leftovers(&instance), Vec::<String>::new());
}
