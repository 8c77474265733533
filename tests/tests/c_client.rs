//! The C client (`client/c`, `libtorqued_client_c.so`) from a C program against the real
//! server: reference rows to 1e-9 (one configuration and batched), a NaN input named by
//! status, configuration and field, an unknown model, no server, a server killed mid-call
//! (`TORQUED_SERVER_GONE` within 100 ms) and started again (found again), and what a call
//! allocates. The program, `client/c/tests/c/client_checks.c`, is compiled here with the
//! system's C compiler.

use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, SystemTime, UNIX_EPOCH};

use torqued_tests::{binary, reference, relative_error, unique_instance, ServerProcess};

/// The C program, built once per test process against the library next to the binaries.
fn client_checks() -> PathBuf {
    static BUILT: std::sync::OnceLock<PathBuf> = std::sync::OnceLock::new();
    BUILT
        .get_or_init(|| {
            // `torqued-client-c` is a dev-dependency of these tests: cargo builds its cdylib
            // into `deps/`, and into the profile directory when it builds the crate itself.
            let profile_dir = binary("torqued").parent().unwrap().to_path_buf();
            let lib_dir = [profile_dir.clone(), profile_dir.join("deps")]
                .into_iter()
                .find(|dir| dir.join("libtorqued_client_c.so").exists())
                .unwrap_or_else(|| {
                    panic!(
                        "libtorqued_client_c.so is in neither {} nor its deps/: run the tests \
                         with `cargo test --workspace`, which builds it",
                        profile_dir.display()
                    )
                });
            let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
            let out = profile_dir.join(format!("client_checks_{}", std::process::id()));
            let status = Command::new(std::env::var("CC").unwrap_or_else(|_| "cc".into()))
                .arg("-std=c11")
                .arg("-Wall")
                .arg("-Werror")
                .arg("-I")
                .arg(root.join("client/c/include"))
                .arg(root.join("client/c/tests/c/client_checks.c"))
                .arg("-o")
                .arg(&out)
                .arg(format!("-L{}", lib_dir.display()))
                .arg(format!("-Wl,-rpath,{}", lib_dir.display()))
                .arg("-ltorqued_client_c")
                .arg("-lm")
                .status()
                .expect("the C compiler (cc) runs");
            assert!(status.success(), "client_checks.c does not compile");
            out
        })
        .clone()
}

fn run(args: &[&str], stdin: &str) -> String {
    let mut child = Command::new(client_checks())
        .args(args)
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    child
        .stdin
        .take()
        .unwrap()
        .write_all(stdin.as_bytes())
        .unwrap();
    let output = torqued_tests::wait_bounded(child, Duration::from_secs(60));
    let text = String::from_utf8_lossy(&output.stdout).into_owned();
    assert!(
        output.status.success(),
        "client_checks {args:?}: {text}\n{}",
        String::from_utf8_lossy(&output.stderr)
    );
    text
}

/// The rows of `what` in the program's output, by configuration.
fn rows_of(text: &str, what: &str) -> Vec<Vec<f64>> {
    text.lines()
        .filter_map(|line| line.strip_prefix(what)?.strip_prefix(' '))
        .map(|rest| {
            rest.split(' ')
                .skip(1)
                .map(|v| v.parse().unwrap())
                .collect()
        })
        .collect()
}

fn line<'a>(text: &'a str, key: &str) -> &'a str {
    text.lines()
        .find_map(|l| l.strip_prefix(key)?.strip_prefix(' '))
        .unwrap_or_else(|| panic!("no '{key}' in {text}"))
}

fn matrix_rows(reference: &serde_json::Value, key: &str) -> Vec<Vec<f64>> {
    reference["samples"][key]
        .as_array()
        .unwrap()
        .iter()
        .map(|m| {
            m.as_array()
                .unwrap()
                .iter()
                .flat_map(|row| match row.as_array() {
                    Some(values) => values.iter().map(|v| v.as_f64().unwrap()).collect(),
                    None => vec![row.as_f64().unwrap()],
                })
                .collect()
        })
        .collect()
}

