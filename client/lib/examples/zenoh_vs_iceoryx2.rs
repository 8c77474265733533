//! One configuration's round trip and a batch's throughput over Zenoh (TCP) against iceoryx2,
//! from the same process in the same run: in each round, `--n` inverse-dynamics round trips
//! over iceoryx2 then over Zenoh, then batches of `--batch` configurations back to back for
//! `--seconds` over each. Over Zenoh the batch is split across every server of the endpoints
//! given (`bench/zenoh.sh` runs it with one, two and three servers). The transport's own floor
//! is measured beside them: a bare Zenoh queryable in this process, over its own TCP loopback
//! connection, that answers each query at once with as many bytes as torqued would (no
//! decoding, no computation). One JSON line per round on stdout: p50/p99 in µs,
//! configurations per second, and the floor's round trips.
//!
//! ```sh
//! torqued --instance bench serve --model panda --zenoh-listen tcp/127.0.0.1:7447 &
//! cargo run --profile ci -p torqued-client --features zenoh --example zenoh_vs_iceoryx2 -- \
//!     --instance bench --zenoh tcp/127.0.0.1:7447
//! ```
//!
//! Options: `--instance NAME` (the server of the iceoryx2 side), `--zenoh ENDPOINT`
//! (repeatable), `--model NAME` (default panda), `--n N` (default 5000), `--batch N` (default
//! 4096), `--seconds S` (default 2), `--rounds N` (default 3).

use std::time::{Duration, Instant};

use torqued_client::{Client, ClientOptions, Operation, ZenohClient};

fn main() -> std::process::ExitCode {
    match run() {
        Ok(()) => std::process::ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("zenoh_vs_iceoryx2: {e}");
            std::process::ExitCode::FAILURE
        }
    }
}

struct Args {
    instance: String,
    zenoh: Vec<String>,
    model: String,
    n: usize,
    batch: usize,
    seconds: f64,
    rounds: usize,
}

impl Args {
    fn parse() -> Result<Args, String> {
        let mut args = Args {
            instance: std::env::var("TORQUED_INSTANCE").unwrap_or_else(|_| "torqued".into()),
            zenoh: Vec::new(),
            model: "panda".into(),
            n: 5000,
            batch: 4096,
            seconds: 2.0,
            rounds: 3,
        };
        let mut words = std::env::args().skip(1);
        while let Some(flag) = words.next() {
            let value = words.next().ok_or(format!("{flag} needs a value"))?;
            let number = |v: &str| v.parse::<f64>().map_err(|e| format!("{flag}: {e}"));
            match flag.as_str() {
                "--instance" => args.instance = value,
                "--zenoh" => args.zenoh.push(value),
                "--model" => args.model = value,
                "--n" => args.n = number(&value)? as usize,
                "--batch" => args.batch = number(&value)? as usize,
                "--seconds" => args.seconds = number(&value)?,
                "--rounds" => args.rounds = number(&value)? as usize,
                _ => return Err(format!("unknown option {flag}")),
            }
        }
        if args.zenoh.is_empty() {
            return Err("give at least one --zenoh ENDPOINT".into());
        }
        Ok(args)
    }
}

/// A bare Zenoh queryable and a session that asks it, over TCP on loopback: the transport alone.
struct Floor {
    asker: zenoh::Session,
    _queryable: zenoh::query::Queryable<()>,
    _answerer: zenoh::Session,
}

impl Floor {
    fn open() -> Result<Floor, Box<dyn std::error::Error>> {
        use zenoh::Wait;
        let port = std::net::TcpListener::bind("127.0.0.1:0")?
            .local_addr()?
            .port();
        let endpoint = format!("[\"tcp/127.0.0.1:{port}\"]");
        let config = |listen: bool| -> Result<zenoh::Config, Box<dyn std::error::Error>> {
            let mut config = zenoh::Config::default();
            config
                .insert_json5("scouting/multicast/enabled", "false")
                .map_err(|e| e.to_string())?;
            config
                .insert_json5("scouting/gossip/enabled", "false")
                .map_err(|e| e.to_string())?;
            if listen {
                config
                    .insert_json5("listen/endpoints", &endpoint)
                    .map_err(|e| e.to_string())?;
            } else {
                config
                    .insert_json5("listen/endpoints", "[]")
                    .map_err(|e| e.to_string())?;
                config
                    .insert_json5("connect/endpoints", &endpoint)
                    .map_err(|e| e.to_string())?;
            }
            Ok(config)
        };
        let answerer = zenoh::open(config(true)?)
            .wait()
            .map_err(|e| e.to_string())?;
        // The answer's size travels in the query's attachment (8 bytes).
        let queryable = answerer
            .declare_queryable("floor")
            .callback(|query| {
                let len = query
                    .attachment()
                    .and_then(|a| a.to_bytes().as_ref().try_into().ok())
                    .map(u64::from_le_bytes)
                    .unwrap_or(0);
                let _ = query
                    .reply(query.key_expr().clone(), vec![0u8; len as usize])
                    .wait();
            })
            .wait()
            .map_err(|e| e.to_string())?;
        let asker = zenoh::open(config(false)?)
            .wait()
            .map_err(|e| e.to_string())?;
        std::thread::sleep(Duration::from_millis(300));
        Ok(Floor {
            asker,
            _queryable: queryable,
            _answerer: answerer,
        })
    }

