//! The server's settings file is strict: an unknown key is an error that names it.

#[test]
fn unknown_server_config_keys_are_errors_naming_the_key() {
    let path = std::env::temp_dir().join(format!("torqued_config_{}.toml", std::process::id()));
    std::fs::write(&path, "mode = \"wait\"\nworkrs = 2\n").unwrap();
    let err = torqued_server::config::ConfigFile::read(&path).unwrap_err();
    let _ = std::fs::remove_file(&path);
    assert!(format!("{err:#}").contains("workrs"), "{err:#}");
}
