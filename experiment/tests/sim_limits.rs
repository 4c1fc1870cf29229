//! The integrator's limits in a closed-loop run (issue "Robustness"): a step size that
//! underflows, a state that diverges (adaptive and fixed step, continuous and sampled
//! control), and a step budget that runs out each stop the run with the named `SimError`,
//! whose fields and message give the time and the state (and ζ), and never with a panic or a
//! trajectory full of NaN. (The controller-side failures, a controller out of its domain and a
//! NaN voltage, are in `sim_errors.rs`.)

use std::sync::Arc;

use idapbc_experiment::*;
use plant::{Method, PlantSpec, State};

/// The paper's cart-pole from the spec's initial state (0.1, 0.3, 0, 0).
fn config(duration: f64) -> SimConfig {
    let plant = (plant::systems::uips::FAMILY.build)(&PlantSpec::default()).unwrap();
    SimConfig {
        initial_state: [0.1, 0.3, 0.0, 0.0],
        ..SimConfig::new(Arc::from(plant), duration)
    }
}

/// A fixed voltage, ζ̇ = 0.
struct Volts(f64);
impl ContinuousController for Volts {
    fn eval(&mut self, _t: f64, _m: State, _z: f64) -> Result<ControlOutput, ControlError> {
        Ok(ControlOutput {
            v: self.0,
            zeta_dot: 0.0,
            u1: 0.0,
        })
    }
}

/// `v = 1e4 ẋ³`: finite-time blow-up of ẋ.
struct Explosive;
impl ContinuousController for Explosive {
    fn eval(&mut self, _t: f64, m: State, _z: f64) -> Result<ControlOutput, ControlError> {
        Ok(ControlOutput {
            v: 1e4 * m[2].powi(3),
            zeta_dot: 0.0,
            u1: 0.0,
        })
    }
}

/// The message names `t` exactly as the error's field, and the state as `{:?}`.
fn names_time_and_state(e: &SimError, t: f64, state: &State) {
    let msg = e.to_string();
    assert!(msg.contains(&format!("t = {t}")), "{msg}");
    assert!(msg.contains(&format!("state {state:?}")), "{msg}");
    assert!(msg.contains("zeta"), "{msg}");
    assert_eq!(e.time(), Some(t), "{msg}");
}

#[test]
fn step_size_underflow_names_the_time_and_the_state() {
    // A tolerance that the pendulum in motion cannot meet with steps >= h_min.
    let mut cfg = config(1.0);
    cfg.initial_state = [0.0, 0.3, 0.5, -2.0];
    cfg.integrator.rtol = 1e-14;
    cfg.integrator.atol = 1e-16;
    cfg.integrator.h_min = 1e-3;
    cfg.integrator.h_max = 1e-2;
    for mode in [ControlMode::Continuous, ControlMode::Sampled { fs: 50.0 }] {
        cfg.mode = mode;
        let e = simulate(&cfg, &mut Volts(1.0)).unwrap_err();
        match &e {
            SimError::StepSizeUnderflow {
                t,
                h,
                h_min,
                state,
                zeta,
            } => {
                assert!(
                    *h < *h_min && *h_min >= 1e-3,
                    "{mode:?}: h {h} h_min {h_min}"
                );
                assert!((0.0..1.0).contains(t), "{mode:?}: t {t}");
                assert!(state.iter().all(|v| v.is_finite()), "{mode:?}: {state:?}");
                assert!(zeta.is_finite(), "{mode:?}: zeta {zeta}");
                names_time_and_state(&e, *t, state);
                assert!(e.to_string().contains("fell below h_min"), "{e}");
            }
            other => panic!("{mode:?}: {other}"),
        }
    }
}

