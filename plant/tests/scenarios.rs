//! The shipped scenario files parse, validate, and say what spec §5 says.

use plant::{Actuator, ControlMode, Convention, Disturbance, PlantParams, Scenario};

fn load(name: &str) -> Scenario {
    let path = format!("{}/../scenarios/{name}.toml", env!("CARGO_MANIFEST_DIR"));
    Scenario::load(&path).unwrap_or_else(|e| panic!("{path}: {e}"))
}

fn gains(sc: &Scenario) -> Vec<[f64; 7]> {
    sc.cases
        .iter()
        .map(|c| [c.k, c.P, c.K_v, c.K_v_hat, c.c1, c.c2, c.c3])
        .collect()
}

#[test]
fn every_file_in_the_folder_parses_and_builds_a_config() {
    let dir = format!("{}/../scenarios", env!("CARGO_MANIFEST_DIR"));
    let mut names: Vec<String> = std::fs::read_dir(&dir)
        .unwrap()
        .filter_map(|e| {
            let p = e.unwrap().path();
            (p.extension()? == "toml").then(|| p.file_stem().unwrap().to_string_lossy().into())
        })
        .collect();
    names.sort();
    assert_eq!(names, ["cs1", "cs2", "cs3", "cs4", "exp"]);
    for n in &names {
        let sc = load(n);
        assert_eq!(&sc.name, n);
        let cfg = sc.sim_config().unwrap();
        assert_eq!(cfg.output_dt, 1e-3);
        assert_eq!(cfg.convention, Convention::Paper);
        assert_eq!(cfg.initial_state, [0.1, 0.3, 0.0, 0.0]);
        assert_eq!(cfg.zeta0, 0.0);
        for (i, c) in sc.cases.iter().enumerate() {
            assert_eq!(c.number as usize, i + 1, "{n}: cases numbered in order");
            assert!(!c.label.is_empty());
        }
    }
}

#[test]
fn cs1_cs2_match_spec() {
    let sc = load("cs1");
    assert_eq!(sc.duration, 15.0);
    assert_eq!(sc.disturbance, Disturbance::None);
    let kpk: Vec<_> = gains(&sc).iter().map(|g| [g[0], g[1], g[2]]).collect();
    assert_eq!(
        kpk,
        [[1., 1., 1.], [1., 5., 1.], [1., 5., 5.], [2., 5., 5.]]
    );
    assert!(sc.cases.iter().all(|c| c.is_plain_ida_pbc()));

    let sc = load("cs2");
    assert_eq!(sc.duration, 30.0);
    assert_eq!(sc.disturbance, Disturbance::Step { d: 0.1, t0: 15.0 });
    let c: Vec<_> = gains(&sc).iter().map(|g| [g[4], g[5], g[6]]).collect();
    assert_eq!(
        c,
        [
            [0.0, 0.0, 0.0],
            [0.1, 0.1, 0.1],
            [0.2, 0.1, 0.1],
            [0.2, 0.2, 0.1],
            [0.2, 0.2, 0.2],
            [0.2, 0.2, 1.0]
        ]
    );
    assert!(gains(&sc).iter().all(|g| g[..4] == [5.0, 10.0, 25.0, 25.0]));
}

#[test]
fn cs3_pairs_odd_against_even() {
    let sc = load("cs3");
    let pairs: Vec<_> = sc.cases.iter().map(|c| (c.c2, c.K_v)).collect();
    assert_eq!(
        pairs,
        [
            (0.01, 3.0),
            (0.01, 25.0),
            (0.05, 3.0),
            (0.05, 25.0),
            (0.10, 3.0),
            (0.10, 25.0)
        ]
    );
    for c in &sc.cases {
        assert_eq!(
            (c.k, c.P, c.c1, c.c3, c.K_v_hat),
            (5.0, 10.0, 0.2, 1.0, 25.0)
        );
        let want = (c.number % 2 == 1).then_some(c.number + 1);
        assert_eq!(c.compare_to, want, "case {}", c.number);
    }
    assert_eq!(sc.disturbance, Disturbance::Step { d: 0.1, t0: 15.0 });
    assert_eq!(sc.metrics.signals, ["x", "theta", "zeta"]);
}

#[test]
fn cs4_and_exp_match_spec() {
    let sc = load("cs4");
    assert_eq!(
        sc.disturbance,
        Disturbance::Sine {
            amplitude: 0.2,
            omega: 2.0,
            t0: 15.0,
            phase: 0.0
        }
    );
    let c3: Vec<_> = sc.cases.iter().map(|c| c.c3).collect();
    assert_eq!(c3, [0.1, 1.0, 10.0]);
    assert!(gains(&sc)
        .iter()
        .all(|g| g[..6] == [5.0, 10.0, 25.0, 25.0, 1.0, 0.2]));
    assert!(sc.metrics.oscillation_window.is_some());

    let sc = load("exp");
    assert_eq!(sc.duration, 60.0);
    assert_eq!(sc.params(), PlantParams::rig());
    assert_eq!(
        sc.disturbance,
        Disturbance::VoltageOffset {
            v_d: -2.0,
            t0: 15.0
        }
    );
    assert_eq!(sc.actuator.actuator(), Actuator::rig());
    assert!(matches!(sc.control, ControlMode::Sampled { .. }));
    let g = gains(&sc);
    assert_eq!(
        g,
        [
            [5.0, 15.0, 25.0, 25.0, 0.0, 0.0, 0.0],
            [5.0, 15.0, 25.0, 25.0, 0.1, 0.2, 0.2],
            [10.0, 10.0, 25.0, 25.0, 0.0, 0.0, 0.0],
            [10.0, 10.0, 25.0, 25.0, 0.1, 0.2, 0.2],
        ]
    );
    let text = std::fs::read_to_string(format!(
        "{}/../scenarios/exp.toml",
        env!("CARGO_MANIFEST_DIR")
    ))
    .unwrap();
    assert!(text.contains("NOT PRINTED IN THE PAPER"));
}

#[test]
fn an_edited_copy_runs_through_the_same_path() {
    // What a user does: copy a file, change a value, load it.
    let src = format!("{}/../scenarios/cs2.toml", env!("CARGO_MANIFEST_DIR"));
    let text = std::fs::read_to_string(src).unwrap();
    let edited = text.replacen("\nd = 0.1 ", "\nd = 0.05 ", 1);
    assert_ne!(edited, text);
    let dir = std::env::temp_dir().join(format!("plant-scn-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("mine.toml");
    std::fs::write(&path, &edited).unwrap();
    let sc = Scenario::load(&path).unwrap();
    assert_eq!(sc.disturbance, Disturbance::Step { d: 0.05, t0: 15.0 });
    let typo = edited.replacen("t0 = 15.0", "t_0 = 15.0", 1);
    std::fs::write(&path, typo).unwrap();
    let e = Scenario::load(&path).unwrap_err().to_string();
    assert!(e.contains("mine.toml") && e.contains("t_0"), "{e}");
    std::fs::remove_dir_all(&dir).unwrap();
}
