//! Every system's shipped scenarios say what its docs/math/<name>.md section 4 says: one
//! generic check over the systems list, driven by what each system declares below (the doc's
//! duration, initial state, design gains, disturbances and integral gains per case).
//!
//! The cart-pole's six scenarios (sampled control, the rig's actuator, encoders, dead-zone
//! compensation) differ in kind, not only in numbers: `uips_scenarios.rs`.

use idapbc_experiment::{load_scenario, ControlMode, Scenario};
use plant::{Disturbance, Method};

/// One shipped scenario as its doc states it.
struct Shipped {
    name: &'static str,
    initial_state: [f64; 4],
    disturbance: Disturbance,
    /// (c1, c2, c3) of each case.
    c: &'static [[f64; 3]],
    /// A voltage offset's (|v_d|, d): d = voltage_to_d · |v_d|.
    offset: Option<(f64, f64)>,
}

/// What a system's shipped scenarios share.
struct System {
    system: &'static str,
    duration: f64,
    /// The integrator the doc names, if it names one.
    method: Option<Method>,
    /// The design gains of every case, by name.
    gains: &'static [(&'static str, f64)],
    scenarios: Vec<Shipped>,
}

fn table() -> Vec<System> {
    const FURUTA_C: &[[f64; 3]] = &[
        [0.0, 0.0, 0.0],
        [0.01, 10.0, 10.0],
        [0.03, 10.0, 10.0],
        [0.1, 10.0, 10.0],
    ];
    const NXT_C: &[[f64; 3]] = &[
        [0.0, 0.0, 0.0],
        [1.0, 1.0, 1.0],
        [0.5, 1.0, 2.0],
        [2.0, 1.0, 2.0],
    ];
    vec![
        System {
            system: "uips",
            duration: 0.0,
            method: None,
            gains: &[],
            scenarios: vec![], // uips_scenarios.rs
        },
        System {
            system: "iwp",
            duration: 30.0,
            method: Some(Method::Dopri5),
            gains: &[
                ("a1", 1.0),
                ("a2", -3.0),
                ("a3", 13.5),
                ("P", 5e-5),
                ("K_v", 5.0),
                ("K_v_hat", 5.0),
            ],
            scenarios: vec![
                Shipped {
                    name: "iwp-cs2",
                    initial_state: [0.3, 0.0, 0.0, 0.0],
                    disturbance: Disturbance::Step { d: 0.1, t0: 15.0 },
                    c: &[
                        [0.0, 0.0, 0.0],
                        [1.0, 0.5, 1.0],
                        [2.0, 0.5, 1.0],
                        [2.0, 1.0, 1.0],
                        [2.0, 1.0, 2.0],
                        [2.0, 1.0, 5.0],
                    ],
                    offset: None,
                },
                Shipped {
                    name: "iwp-cs4",
                    initial_state: [0.3, 0.0, 0.0, 0.0],
                    disturbance: Disturbance::Sine {
                        amplitude: 0.1,
                        omega: 2.0,
                        t0: 15.0,
                        phase: 0.0,
                    },
                    c: &[[0.0, 0.0, 0.0], [2.0, 1.0, 1.0], [2.0, 1.0, 5.0]],
                    offset: None,
                },
                Shipped {
                    name: "iwp-vd",
                    initial_state: [0.3, 0.0, 0.0, 0.0],
                    disturbance: Disturbance::VoltageOffset {
                        v_d: -2.0,
                        t0: 15.0,
                    },
                    c: &[[0.0, 0.0, 0.0], [2.0, 1.0, 1.0]],
                    // v_d = −2 V is d = −(kt/R) v_d = 0.23 N m.
                    offset: Some((2.0, 0.23)),
                },
            ],
        },
        System {
            system: "furuta",
            duration: 20.0,
            method: None,
            gains: &[
                ("g_g", 1.0),
                ("A", 0.4),
                ("a", 1.65e-3),
                ("P", 5e-4),
                ("K_v", 0.05),
                ("K_v_hat", 0.05),
            ],
            scenarios: vec![
                Shipped {
                    name: "furuta-cs2",
                    initial_state: [0.0, 0.2, 0.0, 0.0],
                    disturbance: Disturbance::Step { d: 0.005, t0: 10.0 },
                    c: FURUTA_C,
                    offset: None,
                },
                Shipped {
                    name: "furuta-vd",
                    initial_state: [0.0, 0.2, 0.0, 0.0],
                    disturbance: Disturbance::VoltageOffset {
                        v_d: -0.5,
                        t0: 10.0,
                    },
                    c: FURUTA_C,
                    // v_d = −0.5 V is d = −(kt/Rm) v_d = 0.0025 N m.
                    offset: Some((0.5, 0.0025)),
                },
            ],
        },
        System {
            system: "nxt",
            duration: 30.0,
            method: None,
            gains: &[
                ("g_g", 1.0),
                ("C", 2200.0),
                ("a", 0.005),
                ("P", 0.005),
                ("K_v", 1.0),
                ("K_v_hat", 1.0),
            ],
            scenarios: vec![
                Shipped {
                    name: "nxt-cs2",
                    // θ = φ + ψ = 0, ψ = 0.2 rad, at rest.
                    initial_state: [-0.2, 0.2, 0.0, 0.0],
                    disturbance: Disturbance::Step { d: 0.02, t0: 15.0 },
                    c: NXT_C,
                    offset: None,
                },
                Shipped {
                    name: "nxt-vd",
                    initial_state: [0.0, 0.0, 0.0, 0.0],
                    disturbance: Disturbance::VoltageOffset { v_d: -0.5, t0: 0.0 },
                    c: NXT_C,
                    // v_off = −0.5 V is d = −2α v_off = (n K_t / R_m) N m.
                    offset: Some((0.5, 0.317 / 6.69)),
                },
            ],
        },
    ]
}

