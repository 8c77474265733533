//! A client for the crash tests: connects to `INSTANCE`, submits one gravity batch of `COUNT`
//! configurations of `MODEL`, prints `submitted` once the request is in the server's queue and
//! then waits without ever reading the answer, until it is killed.
//!
//! `crash_client INSTANCE MODEL COUNT`

use std::io::Write;
use std::time::Duration;

use torqued_client::{Client, Operation};

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let [_, instance, model, count] = args.as_slice() else {
        eprintln!("usage: crash_client INSTANCE MODEL COUNT");
        std::process::exit(2);
    };
    let count: usize = count.parse().expect("COUNT is a number");
    let client = Client::connect(instance).expect("connect");
    let handle = client.model(model).expect("model");
    let mut request = handle.batch(Operation::Gravity, count).expect("loan");
    request.values_mut().fill(0.3);
    let pending = request.submit().expect("submit");
    println!("submitted");
    std::io::stdout().flush().expect("stdout");
    std::thread::sleep(Duration::from_secs(600));
    drop(pending);
}
