//! Helpers for the end-to-end tests: start the real `torqued` binary on a private instance,
//! run `torquectl` as separate client processes, and always clean up.

use std::path::PathBuf;
use std::process::{Child, Command, Output, Stdio};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::{Duration, Instant};

use torqued_client::{Client, ClientOptions};

/// How long a server may take to come up.
pub const START_TIMEOUT: Duration = Duration::from_secs(30);

/// A binary of the workspace, next to the test executable (`target/<profile>/`).
/// `cargo test --workspace` builds them before running any test.
pub fn binary(name: &str) -> PathBuf {
    let exe = std::env::current_exe().expect("test executable path");
    let profile_dir = exe
        .parent()
        .and_then(|deps| deps.parent())
        .expect("target/<profile>/deps layout");
    let path = profile_dir.join(name);
    assert!(
        path.exists(),
        "{} is missing: run the tests with `cargo test --workspace` so the binaries are built",
        path.display()
    );
    path
}

/// A fresh instance name, unique per process and call.
pub fn unique_instance(tag: &str) -> String {
    static NEXT: AtomicUsize = AtomicUsize::new(0);
    format!(
        "e2e_{tag}_{}_{}",
        std::process::id(),
        NEXT.fetch_add(1, Ordering::Relaxed)
    )
}

/// A running `torqued` process; stopped (SIGTERM, then SIGKILL) when dropped.
#[derive(Debug)]
pub struct ServerProcess {
    pub instance: String,
    child: Option<Child>,
}

impl ServerProcess {
    /// Starts `torqued --instance <unique> serve <args>` and waits until it answers. Unless
    /// `args` choose a mode the server runs in wait mode, so that tests running side by side
    /// on a small machine do not each keep a core busy.
    pub fn start(tag: &str, args: &[&str]) -> ServerProcess {
        Self::start_in(
            tag,
            args,
            &std::env::current_dir().expect("current directory"),
        )
    }

    /// [`ServerProcess::start`] with the server's working directory set (model paths in `args`
    /// are relative to it).
    pub fn start_in(tag: &str, args: &[&str], dir: &std::path::Path) -> ServerProcess {
        Self::start_on_in(&unique_instance(tag), args, dir)
    }

    /// [`ServerProcess::start`] on a given instance (a restart on an instance that clients
    /// still use).
    pub fn start_on(instance: &str, args: &[&str]) -> ServerProcess {
        Self::start_on_in(
            instance,
            args,
            &std::env::current_dir().expect("current directory"),
        )
    }

    fn start_on_in(instance: &str, args: &[&str], dir: &std::path::Path) -> ServerProcess {
        let mut args: Vec<&str> = args.to_vec();
        if !args.contains(&"--mode") {
            args.extend(["--mode", "wait"]);
        }
        let instance = instance.to_string();
        let child = Command::new(binary("torqued"))
            .arg("--instance")
            .arg(&instance)
            .arg("serve")
            .args(&args)
            .current_dir(dir)
            .env("RUST_LOG", "warn")
            .stdin(Stdio::null())
            .stdout(Stdio::null())
            .stderr(Stdio::inherit())
            .spawn()
            .expect("spawn torqued");
        let mut server = ServerProcess {
            instance,
            child: Some(child),
        };
        let deadline = Instant::now() + START_TIMEOUT;
        loop {
            if let Some(status) = server.child.as_mut().unwrap().try_wait().unwrap() {
                panic!("torqued exited during start-up: {status}");
            }
            if Client::connect(&server.instance).is_ok() {
                return server;
            }
            assert!(Instant::now() < deadline, "torqued did not come up in time");
            std::thread::sleep(Duration::from_millis(50));
        }
    }