fn load(name: &str) -> Scenario {
    load_scenario(name).unwrap_or_else(|e| panic!("{name}: {e:#}"))
}

#[test]
fn every_registered_system_declares_its_scenarios() {
    let t: Vec<&str> = table().iter().map(|s| s.system).collect();
    assert_eq!(t, idapbc_experiment::system::names());
}

#[test]
fn the_shipped_scenarios_say_what_their_docs_say() {
    for sys in table() {
        for sh in &sys.scenarios {
            let n = sh.name;
            let sc = load(n);
            assert_eq!(sc.system, sys.system, "{n}");
            assert_eq!((sc.duration, sc.output_dt), (sys.duration, 1e-3), "{n}");
            assert_eq!((sc.initial_state, sc.zeta0), (sh.initial_state, 0.0), "{n}");
            assert!(sc.actuator(None).unwrap().is_ideal(), "{n}");
            assert_eq!(sc.control, ControlMode::Continuous, "{n}");
            if let Some(m) = sys.method {
                assert_eq!(sc.integrator.method, m, "{n}");
            }
            assert!(sc.integrator.rtol <= 1e-10, "{n}: a tight integrator");
            let s = sc.system().unwrap();
            let c: Vec<[f64; 3]> = sc
                .cases
                .iter()
                .map(|k| ["c1", "c2", "c3"].map(|g| k.gain(s, g).unwrap()))
                .collect();
            assert_eq!(c, sh.c, "{n}");
            for k in &sc.cases {
                let got: Vec<(&str, f64)> = sys
                    .gains
                    .iter()
                    .map(|&(g, _)| (g, k.gain(s, g).unwrap()))
                    .collect();
                assert_eq!(got, sys.gains, "{n} case {}", k.number);
            }
            assert_eq!(sc.disturbance, sh.disturbance, "{n}");
            if let Some((v_d, d)) = sh.offset {
                let k = sc.sim_config().unwrap().plant.voltage_to_d();
                assert!((k * v_d - d).abs() < 1e-15, "{n}: d {}", k * v_d);
            }
        }
    }
}
