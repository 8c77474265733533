//! A client for the crash and flood tests: connects to `INSTANCE`, submits `REQUESTS`
//! (default 1) gravity batches of `COUNT` configurations of `MODEL`, prints `submitted` once
//! they are in the server's queue and then waits without ever reading an answer, until it is
//! killed.
//!
//! `crash_client INSTANCE MODEL COUNT [REQUESTS]`

use std::io::Write;
use std::time::Duration;

use torqued_client::{Client, Operation};

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let (instance, model, count, requests) = match args.as_slice() {
        [_, instance, model, count] => (instance, model, count, "1"),
        [_, instance, model, count, requests] => (instance, model, count, requests.as_str()),
        _ => {
            eprintln!("usage: crash_client INSTANCE MODEL COUNT [REQUESTS]");
            std::process::exit(2);
        }
    };
    let count: usize = count.parse().expect("COUNT is a number");
    let requests: usize = requests.parse().expect("REQUESTS is a number");
    let client = Client::connect(instance).expect("connect");
    let handle = client.model(model).expect("model");
    let mut pending = Vec::new();
    for _ in 0..requests {
        let mut request = handle.batch(Operation::Gravity, count).expect("loan");
        request.values_mut().fill(0.3);
        pending.push(request.submit().expect("submit"));
    }
    println!("submitted");
    std::io::stdout().flush().expect("stdout");
    std::thread::sleep(Duration::from_secs(600));
    drop(pending);
}