    /// [`ServerProcess::start`] with extra environment variables for the server (such as
    /// `XDG_RUNTIME_DIR`, which moves the instance's root directory; see [`set_env`]). Whether it is up is asked
    /// by `torquectl models` run with the same variables, since this process's own environment
    /// may differ.
    pub fn start_with_env(tag: &str, args: &[&str], env: &[(&str, &str)]) -> ServerProcess {
        let mut args: Vec<&str> = args.to_vec();
        if !args.contains(&"--mode") {
            args.extend(["--mode", "wait"]);
        }
        let instance = unique_instance(tag);
        let mut command = Command::new(binary("torqued"));
        command
            .arg("--instance")
            .arg(&instance)
            .arg("serve")
            .args(&args)
            .env("RUST_LOG", "warn")
            .stdin(Stdio::null())
            .stdout(Stdio::null())
            .stderr(Stdio::inherit());
        set_env(&mut command, env);
        let child = command.spawn().expect("spawn torqued");
        let mut server = ServerProcess {
            instance,
            child: Some(child),
        };
        let deadline = Instant::now() + START_TIMEOUT;
        loop {
            if let Some(status) = server.child.as_mut().unwrap().try_wait().unwrap() {
                panic!("torqued exited during start-up: {status}");
            }
            let probe = run_torquectl_with_env(&server.instance, &["models"], env);
            if probe.status.success() {
                return server;
            }
            assert!(Instant::now() < deadline, "torqued did not come up in time");
            std::thread::sleep(Duration::from_millis(50));
        }
    }

    /// The server's resident set size in KiB (`VmRSS`), if it is running.
    pub fn rss_kib(&self) -> Option<u64> {
        let status = std::fs::read_to_string(format!("/proc/{}/status", self.pid())).ok()?;
        status
            .lines()
            .find_map(|line| line.strip_prefix("VmRSS:"))
            .and_then(|v| v.trim().trim_end_matches("kB").trim().parse().ok())
    }

    pub fn pid(&self) -> u32 {
        self.child.as_ref().expect("running").id()
    }

    pub fn client(&self) -> Client {
        Client::connect_with(
            &self.instance,
            ClientOptions {
                timeout: Duration::from_secs(60),
                ..ClientOptions::default()
            },
        )
        .expect("connect to test server")
    }

    /// Runs `torquectl --instance <ours> <args>` as a separate process.
    pub fn torquectl(&self, args: &[&str], stdin: Option<&str>) -> Output {
        run_torquectl(&self.instance, args, stdin)
    }

    /// Sends a signal and waits (bounded) for the exit status.
    pub fn stop_with(&mut self, signal: &str) -> Option<std::process::ExitStatus> {
        let mut child = self.child.take()?;
        let _ = Command::new("kill")
            .arg(format!("-{signal}"))
            .arg(child.id().to_string())
            .status();
        let deadline = Instant::now() + Duration::from_secs(10);
        while Instant::now() < deadline {
            if let Ok(Some(status)) = child.try_wait() {
                return Some(status);
            }
            std::thread::sleep(Duration::from_millis(20));
        }
        let _ = child.kill();
        let _ = child.wait();
        None
    }
}

impl Drop for ServerProcess {
    /// Stops the server and removes whatever the instance left (a server or clients killed by
    /// the test leave files that a clean exit does not find ownerless): every test leaves
    /// nothing behind.
    fn drop(&mut self) {
        self.stop_with("TERM");
        let _ = Command::new(binary("torqued"))
            .args(["--instance", &self.instance, "cleanup"])
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .status();
    }
}

/// What an instance has left on disk: its root directory (if it exists) and its files in
/// /dev/shm. Empty once a server exited cleanly with no client left, or `torqued cleanup` ran.
pub fn leftovers(instance: &str) -> Vec<String> {
    let mut left = Vec::new();
    let root = torqued_shared::services::root_dir(instance);
    if std::fs::symlink_metadata(&root).is_ok() {
        left.push(root);
    }
    if let Ok(entries) = std::fs::read_dir(torqued_shared::services::SHM_DIR) {
        for entry in entries.flatten() {
            let name = entry.file_name().to_string_lossy().into_owned();
            if torqued_shared::services::instance_file_tail(instance, &name).is_some() {
                left.push(format!("{}/{name}", torqued_shared::services::SHM_DIR));
            }
        }
    }
    left
}

/// Runs torquectl with a bounded wait.
pub fn run_torquectl(instance: &str, args: &[&str], stdin: Option<&str>) -> Output {
    let mut full = vec!["--instance", instance, "--timeout", "60"];
    full.extend_from_slice(args);
    run_binary("torquectl", &full, stdin)
}

/// [`run_torquectl`] (no standard input) with extra environment variables ([`set_env`]).
pub fn run_torquectl_with_env(instance: &str, args: &[&str], env: &[(&str, &str)]) -> Output {
    let mut command = Command::new(binary("torquectl"));
    command
        .args(["--instance", instance, "--timeout", "60"])
        .args(args)
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped());
    set_env(&mut command, env);
    let child = command.spawn().expect("spawn torquectl");
    wait_bounded(child, Duration::from_secs(60))
}

