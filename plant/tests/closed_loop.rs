//! Closed-loop runs of the plant with the test-only reference law of spec
//! §3–4, against the predictions of spec §5: (21) and Remark 6. They check
//! the plant, the disturbance sign and the simulation plumbing together.

mod support;

use plant::metrics::{nmae, oscillation_amplitude, steady_state};
use plant::*;
use support::RefController;

fn load(name: &str) -> Scenario {
    Scenario::load(format!(
        "{}/../scenarios/{name}.toml",
        env!("CARGO_MANIFEST_DIR")
    ))
    .unwrap()
}

fn gd0(p: &PlantParams) -> f64 {
    Plant::new(*p, Convention::Paper)
        .unwrap()
        .terms(&[0.0; 4])
        .g_d
}

fn last(v: &[f64]) -> f64 {
    *v.last().unwrap()
}

#[test]
fn cs2_predictions_of_21_and_remark_6() {
    let sc = load("cs2");
    let cfg = sc.sim_config().unwrap();
    let d = 0.1;
    let gd = gd0(&cfg.params);
    for case in &sc.cases {
        let tr = simulate(&cfg, &mut RefController::new(cfg.params, case)).unwrap();
        assert_eq!(tr.len(), 30_001);
        let n = case.number;
        // u1 → g_d(0) d ≈ 3.14 in every case.
        assert!(
            (last(&tr.u1) - gd * d).abs() < 1e-4,
            "case {n}: u1 {}",
            last(&tr.u1)
        );
        assert!(last(&tr.theta).abs() < 1e-6, "case {n}");
        if case.is_plain_ida_pbc() {
            let x_star = 2.0 * gd * d / (case.P * case.k); // (21)
            assert!((x_star - 0.1256).abs() < 1e-4);
            assert!(
                (last(&tr.x) - x_star).abs() < 1e-5,
                "case {n}: x {}",
                last(&tr.x)
            );
        } else {
            let zeta_star = d / (case.c1 * case.c3); // Remark 6
            assert!(last(&tr.x).abs() < 1e-5, "case {n}: x {}", last(&tr.x));
            assert!(
                (last(&tr.zeta) - zeta_star).abs() < 1e-3 * zeta_star,
                "case {n}: zeta {} vs {zeta_star}",
                last(&tr.zeta)
            );
        }
        // Before the step at 15 s there is no disturbance; after it, d = 0.1.
        assert_eq!(tr.d[14_999], 0.0);
        assert_eq!(tr.d[15_000], d);
    }
}

#[test]
fn voltage_offset_matches_d_equals_minus_kt_over_r_vd() {
    // EXP with an ideal actuator and continuous control: (21) and Remark 6
    // with d = −(kt/R) v_d (spec §1).
    let sc = load("exp");
    let mut cfg = sc.sim_config().unwrap();
    cfg.actuator = Actuator::ideal();
    cfg.mode = ControlMode::Continuous;
    cfg.duration = 40.0;
    let p = cfg.params;
    let d = -(p.kt / p.R) * -2.0;
    let gd = gd0(&p);
    for case in [&sc.cases[0], &sc.cases[1]] {
        let tr = simulate(&cfg, &mut RefController::new(p, case)).unwrap();
        assert!((last(&tr.d) - d).abs() < 1e-15);
        assert_eq!(last(&tr.v_motor), last(&tr.v) - 2.0);
        if case.is_plain_ida_pbc() {
            let x_star = 2.0 * gd * d / (case.P * case.k);
            assert!(
                (last(&tr.x) - x_star).abs() < 1e-5,
                "x {} vs {x_star}",
                last(&tr.x)
            );
        } else {
            let zeta_star = d / (case.c1 * case.c3);
            assert!((last(&tr.zeta) - zeta_star).abs() < 1e-3 * zeta_star);
            assert!(last(&tr.x).abs() < 1e-5);
        }
    }
}

#[test]
fn rig_dead_zone_leaves_an_oscillation_the_ideal_actuator_does_not() {
    let sc = load("exp");
    let cfg = sc.sim_config().unwrap(); // sampled 1 kHz, rig actuator
    let case = &sc.cases[1];
    let tr = simulate(&cfg, &mut RefController::new(cfg.params, case)).unwrap();
    assert_eq!(tr.len(), 60_001);
    // The motor only ever sees 0 or 2..12 V in magnitude.
    assert!(tr
        .v_motor
        .iter()
        .all(|&v| v == 0.0 || (2.0..=12.0).contains(&v.abs())));
    assert!(
        tr.v.iter().any(|v| v.abs() > 12.0),
        "saturation never active"
    );
    let amp_rig = oscillation_amplitude(&tr.t, &tr.x, 10.0).unwrap();

    let mut ideal = cfg.clone();
    ideal.actuator = Actuator::ideal();
    let tr = simulate(&ideal, &mut RefController::new(cfg.params, case)).unwrap();
    let amp_ideal = oscillation_amplitude(&tr.t, &tr.x, 10.0).unwrap();
    assert!(amp_rig > 5e-3, "rig amplitude {amp_rig}");
    assert!(amp_ideal < 1e-5, "ideal amplitude {amp_ideal}");
}