#[test]
fn reference_rows_through_the_c_client() {
    let server = ServerProcess::start("c_rows", &["--model", "panda"]);
    let reference = reference("panda_arm.json");
    let fields = ["q", "v", "a", "tau"].map(|k| matrix_rows(&reference, k));
    // Eight samples: the program's output stays within a pipe's buffer until it is read.
    let n = fields[0].len().min(8);
    let mut stdin = String::new();
    for k in 0..n {
        for field in &fields {
            for v in &field[k] {
                stdin.push_str(&format!("{v:e} "));
            }
        }
        stdin.push('\n');
    }
    let text = run(&["rows", &server.instance, "panda", &n.to_string()], &stdin);
    for (what, key) in [
        ("tau", "tau"),
        ("gravity", "g"),
        ("nle", "nle"),
        ("M", "M"),
        ("qdd", "qdd"),
    ] {
        let want = &matrix_rows(&reference, key)[..n];
        for tag in ["one", "batch"] {
            let got = rows_of(&text, &format!("{tag}-{what}"));
            assert_eq!(got.len(), n, "{tag}-{what}: rows");
            for (k, (g, w)) in got.iter().zip(want).enumerate() {
                let e = relative_error(g, w);
                assert!(e <= 1e-9, "{tag}-{what} row {k}: relative error {e:e}");
            }
        }
    }
    assert_eq!(rows_of(&text, "frame-p").len(), n);
    let unknown = line(&text, "unknown-link");
    assert!(
        unknown.starts_with("TORQUED_UNKNOWN_LINK") && unknown.contains("panda_link0"),
        "{unknown}"
    );
}

#[test]
fn errors_are_statuses_with_messages() {
    let server = ServerProcess::start("c_errors", &["--model", "panda"]);
    let text = run(&["nan", &server.instance, "panda"], "");
    assert_eq!(line(&text, "status"), "TORQUED_NON_FINITE_INPUT");
    assert_eq!(line(&text, "configuration"), "1");
    assert_eq!(line(&text, "field"), "qd");
    assert!(line(&text, "message").contains("qd"), "{text}");
    let null = line(&text, "null");
    assert!(
        null.starts_with("TORQUED_BAD_ARGUMENT") && null.contains("qd is NULL"),
        "{null}"
    );
    assert_eq!(line(&text, "empty"), "TORQUED_EMPTY_BATCH");

    let text = run(&["unknown-model", &server.instance], "");
    assert_eq!(line(&text, "status"), "TORQUED_MODEL_NOT_FOUND");
    assert_eq!(line(&text, "null"), "1");
    assert!(line(&text, "message").contains("panda"), "{text}");

    let text = run(&["no-server", &unique_instance("c_none")], "");
    assert_eq!(line(&text, "status"), "TORQUED_NO_SERVER");
    assert_eq!(line(&text, "null"), "1");
    assert!(!line(&text, "message").is_empty());
}

#[test]
fn a_killed_server_is_reported_within_100_ms_and_a_restarted_one_found_again() {
    let mut server = ServerProcess::start("c_gone", &["--model", "panda", "--mode", "spin"]);
    let instance = server.instance.clone();
    let mut child = Command::new(client_checks())
        .args(["gone", &instance, "panda"])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let mut stdout = std::io::BufReader::new(child.stdout.take().unwrap());
    let mut first = String::new();
    std::io::BufRead::read_line(&mut stdout, &mut first).unwrap();
    assert_eq!(first.trim(), "ready");
    std::thread::sleep(Duration::from_millis(200)); // calls are running
    let killed_ms = SystemTime::now()
        .duration_since(UNIX_EPOCH)
        .unwrap()
        .as_secs_f64()
        * 1e3;
    server.stop_with("KILL");
    let mut failed = String::new();
    std::io::BufRead::read_line(&mut stdout, &mut failed).unwrap();
    let parts: Vec<&str> = failed.split_whitespace().collect();
    assert_eq!(parts.get(1), Some(&"TORQUED_SERVER_GONE"), "{failed}");
    let noticed_ms: f64 = parts[2].parse().unwrap();
    assert!(
        noticed_ms - killed_ms <= 100.0,
        "the failure came {:.1} ms after the kill",
        noticed_ms - killed_ms
    );
    let _again = ServerProcess::start_on(&instance, &["--model", "panda"]);
    let mut rest = String::new();
    std::io::Read::read_to_string(&mut stdout, &mut rest).unwrap();
    let _ = child.wait();
    assert!(rest.contains("again TORQUED_OK"), "{rest}");
}

/// The C layer allocates nothing per call. iceoryx2 0.10 allocates one small block per
/// request it loans (the loan's shared state, an `Rc`), the Rust client's calls included: the
/// count is exactly one per request, 700 for the program's 7 · 100 calls.
#[test]
fn calls_allocate_only_the_transports_one_block_per_request() {
    let server = ServerProcess::start("c_alloc", &["--model", "panda"]);
    let text = run(&["no-alloc", &server.instance, "panda"], "");
    assert_eq!(line(&text, "allocations"), "700", "{text}");
}
