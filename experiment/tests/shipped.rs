//! Every shipped scenario (embedded from `scenarios/<system>/`) parses, validates and builds a
//! simulation config for its system; a user's edited copy goes through the same path.

use idapbc_experiment::{load_scenario, shipped_names, Scenario, SHIPPED};

#[test]
fn every_shipped_file_parses_and_builds_a_config() {
    assert!(!SHIPPED.is_empty());
    for (path, text) in SHIPPED {
        let sc = Scenario::from_shipped(path, text).unwrap_or_else(|e| panic!("{path}: {e}"));
        let (folder, file) = path.split_once('/').unwrap();
        assert_eq!(folder, sc.system, "{path}: in the folder of its system");
        assert_eq!(
            file,
            format!("{}.toml", sc.name),
            "{path}: named by its name"
        );
        let cfg = sc.sim_config().unwrap();
        assert_eq!(
            cfg.plant.state_names().as_slice(),
            sc.system().unwrap().state
        );
        for (i, c) in sc.cases.iter().enumerate() {
            assert_eq!(c.number as usize, i + 1, "{path}: cases numbered in order");
            assert!(!c.label.is_empty());
        }
        // The name resolves to the same scenario.
        assert_eq!(load_scenario(&sc.name).unwrap(), sc);
    }
    let names = shipped_names();
    assert_eq!(names.len(), SHIPPED.len());
}

#[test]
fn an_unknown_name_lists_the_shipped_ones() {
    let e = load_scenario("cs9").unwrap_err().to_string();
    assert!(
        e.contains("no scenario named `cs9`") && e.contains("cs2"),
        "{e}"
    );
    let e = load_scenario("missing/file.toml").unwrap_err().to_string();
    assert!(e.contains("does not exist"), "{e}");
}

#[test]
fn an_edited_copy_runs_through_the_same_path() {
    // What a user does: copy a file into a folder of its system's name, change a value, load
    // it (the folder gives the system, the file name the scenario's name).
    let (_, text) = SHIPPED
        .iter()
        .find(|(p, _)| p.ends_with("/cs2.toml"))
        .unwrap();
    let edited = text.replacen("\nd = 0.1 ", "\nd = 0.05 ", 1);
    assert_ne!(&edited, text);
    let dir = tempfile::tempdir().unwrap();
    std::fs::create_dir(dir.path().join("uips")).unwrap();
    let path = dir.path().join("uips").join("mine.toml");
    std::fs::write(&path, &edited).unwrap();
    let sc = load_scenario(path.to_str().unwrap()).unwrap();
    assert_eq!((sc.name.as_str(), sc.system.as_str()), ("mine", "uips"));
    assert_eq!(
        sc.disturbance,
        plant::Disturbance::Step { d: 0.05, t0: 15.0 }
    );
    let typo = edited.replacen("t0 = 15.0", "t_0 = 15.0", 1);
    std::fs::write(&path, typo).unwrap();
    let e = load_scenario(path.to_str().unwrap()).unwrap_err().chain();
    assert!(e.contains("mine.toml") && e.contains("t_0"), "{e}");
}
