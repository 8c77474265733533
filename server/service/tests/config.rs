//! The server's settings file is strict: an unknown key is an error that names it.

#[test]
fn unknown_server_config_keys_are_errors_naming_the_key() {
    let path = std::env::temp_dir().join(format!("torqued_config_{}.toml", std::process::id()));
    std::fs::write(&path, "mode = \"wait\"\nworkrs = 2\n").unwrap();
    let err = torqued_server::config::ConfigFile::read(&path).unwrap_err();
    let _ = std::fs::remove_file(&path);
    assert!(format!("{err:#}").contains("workrs"), "{err:#}");
}

/// Payloads are each handle's own unless the server decides otherwise: `--shared-payloads`
/// or the config key `shared_payloads = true`.
#[test]
fn shared_payloads_is_off_unless_the_flag_or_the_config_key_turns_it_on() {
    use torqued_server::config::{Overrides, Settings};
    let models = vec!["panda".to_string()];
    let resolve = |overrides: Overrides| Settings::resolve(&overrides).unwrap().shared_payloads;
    assert!(!resolve(Overrides {
        models: models.clone(),
        ..Overrides::default()
    }));
    assert!(resolve(Overrides {
        models: models.clone(),
        shared_payloads: true,
        ..Overrides::default()
    }));
    let path = std::env::temp_dir().join(format!("torqued_shared_{}.toml", std::process::id()));
    std::fs::write(&path, "shared_payloads = true\n").unwrap();
    let from_file = resolve(Overrides {
        models,
        config: Some(path.clone()),
        ..Overrides::default()
    });
    let _ = std::fs::remove_file(&path);
    assert!(from_file);
}
