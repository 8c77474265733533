//! The committed header is what cbindgen generates from the crate now: a change of the C ABI
//! that forgot `include/torqued.h` fails here (regenerate with
//! `TORQUED_WRITE_HEADER=1 cargo test -p torqued-client-c --test header_is_current`).

use std::path::PathBuf;

#[test]
fn header_is_current() {
    let crate_dir = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    let config = cbindgen::Config::from_file(crate_dir.join("cbindgen.toml")).unwrap();
    let mut generated = Vec::new();
    cbindgen::Builder::new()
        .with_crate(&crate_dir)
        .with_config(config)
        .generate()
        .expect("cbindgen")
        .write(&mut generated);
    let path = crate_dir.join("include/torqued.h");
    if std::env::var_os("TORQUED_WRITE_HEADER").is_some() {
        std::fs::write(&path, &generated).unwrap();
    }
    let committed = std::fs::read(&path).unwrap_or_default();
    assert!(
        committed == generated,
        "{} differs from a fresh generation: run TORQUED_WRITE_HEADER=1 cargo test -p \
         torqued-client-c --test header_is_current, and commit it",
        path.display()
    );
}
