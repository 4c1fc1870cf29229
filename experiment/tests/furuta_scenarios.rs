//! The rotary pendulum's shipped scenarios say what docs/math/furuta.md section 4 says.

use idapbc_experiment::{load_scenario, ControlMode, Scenario};
use plant::Disturbance;

fn load(name: &str) -> Scenario {
    load_scenario(name).unwrap_or_else(|e| panic!("{name}: {e:#}"))
}

#[test]
fn the_two_scenarios() {
    for n in ["furuta-cs2", "furuta-vd"] {
        let sc = load(n);
        assert_eq!(sc.system, "furuta");
        assert_eq!((sc.duration, sc.output_dt), (20.0, 1e-3));
        assert_eq!((sc.initial_state, sc.zeta0), ([0.0, 0.2, 0.0, 0.0], 0.0));
        assert!(sc.actuator(None).unwrap().is_ideal());
        assert_eq!(sc.control, ControlMode::Continuous);
        assert!(sc.integrator.rtol <= 1e-10);
        let s = sc.system().unwrap();
        let c: Vec<[f64; 3]> = sc
            .cases
            .iter()
            .map(|k| ["c1", "c2", "c3"].map(|g| k.gain(s, g)))
            .collect();
        assert_eq!(
            c,
            [
                [0.0, 0.0, 0.0],
                [0.01, 10.0, 10.0],
                [0.03, 10.0, 10.0],
                [0.1, 10.0, 10.0]
            ]
        );
        for k in &sc.cases {
            let g = ["g_g", "A", "a", "P", "K_v", "K_v_hat"].map(|g| k.gain(s, g));
            assert_eq!(
                g,
                [1.0, 0.4, 1.65e-3, 5e-4, 0.05, 0.05],
                "{n} case {}",
                k.number
            );
        }
    }
    assert_eq!(
        load("furuta-cs2").disturbance,
        Disturbance::Step { d: 0.005, t0: 10.0 }
    );
    let vd = load("furuta-vd");
    assert_eq!(
        vd.disturbance,
        Disturbance::VoltageOffset {
            v_d: -0.5,
            t0: 10.0
        }
    );
    // v_d = −0.5 V is d = −(kt/Rm) v_d = 0.0025 N m.
    let k = vd.sim_config().unwrap().plant.voltage_to_d();
    assert!((k * 0.5 - 0.0025).abs() < 1e-15);
}