/// Sets `env` on `command`: each variable to its value, or, given an empty value, removed.
pub fn set_env(command: &mut Command, env: &[(&str, &str)]) {
    for (key, value) in env {
        if value.is_empty() {
            command.env_remove(key);
        } else {
            command.env(key, value);
        }
    }
}

/// Runs a binary of the workspace with `args`, feeding it `stdin` if given, with a bounded
/// wait.
pub fn run_binary(name: &str, args: &[&str], stdin: Option<&str>) -> Output {
    use std::io::Write;
    let mut child = Command::new(binary(name))
        .args(args)
        .stdin(if stdin.is_some() {
            Stdio::piped()
        } else {
            Stdio::null()
        })
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap_or_else(|e| panic!("spawn {name}: {e}"));
    if let Some(text) = stdin {
        child
            .stdin
            .take()
            .unwrap()
            .write_all(text.as_bytes())
            .unwrap();
    }
    wait_bounded(child, Duration::from_secs(60))
}

/// Waits for a child process, killing it after `limit`.
pub fn wait_bounded(mut child: Child, limit: Duration) -> Output {
    let deadline = Instant::now() + limit;
    loop {
        if child.try_wait().expect("poll child").is_some() {
            return child.wait_with_output().expect("collect output");
        }
        if Instant::now() > deadline {
            let _ = child.kill();
            let out = child.wait_with_output().expect("collect output");
            panic!(
                "process did not finish within {limit:?}; stderr: {}",
                String::from_utf8_lossy(&out.stderr)
            );
        }
        std::thread::sleep(Duration::from_millis(10));
    }
}

/// Reference data shipped with the engine's tests.
pub fn reference(file: &str) -> serde_json::Value {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../server/dynamics/tests/data")
        .join(file);
    let text = std::fs::read_to_string(&path)
        .unwrap_or_else(|e| panic!("reference file {} is missing: {e}", path.display()));
    serde_json::from_str(&text).expect("reference JSON")
}

/// Checks every row of `got` against `want` to `tolerance` relative, after checking that both
/// have the same number of rows (a comparison over fewer rows than expected would pass).
pub fn assert_rows_match(got: &[Vec<f64>], want: &[Vec<f64>], tolerance: f64, what: &str) {
    assert_eq!(got.len(), want.len(), "{what}: number of rows");
    assert!(!want.is_empty(), "{what}: nothing to compare");
    for (k, (g, w)) in got.iter().zip(want).enumerate() {
        let e = relative_error(g, w);
        assert!(e <= tolerance, "{what} row {k}: relative error {e:e}");
    }
}

/// Path of a file shipped with the engine's tests.
pub fn test_data_path(file: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../server/dynamics/tests/data")
        .join(file)
}

/// max |a − b| / max |b|.
pub fn relative_error(got: &[f64], want: &[f64]) -> f64 {
    assert_eq!(got.len(), want.len(), "length");
    let diff = got
        .iter()
        .zip(want)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max);
    let scale = want.iter().map(|b| b.abs()).fold(0.0, f64::max);
    if scale > 0.0 {
        diff / scale
    } else {
        diff
    }
}

/// A global allocator that counts allocations (and reallocations) while a measurement runs:
/// on every thread, or only on threads marked with [`CountingAllocator::mark_current_thread`].
/// A test binary installs it with `#[global_allocator] static A: CountingAllocator =
/// CountingAllocator;` (its own binary, so that no other test's allocations are counted).
#[derive(Debug)]
pub struct CountingAllocator;

/// 0: not measuring; 1: every thread; 2: marked threads only.
static COUNTING_MODE: std::sync::atomic::AtomicU8 = std::sync::atomic::AtomicU8::new(0);
static ALLOCATIONS: AtomicUsize = AtomicUsize::new(0);

thread_local! {
    static MARKED: std::cell::Cell<bool> = const { std::cell::Cell::new(false) };
}

impl CountingAllocator {
    fn count() {
        match COUNTING_MODE.load(Ordering::Relaxed) {
            1 => {
                ALLOCATIONS.fetch_add(1, Ordering::Relaxed);
            }
            2 if MARKED.with(|m| m.get()) => {
                ALLOCATIONS.fetch_add(1, Ordering::Relaxed);
            }
            _ => {}
        }
    }