#[test]
fn dopri5_rk4_and_fine_sampling_agree() {
    let sc = load("cs2");
    let mut cfg = sc.sim_config().unwrap();
    cfg.duration = 20.0;
    let case = &sc.cases[2];
    let run = |cfg: &SimConfig| simulate(cfg, &mut RefController::new(cfg.params, case)).unwrap();
    let a = run(&cfg);
    let mut rk = cfg.clone();
    rk.integrator.method = Method::Rk4;
    rk.integrator.h = 1e-4;
    let b = run(&rk);
    let diff = |p: &Trajectory, q: &Trajectory| {
        let m = |a: &[f64], b: &[f64]| {
            a.iter()
                .zip(b)
                .map(|(u, v)| (u - v).abs())
                .fold(0.0, f64::max)
        };
        m(&p.x, &q.x)
            .max(m(&p.theta, &q.theta))
            .max(m(&p.zeta, &q.zeta))
    };
    let e = diff(&a, &b);
    assert!(e < 1e-7, "dopri5 vs rk4: {e}");
    // Sampled-data control converges to the continuous run as f_s grows
    // (ZOH and Euler ζ errors are O(1/f_s)).
    let mut errs = vec![];
    for fs in [200.0, 2000.0] {
        let mut s = cfg.clone();
        s.mode = ControlMode::Sampled { fs };
        errs.push(diff(&a, &run(&s)));
    }
    // Measured: 0.39 and 0.034 (ζ dominates), first order in 1/f_s.
    let ratio = errs[0] / errs[1];
    assert!(ratio > 5.0 && ratio < 20.0, "{errs:?}");
    assert!(errs[1] < 0.05, "{errs:?}");
}

#[test]
fn cs3_gap_shrinks_as_c2_grows() {
    // Spec §5 CS3 expectation, via the scenario's compare_to pairs.
    let sc = load("cs3");
    let cfg = sc.sim_config().unwrap();
    let mut gaps = vec![];
    for case in sc.cases.iter().filter(|c| c.compare_to.is_some()) {
        let other = sc.case(case.compare_to.unwrap()).unwrap();
        let a = simulate(&cfg, &mut RefController::new(cfg.params, case)).unwrap();
        let b = simulate(&cfg, &mut RefController::new(cfg.params, other)).unwrap();
        gaps.push(nmae(&a.theta, &b.theta).unwrap());
    }
    assert!(gaps[0] > gaps[1] && gaps[1] > gaps[2], "{gaps:?}");
}

#[test]
fn cs4_oscillation_is_bounded_and_shrinks_with_c3() {
    let sc = load("cs4");
    let cfg = sc.sim_config().unwrap();
    let w = sc.metrics.oscillation_window.unwrap();
    let amps: Vec<f64> = sc
        .cases
        .iter()
        .map(|c| {
            let tr = simulate(&cfg, &mut RefController::new(cfg.params, c)).unwrap();
            assert_eq!(tr.d[15_000], 0.2 * 30f64.sin());
            oscillation_amplitude(&tr.t, &tr.x, w).unwrap()
        })
        .collect();
    assert!(amps.iter().all(|&a| a > 1e-6 && a < 0.05), "{amps:?}");
    assert!(amps[0] > amps[1] && amps[1] > amps[2], "{amps:?}");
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
    let mut cfg = SimConfig::new(5.0);
    for mode in [ControlMode::Continuous, ControlMode::Sampled { fs: 1000.0 }] {
        cfg.mode = mode;
        let err = simulate(&cfg, &mut Limited { theta_max: 1.0 }).unwrap_err();
        let msg = err.to_string();
        match &err {
            SimError::Controller {
                t, state, source, ..
            } => {
                assert!(matches!(source, ControlError::OutOfDomain(_)));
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
    let mut cfg = SimConfig::new(1.0);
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
    let mut cfg = SimConfig::new(1.0);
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

#[test]
fn continuous_dopri5_with_a_dead_zone_is_refused_and_rk4_runs() {
    let sc = load("exp");
    let mut cfg = sc.sim_config().unwrap();
    cfg.mode = ControlMode::Continuous;
    cfg.duration = 20.0;
    let case = &sc.cases[0];
    assert_eq!(
        simulate(&cfg, &mut RefController::new(cfg.params, case)).unwrap_err(),
        SimError::DeadZoneNeedsFixedStep
    );
    cfg.integrator.method = Method::Rk4;
    let tr = simulate(&cfg, &mut RefController::new(cfg.params, case)).unwrap();
    assert_eq!(tr.len(), 20_001);
}

#[test]
fn sensor_noise_is_seeded_and_reaches_the_controller() {
    let sc = load("cs2");
    let mut cfg = sc.sim_config().unwrap();
    cfg.duration = 16.0;
    cfg.mode = ControlMode::Sampled { fs: 1000.0 };
    cfg.sensor = Sensor {
        theta_counts_per_rev: Some(4096),
        x_counts_per_rev: Some(2048),
        noise_std: [0.0, 0.0, 1e-3, 1e-2],
        seed: 42,
    };
    let case = &sc.cases[0];
    let run = |cfg: &SimConfig| simulate(cfg, &mut RefController::new(cfg.params, case)).unwrap();
    let a = run(&cfg);
    let b = run(&cfg);
    assert_eq!(a, b, "same seed, same run");
    cfg.sensor.seed = 43;
    let c = run(&cfg);
    assert_ne!(a.v, c.v);
    // Still balanced, near the ideal run.
    let mut ideal = cfg.clone();
    ideal.sensor = Sensor::ideal();
    let i = run(&ideal);
    let ss_a = steady_state(&a.t, &a.theta, 0.5).unwrap();
    let ss_i = steady_state(&i.t, &i.theta, 0.5).unwrap();
    assert!((ss_a - ss_i).abs() < 5e-3, "{ss_a} vs {ss_i}");
    assert!(a.v.iter().zip(&i.v).any(|(p, q)| (p - q).abs() > 1e-3));
}
