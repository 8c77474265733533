//! torquectl without a server: clear one-line errors, helpful --help.

use std::process::Command;

#[test]
fn help_lists_the_subcommands() {
    let out = Command::new(env!("CARGO_BIN_EXE_torquectl"))
        .arg("--help")
        .output()
        .unwrap();
    assert!(out.status.success());
    let text = String::from_utf8_lossy(&out.stdout);
    for word in ["models", "rnea", "gravity", "eval", "--instance"] {
        assert!(text.contains(word), "--help lacks {word}");
    }
}

#[test]
fn no_server_is_a_one_line_error() {
    let out = Command::new(env!("CARGO_BIN_EXE_torquectl"))
        .args(["--instance", "cli_test_no_server_here", "models"])
        .output()
        .unwrap();
    assert!(!out.status.success());
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(stderr.trim().lines().count(), 1, "{stderr}");
    assert!(stderr.contains("no torqued server"), "{stderr}");
}

#[test]
fn a_missing_input_file_gives_its_reason_once() {
    let out = Command::new(env!("CARGO_BIN_EXE_torquectl"))
        .args([
            "--instance",
            "cli_test_no_server_here",
            "eval",
            "--model",
            "panda",
            "--input",
            "/nonexistent/batch.json",
        ])
        .output()
        .unwrap();
    assert!(!out.status.success());
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(stderr.matches("No such file").count(), 1, "{stderr}");
}