    /// Counts this thread's allocations in [`CountingAllocator::marked_threads_during`].
    pub fn mark_current_thread() {
        MARKED.with(|m| m.set(true));
    }

    /// Allocations on any thread while `f` runs.
    pub fn during(f: impl FnOnce()) -> usize {
        Self::measure(1, f)
    }

    /// Allocations on marked threads while `f` runs.
    pub fn marked_threads_during(f: impl FnOnce()) -> usize {
        Self::measure(2, f)
    }

    fn measure(mode: u8, f: impl FnOnce()) -> usize {
        let before = ALLOCATIONS.load(Ordering::SeqCst);
        COUNTING_MODE.store(mode, Ordering::SeqCst);
        f();
        COUNTING_MODE.store(0, Ordering::SeqCst);
        ALLOCATIONS.load(Ordering::SeqCst) - before
    }
}

// SAFETY: every call is forwarded unchanged to the system allocator, which upholds the
// `GlobalAlloc` contract; counting touches only atomics and a const-initialised thread-local
// (neither allocates).
unsafe impl std::alloc::GlobalAlloc for CountingAllocator {
    unsafe fn alloc(&self, layout: std::alloc::Layout) -> *mut u8 {
        Self::count();
        // SAFETY: forwarded unchanged to the system allocator.
        unsafe { std::alloc::System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: std::alloc::Layout) {
        // SAFETY: forwarded unchanged to the system allocator.
        unsafe { std::alloc::System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: std::alloc::Layout, new_size: usize) -> *mut u8 {
        Self::count();
        // SAFETY: forwarded unchanged to the system allocator.
        unsafe { std::alloc::System.realloc(ptr, layout, new_size) }
    }
}

/// Every argument and subcommand of a command line that has no help text, as
/// `"program sub … argument"`: what a test of a binary's `--help` asserts is empty.
pub fn undocumented_arguments(command: &clap::Command) -> Vec<String> {
    fn walk(command: &clap::Command, path: &str, undocumented: &mut Vec<String>) {
        for arg in command.get_arguments() {
            let id = arg.get_id().as_str();
            if id == "help" || id == "version" {
                continue;
            }
            if arg.get_help().is_none() && arg.get_long_help().is_none() {
                undocumented.push(format!("{path} {id}"));
            }
        }
        for sub in command.get_subcommands() {
            if sub.get_about().is_none() && sub.get_long_about().is_none() {
                undocumented.push(format!("{path} {} (no about)", sub.get_name()));
            }
            walk(sub, &format!("{path} {}", sub.get_name()), undocumented);
        }
    }
    let mut undocumented = Vec::new();
    walk(command, command.get_name(), &mut undocumented);
    undocumented
}

/// The example command lines of a command's help and of every subcommand's (the `after_help`
/// lines that start with the program's name), as words, cut at the first shell operator
/// (`>`, `|`, `&&`, `&`) or comment (two spaces): what a test parses with the command to keep the examples true.
pub fn help_examples(command: &clap::Command) -> Vec<Vec<String>> {
    fn walk(command: &clap::Command, program: &str, examples: &mut Vec<Vec<String>>) {
        if let Some(text) = command.get_after_help() {
            for line in text.to_string().lines() {
                let line = line.trim();
                // A command after `cmd &` (a server started in the background) counts too.
                for part in line.split(" & ") {
                    // A comment follows the command after two spaces or more.
                    let part = part.trim().split("  ").next().unwrap_or("");
                    if !part.starts_with(&format!("{program} ")) {
                        continue;
                    }
                    let words: Vec<String> = part
                        .split_whitespace()
                        .take_while(|w| {
                            !matches!(*w, ">" | "|" | "&&" | "&") && !w.starts_with('(')
                        })
                        .map(str::to_string)
                        .collect();
                    examples.push(words);
                }
            }
        }
        for sub in command.get_subcommands() {
            walk(sub, program, examples);
        }
    }
    let mut examples = Vec::new();
    walk(command, command.get_name(), &mut examples);
    examples
}

/// An example of the workspace (`target/<profile>/examples/<name>`), found like [`binary`].
/// `cargo test --workspace` builds the examples; a run of one test target does not, so build
/// them first then (`cargo build --profile ci --workspace --examples`).
pub fn example(name: &str) -> PathBuf {
    let exe = std::env::current_exe().expect("test executable path");
    let profile_dir = exe
        .parent()
        .and_then(|deps| deps.parent())
        .expect("target/<profile>/deps layout");
    let path = profile_dir.join("examples").join(name);
    assert!(
        path.exists(),
        "{} is missing: run the tests with `cargo test --workspace` so the examples are built",
        path.display()
    );
    path
}

/// A TCP port on 127.0.0.1 that was free a moment ago (the system's pick), for a server's
/// `--zenoh-listen`.
pub fn free_port() -> u16 {
    std::net::TcpListener::bind("127.0.0.1:0")
        .and_then(|listener| listener.local_addr())
        .expect("a free port on 127.0.0.1")
        .port()
}

/// A Zenoh session on loopback only (multicast scouting off) that connects to `endpoints`.
pub fn loopback_zenoh_session(endpoints: &[String]) -> zenoh::Session {
    use zenoh::Wait;
    let mut config = zenoh::Config::default();
    config
        .insert_json5("scouting/multicast/enabled", "false")
        .unwrap();
    config.insert_json5("listen/endpoints", "[]").unwrap();
    config
        .insert_json5(
            "connect/endpoints",
            &serde_json::to_string(endpoints).unwrap(),
        )
        .unwrap();
    zenoh::open(config).wait().expect("a Zenoh session")
}

/// Sends whatever header and values it is given to the one server at an endpoint over Zenoh,
/// as [`torqued_shared::zenoh_wire`] lays them out.
pub struct RawZenohClient {
    session: zenoh::Session,
    key: String,
}

impl std::fmt::Debug for RawZenohClient {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("RawZenohClient")
            .field("key", &self.key)
            .finish()
    }
}

impl RawZenohClient {
    /// Connects to the server listening on `endpoint` and finds its id by its token.
    pub fn open(endpoint: &str, model: &str) -> RawZenohClient {
        use torqued_shared::zenoh_wire::{
            fleet_servers_key, model_key, server_of_key, DEFAULT_FLEET,
        };
        use zenoh::Wait;
        let session = loopback_zenoh_session(&[endpoint.to_string()]);
        let deadline = Instant::now() + START_TIMEOUT;
        let server = loop {
            let replies = session
                .liveliness()
                .get(fleet_servers_key(DEFAULT_FLEET))
                .wait()
                .unwrap();
            if let Ok(reply) = replies.recv() {
                if let Ok(sample) = reply.result() {
                    break server_of_key(sample.key_expr().as_str()).to_string();
                }
            }
            assert!(Instant::now() < deadline, "no server's token at {endpoint}");
            std::thread::sleep(Duration::from_millis(50));
        };
        RawZenohClient {
            key: model_key(DEFAULT_FLEET, &server, model),
            session,
        }
    }

