//! The two-wheeled robot's shipped scenarios say what docs/math/nxt.md section 4 says.

use idapbc_experiment::{load_scenario, ControlMode, Scenario};
use plant::Disturbance;

fn load(name: &str) -> Scenario {
    load_scenario(name).unwrap_or_else(|e| panic!("{name}: {e:#}"))
}

#[test]
fn the_two_scenarios() {
    for (n, x0) in [
        ("nxt-cs2", [-0.2, 0.2, 0.0, 0.0]),
        ("nxt-vd", [0.0, 0.0, 0.0, 0.0]),
    ] {
        let sc = load(n);
        assert_eq!(sc.system, "nxt");
        assert_eq!((sc.duration, sc.output_dt), (30.0, 1e-3));
        // nxt-cs2 starts at θ = φ + ψ = 0, ψ = 0.2 rad, at rest.
        assert_eq!((sc.initial_state, sc.zeta0), (x0, 0.0));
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
                [1.0, 1.0, 1.0],
                [0.5, 1.0, 2.0],
                [2.0, 1.0, 2.0]
            ]
        );
        for k in &sc.cases {
            let g = ["g_g", "C", "a", "P", "K_v", "K_v_hat"].map(|g| k.gain(s, g));
            assert_eq!(
                g,
                [1.0, 2200.0, 0.005, 0.005, 1.0, 1.0],
                "{n} case {}",
                k.number
            );
        }
    }
    assert_eq!(
        load("nxt-cs2").disturbance,
        Disturbance::Step { d: 0.02, t0: 15.0 }
    );
    let vd = load("nxt-vd");
    assert_eq!(
        vd.disturbance,
        Disturbance::VoltageOffset { v_d: -0.5, t0: 0.0 }
    );
    // v_off = −0.5 V is d = −2α v_off = (n K_t / R_m) N m.
    let k = vd.sim_config().unwrap().plant.voltage_to_d();
    assert!((k * 0.5 - 0.317 / 6.69).abs() < 1e-15);
}