    /// The p50 round trip (µs) of `n` queries of `request` bytes answered with `answer` bytes.
    fn round_trip_us(&self, request: usize, answer: usize, n: usize) -> f64 {
        use zenoh::Wait;
        let payload = vec![0u8; request];
        let mut ns = Vec::with_capacity(n);
        for i in 0..n + 20 {
            let t0 = Instant::now();
            let replies = self
                .asker
                .get("floor")
                .payload(payload.clone())
                .attachment((answer as u64).to_le_bytes().to_vec())
                .wait();
            if let Ok(replies) = replies {
                let _ = replies.recv();
            }
            if i >= 20 {
                ns.push(t0.elapsed().as_nanos() as u64);
            }
        }
        percentiles(ns).0
    }
}

/// p50 and p99 of round trips, in µs.
fn percentiles(mut ns: Vec<u64>) -> (f64, f64) {
    ns.sort_unstable();
    let at = |p: f64| ns[((ns.len() - 1) as f64 * p).round() as usize] as f64 / 1e3;
    (at(0.5), at(0.99))
}

/// Configurations as [q | q̇ | q̈] rows, deterministic and within ±2 rad.
fn configurations(count: usize, stride: usize) -> Vec<f64> {
    (0..count * stride)
        .map(|i| ((i as u64 * 2_654_435_761) % 4001) as f64 / 1000.0 - 2.0)
        .collect()
}

fn run() -> Result<(), Box<dyn std::error::Error>> {
    let args = Args::parse()?;
    let options = ClientOptions {
        timeout: Duration::from_secs(30),
        start_wait: Duration::from_secs(10),
        ..ClientOptions::default()
    };
    let local = Client::connect_with(&args.instance, options)?;
    let local = local.model(&args.model)?;
    let fleet = ZenohClient::connect_with(&args.zenoh, "default", options)?;
    let remote = fleet.model(&args.model)?;
    let floor = Floor::open()?;
    let (nq, dof) = (local.nq(), local.dof());
    let stride = nq + 2 * dof;
    let singles = configurations(1024, stride);
    let batch = configurations(args.batch, stride);
    let mut tau = vec![0.0; dof];
    let mut taus = vec![0.0; args.batch * dof];
    for round in 1..=args.rounds {
        let servers = remote.servers().len();
        let timed = |f: &mut dyn FnMut(&[f64]) -> Result<(), torqued_client::ClientError>| {
            let mut ns = Vec::with_capacity(args.n);
            for i in 0..args.n + 200 {
                let c = &singles[(i % 1024) * stride..][..stride];
                let t0 = Instant::now();
                f(c)?;
                if i >= 200 {
                    ns.push(t0.elapsed().as_nanos() as u64);
                }
            }
            Ok::<_, torqued_client::ClientError>(percentiles(ns))
        };
        let iceoryx2 = timed(&mut |c| {
            local.inverse_dynamics(&c[..nq], &c[nq..nq + dof], &c[nq + dof..], &mut tau)
        })?;
        let zenoh = timed(&mut |c| {
            remote.inverse_dynamics(&c[..nq], &c[nq..nq + dof], &c[nq + dof..], &mut tau)
        })?;
        let throughput = |f: &mut dyn FnMut() -> Result<(), torqued_client::ClientError>| {
            f()?; // warm-up
            let start = Instant::now();
            let mut batches = 0usize;
            while start.elapsed().as_secs_f64() < args.seconds {
                f()?;
                batches += 1;
            }
            Ok::<_, torqued_client::ClientError>(
                (batches * args.batch) as f64 / start.elapsed().as_secs_f64(),
            )
        };
        let iceoryx2_rate = throughput(&mut || {
            let mut request = local.batch(Operation::InverseDynamics, args.batch)?;
            request.write_all(&batch)?;
            let response = request.send()?;
            taus.copy_from_slice(response.as_slice());
            Ok(())
        })?;
        let zenoh_rate =
            throughput(&mut || remote.evaluate(Operation::InverseDynamics, &batch, &mut taus))?;
        // The floor: the same bytes each way through a queryable that does nothing.
        let single_floor = floor.round_trip_us(stride * 8, dof * 8, args.n);
        let batch_floor = floor.round_trip_us(args.batch * stride * 8, args.batch * dof * 8, 200);
        println!(
            "{{\"round\": {round}, \"model\": \"{}\", \"zenoh_servers\": {servers}, \
             \"iceoryx2_p50_us\": {:.2}, \"iceoryx2_p99_us\": {:.2}, \"zenoh_p50_us\": {:.2}, \
             \"zenoh_p99_us\": {:.2}, \"batch\": {}, \"iceoryx2_configs_per_s\": {:.0}, \
             \"zenoh_configs_per_s\": {:.0}, \"floor_single_p50_us\": {:.2}, \
             \"floor_batch_p50_us\": {:.1}}}",
            args.model,
            iceoryx2.0,
            iceoryx2.1,
            zenoh.0,
            zenoh.1,
            args.batch,
            iceoryx2_rate,
            zenoh_rate,
            single_floor,
            batch_floor
        );
    }
    Ok(())
}