#[test]
fn a_diverging_state_stops_the_run_with_time_and_state_in_every_mode() {
    // Adaptive and fixed step, continuous control: ẋ blows up in finite time.
    for method in [Method::Dopri5, Method::Rk4] {
        let mut cfg = config(1.0);
        cfg.initial_state = [0.0, 0.0, 1.0, 0.0];
        cfg.integrator.method = method;
        let e = simulate(&cfg, &mut Explosive).unwrap_err();
        match &e {
            SimError::StepSizeUnderflow { t, state, .. } => {
                assert!(*t > 0.0 && *t < 1e-2, "{method:?}: t {t}");
                assert!(state[2].abs() > 100.0, "{method:?}: {state:?}");
                names_time_and_state(&e, *t, state);
            }
            SimError::NonFinite { t, state, what, .. } => {
                assert!(*t > 0.0 && *t < 1e-2, "{method:?}: t {t}");
                // The plant's state or derivative, or the controller's voltage, overflowed.
                assert!(["state or derivative", "v"].contains(what), "{what}");
                assert!(
                    state[2].abs() > 100.0 || !state[2].is_finite(),
                    "{method:?}: {state:?}"
                );
                names_time_and_state(&e, *t, state);
            }
            other => panic!("{method:?}: {other}"),
        }
    }
    // Sampled control: a huge held voltage drives the plant state to overflow within a sample.
    let mut cfg = config(1.0);
    cfg.mode = ControlMode::Sampled { fs: 100.0 };
    let e = simulate(&cfg, &mut Volts(1e300)).unwrap_err();
    match &e {
        SimError::NonFinite { t, state, .. } | SimError::StepSizeUnderflow { t, state, .. } => {
            assert!(*t >= 0.0 && *t < 1.0, "t {t}");
            names_time_and_state(&e, *t, state);
        }
        other => panic!("sampled: {other}"),
    }
}

#[test]
fn an_exhausted_step_budget_names_the_time_and_the_state() {
    for (method, mode) in [
        (Method::Dopri5, ControlMode::Continuous),
        (Method::Rk4, ControlMode::Continuous),
        (Method::Rk4, ControlMode::Sampled { fs: 100.0 }),
    ] {
        let mut cfg = config(1.0);
        cfg.integrator.method = method;
        cfg.integrator.max_steps = 25;
        cfg.mode = mode;
        let e = simulate(&cfg, &mut Volts(0.5)).unwrap_err();
        match &e {
            SimError::TooManySteps {
                t,
                state,
                max_steps,
                ..
            } => {
                assert_eq!(*max_steps, 25);
                assert!(*t > 0.0 && *t < 1.0, "{method:?} {mode:?}: t {t}");
                assert!(state.iter().all(|v| v.is_finite()));
                names_time_and_state(&e, *t, state);
            }
            other => panic!("{method:?} {mode:?}: {other}"),
        }
    }
}

#[test]
fn hostile_configurations_are_refused_before_the_run() {
    let base = config(1.0);
    let cases: Vec<(&str, SimConfig)> = vec![
        (
            "NaN initial state",
            SimConfig {
                initial_state: [0.0, f64::NAN, 0.0, 0.0],
                ..base.clone()
            },
        ),
        (
            "inf zeta0",
            SimConfig {
                zeta0: f64::INFINITY,
                ..base.clone()
            },
        ),
        (
            "zero duration",
            SimConfig {
                duration: 0.0,
                ..base.clone()
            },
        ),
        (
            "NaN output_dt",
            SimConfig {
                output_dt: f64::NAN,
                ..base.clone()
            },
        ),
        (
            "NaN sample rate",
            SimConfig {
                mode: ControlMode::Sampled { fs: f64::NAN },
                ..base.clone()
            },
        ),
        (
            "too many rows",
            SimConfig {
                duration: 1e6,
                output_dt: 1e-3,
                ..base.clone()
            },
        ),
    ];
    for (what, cfg) in cases {
        let e = simulate(&cfg, &mut Volts(0.0)).unwrap_err();
        assert!(matches!(e, SimError::BadConfig(_)), "{what}: {e}");
        assert_eq!(e.time(), None);
    }
    let mut cfg = base.clone();
    cfg.integrator.h_min = f64::NAN;
    assert!(matches!(
        simulate(&cfg, &mut Volts(0.0)),
        Err(SimError::Integrator(_))
    ));
    let mut cfg = base.clone();
    cfg.integrator.max_steps = 0;
    assert!(matches!(
        simulate(&cfg, &mut Volts(0.0)),
        Err(SimError::Integrator(_))
    ));
    // A bad physical parameter is refused when the plant is built, before any run.
    let spec: PlantSpec = toml::from_str("[overrides]\nm = nan").unwrap();
    let e = (plant::systems::uips::FAMILY.build)(&spec).unwrap_err();
    assert!(
        matches!(e, plant::PlantError::NonFinite { name: "m", .. }),
        "{e}"
    );
    drop(base);
}
