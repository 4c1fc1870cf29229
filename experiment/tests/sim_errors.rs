//! Simulation failures with toy controllers (no control law needed): a controller out of its
//! domain, a diverging closed loop and a NaN voltage each stop the run with a named error, the
//! time and the state. The closed-loop runs with the real generated controller are in
//! `tests/tests/case_studies.rs`.

use std::sync::Arc;

use idapbc_experiment::*;
use plant::{PlantSpec, State};

/// The paper's cart-pole from the spec's initial state (0.1, 0.3, 0, 0).
fn config(duration: f64) -> SimConfig {
    let plant = (plant::systems::uips::FAMILY.build)(&PlantSpec::default()).unwrap();
    SimConfig {
        initial_state: [0.1, 0.3, 0.0, 0.0],
        ..SimConfig::new(Arc::from(plant), duration)
    }
}

/// Open loop (v = 0) with a domain limit like the controller's |θ| < θ_max.
struct Limited {
    theta_max: f64,
}
impl ContinuousController for Limited {
    fn eval(&mut self, _t: f64, m: State, _z: f64) -> Result<ControlOutput, ControlError> {
        if m[1].abs() >= self.theta_max {
            return Err(ControlError::OutOfDomain(format!("theta {}", m[1])));
        }
        Ok(ControlOutput {
            v: 0.0,
            zeta_dot: 0.0,
            u1: 0.0,
        })
    }
}

#[test]
fn falling_pendulum_stops_with_the_controller_error_time_and_state() {
    let mut cfg = config(5.0);
    for mode in [ControlMode::Continuous, ControlMode::Sampled { fs: 1000.0 }] {
        cfg.mode = mode;
        let err = simulate(&cfg, &mut Limited { theta_max: 1.0 }).unwrap_err();
        let msg = err.to_string();
        match &err {
            SimError::Controller {
                t, state, cause, ..
            } => {
                assert!(matches!(cause, ControlError::OutOfDomain(_)));
                assert!(*t > 0.05 && *t < 5.0, "{mode:?}: t {t}");
                let tol = if mode == ControlMode::Continuous {
                    1e-6
                } else {
                    1e-2
                };
                assert!(
                    state[1] >= 1.0 && state[1] < 1.0 + tol,
                    "{mode:?}: theta {}",
                    state[1]
                );
                assert!(msg.contains(&format!("t = {t}")), "{msg}");
                assert!(msg.contains("outside the controller's domain"), "{msg}");
            }
            other => panic!("{mode:?}: {other}"),
        }
        assert!(err.time().is_some());
    }
}

/// `v = 1e4 ẋ³`: finite-time blow-up.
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

#[test]
fn diverging_closed_loop_stops_with_time_and_state() {
    let mut cfg = config(1.0);
    cfg.initial_state = [0.0, 0.0, 1.0, 0.0];
    let err = simulate(&cfg, &mut Explosive).unwrap_err();
    match err {
        SimError::StepSizeUnderflow { t, state, .. } | SimError::NonFinite { t, state, .. } => {
            assert!(t > 0.0 && t < 1e-3, "t {t}");
            assert!(state[2].abs() > 100.0 || !state[2].is_finite(), "{state:?}");
        }
        other => panic!("{other}"),
    }
}

#[test]
fn nan_from_the_controller_is_an_error_not_a_value() {
    struct Nan;
    impl ContinuousController for Nan {
        fn eval(&mut self, t: f64, _m: State, _z: f64) -> Result<ControlOutput, ControlError> {
            let v = if t > 0.5 { f64::NAN } else { 0.0 };
            Ok(ControlOutput {
                v,
                zeta_dot: 0.0,
                u1: 0.0,
            })
        }
    }
    let mut cfg = config(1.0);
    cfg.initial_state = [0.0; 4];
    for mode in [ControlMode::Continuous, ControlMode::Sampled { fs: 100.0 }] {
        cfg.mode = mode;
        match simulate(&cfg, &mut Nan).unwrap_err() {
            SimError::NonFinite { t, what, .. } => {
                assert!(t > 0.5 && t < 0.52, "{mode:?} t {t}");
                assert_eq!(what, "v");
            }
            other => panic!("{mode:?}: {other}"),
        }
    }
}