    /// Sends any attachment and payload bytes; returns the answer's header (within 10 s).
    pub fn send_bytes(
        &self,
        attachment: Option<Vec<u8>>,
        payload: Vec<u8>,
    ) -> torqued_shared::ResponseHeader {
        use zenoh::Wait;
        let mut get = self
            .session
            .get(&self.key)
            .payload(payload)
            .timeout(Duration::from_secs(10));
        if let Some(attachment) = attachment {
            get = get.attachment(attachment);
        }
        let reply = get.wait().unwrap().recv().expect("an answer within 10 s");
        let sample = reply.result().expect("an ok reply");
        torqued_shared::ResponseHeader::from_le_bytes(
            &sample.attachment().expect("a header").to_bytes(),
        )
        .expect("a response header")
    }

    /// Sends one request and returns the answer (within 10 s).
    pub fn send(
        &self,
        header: torqued_shared::RequestHeader,
        payload: &[f64],
    ) -> (torqued_shared::ResponseHeader, Vec<f64>) {
        use torqued_shared::zenoh_wire::{read_values, values_to_le_bytes};
        use zenoh::Wait;
        let replies = self
            .session
            .get(&self.key)
            .payload(values_to_le_bytes(payload))
            .attachment(header.to_le_bytes().to_vec())
            .timeout(Duration::from_secs(10))
            .wait()
            .unwrap();
        let reply = replies.recv().expect("an answer within 10 s");
        let sample = reply.result().expect("an ok reply");
        let header = torqued_shared::ResponseHeader::from_le_bytes(
            &sample.attachment().expect("a header").to_bytes(),
        )
        .expect("a response header");
        let payload = sample.payload();
        let values = read_values(payload.len(), &mut payload.reader()).expect("whole values");
        (header, values)
    }
}
