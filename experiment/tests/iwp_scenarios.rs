//! The inertia-wheel pendulum's shipped scenarios say what docs/math/iwp.md section 4 says.

use idapbc_experiment::{load_scenario, ControlMode, Scenario};
use plant::{Disturbance, Method};

fn load(name: &str) -> Scenario {
    load_scenario(name).unwrap_or_else(|e| panic!("{name}: {e:#}"))
}

/// (c1, c2, c3) of each case.
fn c(sc: &Scenario) -> Vec<[f64; 3]> {
    let s = sc.system().unwrap();
    sc.cases
        .iter()
        .map(|k| ["c1", "c2", "c3"].map(|g| k.gain(s, g)))
        .collect()
}

#[test]
fn common_settings_and_gains() {
    for n in ["iwp-cs2", "iwp-cs4", "iwp-vd"] {
        let sc = load(n);
        assert_eq!(sc.system, "iwp");
        assert_eq!((sc.duration, sc.output_dt), (30.0, 1e-3));
        assert_eq!((sc.initial_state, sc.zeta0), ([0.3, 0.0, 0.0, 0.0], 0.0));
        assert!(sc.actuator(None).unwrap().is_ideal());
        assert_eq!(sc.control, ControlMode::Continuous);
        assert_eq!(sc.integrator.method, Method::Dopri5);
        assert!(sc.integrator.rtol <= 1e-10, "{n}: a tight integrator");
        let s = sc.system().unwrap();
        for k in &sc.cases {
            let g = ["a1", "a2", "a3", "P", "K_v", "K_v_hat"].map(|g| k.gain(s, g));
            assert_eq!(
                g,
                [1.0, -3.0, 13.5, 5e-5, 5.0, 5.0],
                "{n} case {}",
                k.number
            );
        }
    }
}

#[test]
fn disturbances_and_cases() {
    let sc = load("iwp-cs2");
    assert_eq!(sc.disturbance, Disturbance::Step { d: 0.1, t0: 15.0 });
    assert_eq!(
        c(&sc),
        [
            [0.0, 0.0, 0.0],
            [1.0, 0.5, 1.0],
            [2.0, 0.5, 1.0],
            [2.0, 1.0, 1.0],
            [2.0, 1.0, 2.0],
            [2.0, 1.0, 5.0]
        ]
    );
    let sc = load("iwp-cs4");
    assert_eq!(
        sc.disturbance,
        Disturbance::Sine {
            amplitude: 0.1,
            omega: 2.0,
            t0: 15.0,
            phase: 0.0
        }
    );
    assert_eq!(c(&sc), [[0.0, 0.0, 0.0], [2.0, 1.0, 1.0], [2.0, 1.0, 5.0]]);
    let sc = load("iwp-vd");
    assert_eq!(
        sc.disturbance,
        Disturbance::VoltageOffset {
            v_d: -2.0,
            t0: 15.0
        }
    );
    assert_eq!(c(&sc), [[0.0, 0.0, 0.0], [2.0, 1.0, 1.0]]);
    // v_d = −2 V is d = −(kt/R) v_d = 0.23 N m.
    let cfg = sc.sim_config().unwrap();
    assert!((-cfg.plant.voltage_to_d() * -2.0 - 0.23).abs() < 1e-15);
}
