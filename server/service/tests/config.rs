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

/// Zenoh is off unless an endpoint or a Zenoh configuration is given; flags win over the
/// config file's `[zenoh]` table; a fleet name must be one key segment.
#[test]
fn zenoh_is_off_unless_asked_for_and_flags_win_over_the_file() {
    use torqued_server::config::{Overrides, Settings};
    let models = vec!["panda".to_string()];
    let zenoh = |overrides: Overrides| Settings::resolve(&overrides).map(|s| s.zenoh);
    assert_eq!(
        zenoh(Overrides {
            models: models.clone(),
            zenoh_fleet: Some("lab".into()),
            ..Overrides::default()
        })
        .unwrap(),
        None
    );
    let path = std::env::temp_dir().join(format!("torqued_zenoh_{}.toml", std::process::id()));
    std::fs::write(
        &path,
        "[zenoh]\nlisten = [\"tcp/127.0.0.1:7447\"]\nconnect = [\"tcp/127.0.0.1:7448\"]\nfleet = \"lab\"\n",
    )
    .unwrap();
    let from_file = zenoh(Overrides {
        models: models.clone(),
        config: Some(path.clone()),
        ..Overrides::default()
    })
    .unwrap()
    .expect("on");
    assert_eq!(from_file.listen, ["tcp/127.0.0.1:7447"]);
    assert_eq!(from_file.connect, ["tcp/127.0.0.1:7448"]);
    assert_eq!(from_file.fleet, "lab");
    let flags = zenoh(Overrides {
        models: models.clone(),
        config: Some(path.clone()),
        zenoh_listen: vec!["tcp/127.0.0.1:9000".into()],
        zenoh_fleet: Some("other".into()),
        ..Overrides::default()
    })
    .unwrap()
    .expect("on");
    let _ = std::fs::remove_file(&path);
    assert_eq!(flags.listen, ["tcp/127.0.0.1:9000"]);
    assert_eq!(flags.connect, ["tcp/127.0.0.1:7448"]);
    assert_eq!(flags.fleet, "other");
    let bad = zenoh(Overrides {
        models,
        zenoh_listen: vec!["tcp/127.0.0.1:9000".into()],
        zenoh_fleet: Some("a/b".into()),
        ..Overrides::default()
    });
    assert!(format!("{:#}", bad.unwrap_err()).contains("--zenoh-fleet"));
}
