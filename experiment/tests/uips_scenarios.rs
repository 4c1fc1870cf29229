//! The cart-pole's shipped scenarios say what docs/math/uips.md section 5 says.

use idapbc_experiment::{load_scenario, ControlMode, Scenario};
use plant::Disturbance;

fn load(name: &str) -> Scenario {
    load_scenario(name).unwrap_or_else(|e| panic!("{name}: {e:#}"))
}

/// (k, P, K_v, K_v_hat, c1, c2, c3) of each case.
fn gains(sc: &Scenario) -> Vec<[f64; 7]> {
    let system = sc.system().unwrap();
    sc.cases
        .iter()
        .map(|c| ["k", "P", "K_v", "K_v_hat", "c1", "c2", "c3"].map(|g| c.gain(system, g).unwrap()))
        .collect()
}

#[test]
fn common_settings() {
    for n in ["cs1", "cs2", "cs3", "cs4", "exp"] {
        let sc = load(n);
        assert_eq!(sc.system, "uips");
        let cfg = sc.sim_config().unwrap();
        assert_eq!(cfg.output_dt, 1e-3);
        assert_eq!(cfg.initial_state, [0.1, 0.3, 0.0, 0.0]);
        assert_eq!(cfg.zeta0, 0.0);
        assert_eq!(
            sc.plant.options.get("convention").and_then(|v| v.as_str()),
            Some("paper")
        );
        // The file names only the gains that differ from the model's defaults; the loaded
        // case lists all of the model's gains (the values, defaults included, are checked against the spec
        // below).
        let s = sc.system().unwrap();
        let path = format!("{}/../scenarios/uips/{n}.toml", env!("CARGO_MANIFEST_DIR"));
        let raw: toml::Table = toml::from_str(&std::fs::read_to_string(path).unwrap()).unwrap();
        for (c, r) in sc.cases.iter().zip(raw["cases"].as_array().unwrap()) {
            assert_eq!(c.gains.len(), s.gains().len(), "{n} case {}", c.number);
            for p in s.meta().params.iter().filter(|p| r.get(&p.name).is_some()) {
                let v = r[&p.name]
                    .as_float()
                    .or(r[&p.name].as_integer().map(|i| i as f64));
                let v = v.unwrap();
                assert_ne!(
                    v, p.default,
                    "{n} case {}: {} restates the default",
                    c.number, p.name
                );
            }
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
    let system = sc.system().unwrap();
    assert!(sc.cases.iter().all(|c| c.is_plain_ida_pbc(system)));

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
    let g = gains(&sc);
    let pairs: Vec<_> = g.iter().map(|g| (g[5], g[2])).collect();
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
    for (c, g) in sc.cases.iter().zip(&g) {
        assert_eq!((g[0], g[1], g[4], g[6], g[3]), (5.0, 10.0, 0.2, 1.0, 25.0));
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
    let g = gains(&sc);
    assert_eq!(g.iter().map(|g| g[6]).collect::<Vec<_>>(), [0.1, 1.0, 10.0]);
    assert!(g
        .iter()
        .all(|g| g[..6] == [5.0, 10.0, 25.0, 25.0, 1.0, 0.2]));
    assert!(sc.metrics.oscillation_window.is_some());

    let sc = load("exp");
    assert_eq!(sc.duration, 60.0);
    assert_eq!(sc.plant.preset.as_deref(), Some("rig"));
    assert_eq!(
        sc.disturbance,
        Disturbance::VoltageOffset {
            v_d: -2.0,
            t0: 15.0
        }
    );
    assert_eq!(
        sc.actuator(None).unwrap(),
        plant::systems::uips::RIG_ACTUATOR
    );
    assert!(matches!(sc.control, ControlMode::Sampled { .. }));
    assert_eq!(sc.reproduce.actuators, ["ideal"]);
    assert_eq!(
        gains(&sc),
        [
            [5.0, 15.0, 25.0, 25.0, 0.0, 0.0, 0.0],
            [5.0, 15.0, 25.0, 25.0, 0.1, 0.2, 0.2],
            [10.0, 10.0, 25.0, 25.0, 0.0, 0.0, 0.0],
            [10.0, 10.0, 25.0, 25.0, 0.1, 0.2, 0.2],
        ]
    );
    assert!(sc.notes.contains("Not printed in the paper"));
}
