//! The paper's case studies (spec section 5) with the REAL generated controller, through the
//! CLI's glue, on the independent plant: the predictions of (21) and Remark 6, the CS3 and CS4
//! expectations, EXP with both actuators, integrator and sampling cross-checks, the plant's
//! model against the generated one, and a smoke test of `idapbc reproduce`.
//!
//! The predictions come from the generated `predictions` function; the only numbers typed here
//! are the spec's printed ones (x* ≈ 0.1256 m, u* ≈ 3.14, ζ* = 10, 5, 5, 2.5, 0.5).

use std::collections::BTreeMap;
use std::path::Path;

use controller::model::f64::Model;
use idapbc::glue::params_for;
use idapbc::reproduce_cmd;
use idapbc::simulate_cmd::{self, load_scenario, run_case, ActuatorChoice, Variant};
use plant::metrics::{oscillation_amplitude, steady_state};
use plant::{
    Actuator, Case, ControlMode, Convention, Method, Plant, PlantParams, Scenario, Sensor,
    SimConfig, SimError, Trajectory, CSV_HEADER,
};

fn variant(name: &str) -> Variant {
    Variant::new(name, load_scenario(name).unwrap(), None).unwrap()
}

fn run_all(v: &Variant) -> BTreeMap<u32, Trajectory> {
    let cases: Vec<u32> = v.scenario.cases.iter().map(|c| c.number).collect();
    simulate_cmd::run_variant(v, &cases, simulate_cmd::default_threads(), &|_| {}).unwrap()
}

fn model(v: &Variant, case: &Case) -> Model {
    Model::new(&params_for(&v.config.params, case))
}

fn last(y: &[f64]) -> f64 {
    *y.last().unwrap()
}

/// Largest difference of x, θ, ζ between two runs on the same grid.
fn max_diff(a: &Trajectory, b: &Trajectory) -> f64 {
    assert_eq!(a.len(), b.len());
    let m = |p: &[f64], q: &[f64]| {
        p.iter()
            .zip(q)
            .map(|(u, v)| (u - v).abs())
            .fold(0.0, f64::max)
    };
    m(&a.x, &b.x)
        .max(m(&a.theta, &b.theta))
        .max(m(&a.zeta, &b.zeta))
}

#[test]
fn cs2_meets_21_and_remark_6() {
    let v = variant("cs2");
    let d = 0.1;
    let trajs = run_all(&v);
    let spec_zeta = [10.0, 5.0, 5.0, 2.5, 0.5];
    for case in &v.scenario.cases {
        let n = case.number;
        let tr = &trajs[&n];
        assert_eq!(
            tr.len(),
            30_001,
            "case {n}: a row every 1 ms, 0..30 s inclusive"
        );
        // Before the step at 15 s there is no disturbance; from it on, d = 0.1.
        assert_eq!(tr.d[14_999], 0.0);
        assert_eq!(tr.d[15_000], d);
        let m = model(&v, case);
        let p = m.predictions(d);
        let u_star = m.g_d(0.0, 0.0) * d;
        assert!((p.u_star - u_star).abs() < 1e-15, "u* is g_d(0) d");
        // The spec prints u* ≈ 3.14 (not π).
        assert_eq!(
            (u_star * 100.0).round(),
            314.0,
            "spec: u* ≈ 3.14, got {u_star}"
        );
        let (x, th, z, u1) = (last(&tr.x), last(&tr.theta), last(&tr.zeta), last(&tr.u1));
        assert!(
            (u1 - u_star).abs() < 1e-3,
            "case {n}: u1(T) {u1} vs g_d(0) d {u_star}"
        );
        if case.is_plain_ida_pbc() {
            assert!(
                (p.x_star - 0.1256).abs() < 1e-4,
                "spec: x* ≈ 0.1256 m, got {}",
                p.x_star
            );
            assert!(
                (x - p.x_star).abs() < 1e-3,
                "case {n}: x(T) {x} vs x* {}",
                p.x_star
            );
            // Measured: 5e-9 and 2e-15; a much tighter bound than the brief's 1e-3.
            assert!(
                (x - p.x_star).abs() < 1e-6,
                "case {n}: x(T) {x} vs x* {}",
                p.x_star
            );
            assert!(th.abs() < 1e-4, "case {n}: θ(T) {th}");
        } else {
            let zeta_star = p.zeta_star;
            assert!(
                (zeta_star - spec_zeta[(n - 2) as usize]).abs() < 1e-12,
                "case {n}: ζ* {zeta_star}"
            );
            assert!(
                x.abs() < 1e-4 && th.abs() < 1e-4,
                "case {n}: x(T) {x}, θ(T) {th}"
            );
            assert!(
                (z - zeta_star).abs() < 1e-3,
                "case {n}: ζ(T) {z} vs ζ* {zeta_star}"
            );
        }
    }
}

#[test]
fn cs3_gap_shrinks_as_c2_grows() {
    let v = variant("cs3");
    let trajs = run_all(&v);
    let paired: Vec<u32> = v
        .scenario
        .cases
        .iter()
        .filter(|c| c.compare_to.is_some())
        .map(|c| c.number)
        .collect();
    assert_eq!(paired, [1, 3, 5]);
    let s = simulate_cmd::summary(&v, &paired, &trajs, &|_| None).unwrap();
    let c2: Vec<f64> = paired
        .iter()
        .map(|n| v.scenario.case(*n).unwrap().c2)
        .collect();
    assert!(c2[0] < c2[1] && c2[1] < c2[2], "{c2:?}");
    for signal in ["x", "theta", "zeta"] {
        for metric in ["nmae", "nrmse"] {
            let vals: Vec<f64> = s
                .cases
                .iter()
                .map(|c| {
                    let m = c.metrics.iter().find(|m| m.signal == signal).unwrap();
                    assert_eq!(m.reference, format!("case {}", c.case + 1));
                    let n = if metric == "nmae" { &m.nmae } else { &m.nrmse };
                    n.value().unwrap()
                })
                .collect();
            assert!(
                vals[0] > vals[1] && vals[1] > vals[2],
                "{metric} of {signal}: {vals:?}"
            );
        }
    }
}

#[test]
fn cs4_oscillation_is_bounded_and_shrinks_with_c3() {
    let v = variant("cs4");
    let trajs = run_all(&v);
    let w = v.scenario.metrics.oscillation_window.unwrap();
    let mut amps = vec![];
    for case in &v.scenario.cases {
        let tr = &trajs[&case.number];
        assert_eq!(tr.d[15_000], 0.2 * 30f64.sin());
        amps.push(oscillation_amplitude(&tr.t, &tr.x, w).unwrap());
    }
    let c3: Vec<f64> = v.scenario.cases.iter().map(|c| c.c3).collect();
    assert!(c3.windows(2).all(|p| p[0] < p[1]), "{c3:?}");
    // Not rejected (a residual oscillation remains), bounded, smaller as c3 grows.
    assert!(amps.iter().all(|&a| a > 1e-6 && a < 0.05), "{amps:?}");
    assert!(amps[0] > amps[1] && amps[1] > amps[2], "{amps:?}");
}

#[test]
fn exp_with_the_ideal_actuator_meets_21_and_remark_6_with_the_rig_values() {
    let sc = load_scenario("exp").unwrap();
    let v = Variant::new("exp-ideal", sc, Some(ActuatorChoice::Ideal)).unwrap();
    assert!(v.config.actuator.is_ideal());
    assert_eq!(v.config.params, PlantParams::rig());
    let p = v.config.params;
    // A voltage offset v_d = −2 V is d = −(kt/R) v_d (spec section 1).
    let d = -(p.kt / p.R) * -2.0;
    assert_eq!(simulate_cmd::constant_d(&v).unwrap(), Some(d));
    let trajs = run_all(&v);
    for case in &v.scenario.cases {
        let n = case.number;
        let tr = &trajs[&n];
        assert_eq!(tr.len(), 60_001);
        assert!((last(&tr.d) - d).abs() < 1e-15);
        assert!((last(&tr.v_motor) - (last(&tr.v) - 2.0)).abs() < 1e-12);
        let pr = model(&v, case).predictions(d);
        let (x, th, z, u1) = (last(&tr.x), last(&tr.theta), last(&tr.zeta), last(&tr.u1));
        assert!(
            (u1 - pr.u_star).abs() < 1e-3,
            "case {n}: u1 {u1} vs u* {}",
            pr.u_star
        );
        assert!(th.abs() < 1e-6, "case {n}: θ {th}");
        if case.is_plain_ida_pbc() {
            assert!(
                (x - pr.x_star).abs() < 1e-6,
                "case {n}: x {x} vs x* {}",
                pr.x_star
            );
        } else {
            assert!(x.abs() < 1e-6, "case {n}: x {x}");
            assert!(
                (z - pr.zeta_star).abs() < 1e-3 * pr.zeta_star,
                "case {n}: ζ {z} vs ζ* {}",
                pr.zeta_star
            );
        }
    }
}

#[test]
fn rig_dead_zone_leaves_an_oscillation_the_ideal_actuator_does_not() {
    let sc = load_scenario("exp").unwrap();
    let rig = Variant::new("exp", sc.clone(), None).unwrap();
    assert_eq!(rig.config.actuator, Actuator::rig());
    assert!(matches!(rig.config.mode, ControlMode::Sampled { .. }));
    let ideal = Variant::new("exp-ideal", sc, Some(ActuatorChoice::Ideal)).unwrap();
    let case = &rig.scenario.cases[1];
    let a = run_case(&rig.config, case).unwrap();
    let b = run_case(&ideal.config, case).unwrap();
    // The motor only ever sees 0 or 2..12 V in magnitude; the command does exceed 12 V.
    assert!(a
        .v_motor
        .iter()
        .all(|&v| v == 0.0 || (2.0..=12.0).contains(&v.abs())));
    assert!(
        a.v.iter().any(|v| v.abs() > 12.0),
        "saturation never active"
    );
    let amp_rig = oscillation_amplitude(&a.t, &a.x, 10.0).unwrap();
    let amp_ideal = oscillation_amplitude(&b.t, &b.x, 10.0).unwrap();
    assert!(amp_rig > 5e-3, "rig amplitude {amp_rig}");
    assert!(amp_ideal < 1e-5, "ideal amplitude {amp_ideal}");
}

#[test]
fn dopri5_and_rk4_at_a_tenth_of_a_millisecond_agree_on_cs2() {
    let v = variant("cs2");
    let mut rk = v.config.clone();
    rk.integrator.method = Method::Rk4;
    rk.integrator.h = 1e-4;
    let cases: Vec<&Case> = v.scenario.cases.iter().collect();
    let errs = simulate_cmd::parallel_map(cases.len(), simulate_cmd::default_threads(), &|i| {
        let a = run_case(&v.config, cases[i]).unwrap();
        let b = run_case(&rk, cases[i]).unwrap();
        max_diff(&a, &b)
    });
    assert!(
        errs.iter().all(|&e| e < 1e-6),
        "max |dopri5 − rk4| per case: {errs:?}"
    );
}

#[test]
fn sampled_control_converges_to_the_continuous_run() {
    let v = variant("cs2");
    let mut cfg = v.config.clone();
    cfg.duration = 20.0;
    let case = &v.scenario.cases[2];
    let a = run_case(&cfg, case).unwrap();
    let errs: Vec<f64> = [200.0, 2000.0]
        .iter()
        .map(|&fs| {
            let mut s = cfg.clone();
            s.mode = ControlMode::Sampled { fs };
            max_diff(&a, &run_case(&s, case).unwrap())
        })
        .collect();
    // Zero-order hold and forward-Euler ζ: first order in 1/f_s (ζ dominates).
    let ratio = errs[0] / errs[1];
    assert!(ratio > 5.0 && ratio < 20.0, "{errs:?}");
    assert!(errs[1] < 0.05, "{errs:?}");
}

#[test]
fn continuous_dopri5_with_a_dead_zone_is_refused_and_rk4_runs() {
    let v = variant("exp");
    let mut cfg = v.config.clone();
    cfg.mode = ControlMode::Continuous;
    cfg.duration = 20.0;
    let case = &v.scenario.cases[0];
    let err = run_case(&cfg, case).unwrap_err();
    assert_eq!(
        err.downcast_ref::<SimError>(),
        Some(&SimError::DeadZoneNeedsFixedStep),
        "{err:#}"
    );
    cfg.integrator.method = Method::Rk4;
    let tr = run_case(&cfg, case).unwrap();
    assert_eq!(tr.len(), 20_001);
}

#[test]
fn sensor_noise_is_seeded_and_reaches_the_controller() {
    let v = variant("cs2");
    let mut cfg = v.config.clone();
    cfg.duration = 16.0;
    cfg.mode = ControlMode::Sampled { fs: 1000.0 };
    cfg.sensor = Sensor {
        theta_counts_per_rev: Some(4096),
        x_counts_per_rev: Some(2048),
        noise_std: [0.0, 0.0, 1e-3, 1e-2],
        seed: 42,
    };
    let case = &v.scenario.cases[0];
    let run = |cfg: &SimConfig| run_case(cfg, case).unwrap();
    let a = run(&cfg);
    assert_eq!(a, run(&cfg), "same seed, same run");
    let mut other = cfg.clone();
    other.sensor.seed = 43;
    assert_ne!(a.v, run(&other).v);
    // Still balanced, near the ideal run.
    let mut ideal = cfg.clone();
    ideal.sensor = Sensor::ideal();
    let i = run(&ideal);
    let ss_a = steady_state(&a.t, &a.theta, 0.5).unwrap();
    let ss_i = steady_state(&i.t, &i.theta, 0.5).unwrap();
    assert!((ss_a - ss_i).abs() < 5e-3, "{ss_a} vs {ss_i}");
    assert!(a.v.iter().zip(&i.v).any(|(p, q)| (p - q).abs() > 1e-3));
}

/// xorshift64*: seeded, dependency-free.
struct Rng(u64);
impl Rng {
    fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        let u = (self.0.wrapping_mul(0x2545_F491_4F6C_DD1D) >> 11) as f64 / (1u64 << 53) as f64;
        lo + (hi - lo) * u
    }
}

#[test]
fn the_plants_model_equals_the_generated_one() {
    // The plant restates (9) by hand; the controller's f1, g1 (and f2, g2, g_d) come from the
    // design script. They must agree in the paper's convention, for both parameter presets.
    let sc = load_scenario("cs2").unwrap();
    let case = &sc.cases[1];
    let mut rng = Rng(0x5eed_1234_abcd_0001);
    for params in [PlantParams::paper(), PlantParams::rig()] {
        let plant = Plant::new(params, Convention::Paper).unwrap();
        let m = Model::new(&params_for(&params, case));
        let rel = |a: f64, b: f64| (a - b).abs() / (1.0 + a.abs().max(b.abs()));
        let mut worst = 0.0f64;
        for _ in 0..2000 {
            let s = [
                rng.uniform(-1.0, 1.0),
                rng.uniform(-1.5, 1.5),
                rng.uniform(-2.0, 2.0),
                rng.uniform(-6.0, 6.0),
            ];
            let t = plant.terms(&s);
            for (a, b) in [
                (t.f1, m.f1(s[0], s[1], s[2], s[3])),
                (t.g1, m.g1(s[0], s[1])),
                (t.f2, m.f2(s[0], s[1], s[2], s[3])),
                (t.g2, m.g2(s[0], s[1])),
                (t.g_d, m.g_d(s[0], s[1])),
            ] {
                assert!(a.is_finite() && b.is_finite());
                worst = worst.max(rel(a, b));
            }
        }
        assert!(worst < 1e-12, "worst relative difference {worst:e}");
    }
}

const TINY: &str = r#"
name = "tiny"
description = "smoke test: a short CS2-like run"
duration = 0.5
output_dt = 0.001
initial_state = [0.05, 0.1, 0.0, 0.0]
[plant]
preset = "paper"
[disturbance]
kind = "step"
d = 0.1
t0 = 0.2
[metrics]
signals = ["x", "theta", "zeta"]
steady_state_window = 0.1
oscillation_window = 0.2
[[cases]]
number = 1
label = "iIDA-PBC K_v=3"
compare_to = 2
k = 5.0
P = 10.0
K_v = 3.0
K_v_hat = 25.0
c1 = 0.2
c2 = 0.1
c3 = 1.0
[[cases]]
number = 2
label = "iIDA-PBC K_v=25"
k = 5.0
P = 10.0
K_v = 25.0
K_v_hat = 25.0
c1 = 0.2
c2 = 0.1
c3 = 1.0
[[cases]]
number = 3
label = "IDA-PBC"
k = 5.0
P = 10.0
K_v = 25.0
K_v_hat = 25.0
c1 = 0.0
c2 = 0.0
c3 = 0.0
"#;

fn tiny_plan() -> Vec<Variant> {
    let sc = Scenario::from_toml_str(TINY).unwrap();
    // The dead zone needs a fixed step in continuous mode.
    let mut rk4 = sc.clone();
    rk4.integrator.method = Method::Rk4;
    vec![
        Variant::new("tiny", sc, None).unwrap(),
        Variant::new("tiny-rig", rk4, Some(ActuatorChoice::Rig)).unwrap(),
    ]
}

fn read(p: &Path) -> String {
    std::fs::read_to_string(p).unwrap_or_else(|e| panic!("{}: {e}", p.display()))
}

#[test]
fn reproduce_smoke_test_on_a_tiny_scenario() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    let plan = tiny_plan();
    let o = reproduce_cmd::reproduce(&plan, &out, false).unwrap();
    assert_eq!(o.csvs.len(), 6);
    for name in ["tiny", "tiny-rig"] {
        for n in 1..=3 {
            let csv = read(&out.join(format!("{name}-case{n}.csv")));
            let mut lines = csv.lines();
            assert_eq!(lines.next(), Some("t,x,theta,x_dot,theta_dot,zeta,u1,v,d"));
            assert_eq!(CSV_HEADER, "t,x,theta,x_dot,theta_dot,zeta,u1,v,d");
            let rows: Vec<Vec<f64>> = lines
                .map(|l| l.split(',').map(|f| f.parse::<f64>().unwrap()).collect())
                .collect();
            assert_eq!(rows.len(), 501, "a row every 1 ms, 0..0.5 s inclusive");
            for (i, r) in rows.iter().enumerate() {
                assert_eq!(r.len(), 9);
                assert!(
                    (r[0] - i as f64 * 1e-3).abs() < 1e-12,
                    "row {i}: t {}",
                    r[0]
                );
                assert!(r.iter().all(|v| v.is_finite()));
            }
            assert_eq!(rows[500][0], 0.5);
            assert_eq!(
                (rows[199][8], rows[200][8]),
                (0.0, 0.1),
                "d switches on at 0.2 s"
            );
        }
        let svg = read(&out.join("figures").join(format!("{name}.svg")));
        assert!(
            svg.starts_with("<svg") || svg.contains("<svg"),
            "not an SVG"
        );
        for label in [
            "t [s]",
            "x [m]",
            "θ [rad]",
            "ζ [m/s]",
            "u1 [m/s²]",
            "v (commanded) [V]",
            "1: iIDA-PBC K_v=3",
            "3: IDA-PBC",
        ] {
            assert!(svg.contains(label), "{name}.svg lacks the label {label:?}");
        }
        assert!(svg.contains("<text"), "labels are SVG text");
        assert!(svg.contains("stroke-dasharray") || svg.matches("<polyline").count() > 15);
    }
    let report = read(&o.report);
    for needle in [
        "## Predictions of (21) and Remark 6",
        "| case | label | d | x* [m] | x [m] | θ [rad] | ζ* [m/s] | ζ [m/s] | u* [m/s²] | u1 [m/s²] |",
        "| case | label | reference | NMAE x | NRMSE x | NMAE θ | NRMSE θ | NMAE ζ | NRMSE ζ |",
        "| 1 | iIDA-PBC K_v=3 | case 2 |",
        "Residual oscillation amplitude",
        "## tiny: ideal and rig actuator",
        "![tiny trajectories](figures/tiny.svg)",
        "![tiny-rig trajectories](figures/tiny-rig.svg)",
    ] {
        assert!(report.contains(needle), "report.md lacks {needle:?}:\n{report}");
    }
    assert!(
        !report.contains("NaN") && !report.contains("inf"),
        "{report}"
    );
    // summary.json: every variant and case; undefined metrics say why instead of a NaN.
    let json: serde_json::Value = serde_json::from_str(&read(&out.join("summary.json"))).unwrap();
    let variants = json.as_array().unwrap();
    assert_eq!(variants.len(), 2);
    assert_eq!(variants[0]["cases"].as_array().unwrap().len(), 3);
    assert!(
        variants[0]["cases"][2]["predictions"]["x"]
            .as_f64()
            .unwrap()
            > 0.0
    );

    // Deterministic: a second run gives the same bytes.
    let out2 = dir.path().join("out2");
    reproduce_cmd::reproduce(&plan, &out2, false).unwrap();
    for f in [
        "report.md",
        "summary.json",
        "tiny-case1.csv",
        "tiny-rig-case3.csv",
        "figures/tiny.svg",
    ] {
        assert_eq!(
            read(&out.join(f)),
            read(&out2.join(f)),
            "{f} differs between runs"
        );
    }
}

#[test]
fn bad_input_gets_a_named_error() {
    let e = simulate_cmd::resolve_scenario("no-such-scenario")
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("no scenario named `no-such-scenario`") && e.contains("cs2"),
        "{e}"
    );
    let e = simulate_cmd::resolve_scenario("/nonexistent/x.toml")
        .unwrap_err()
        .to_string();
    assert!(e.contains("does not exist"), "{e}");
    let e = simulate_cmd::check_name("../evil").unwrap_err().to_string();
    assert!(e.contains("file name"), "{e}");
    // A bad scenario file: the plant's named error, with the path.
    let dir = tempfile::tempdir().unwrap();
    let bad = dir.path().join("bad.toml");
    std::fs::write(&bad, TINY.replace("k = 5.0", "k = -5.0")).unwrap();
    let e = format!("{:#}", load_scenario(bad.to_str().unwrap()).unwrap_err());
    assert!(e.contains("bad.toml") && e.contains("gain k"), "{e}");
    // --actuator rig on a continuous Dopri5 scenario: refused by name, not a stall.
    let sc = Scenario::from_toml_str(TINY).unwrap();
    let e = format!(
        "{:#}",
        Variant::new("tiny", sc, Some(ActuatorChoice::Rig)).unwrap_err()
    );
    assert!(
        e.contains("--actuator rig") && e.contains("dead zone"),
        "{e}"
    );
    // A missing case.
    let v = variant("cs2");
    let e = format!(
        "{:#}",
        simulate_cmd::run_variant(&v, &[9], 1, &|_| {}).unwrap_err()
    );
    assert!(
        e.contains("no case 9") && e.contains("1, 2, 3, 4, 5, 6"),
        "{e}"
    );
    // Out of the law's domain: the controller's error, with time and state, not a NaN.
    let mut cfg = v.config.clone();
    cfg.initial_state = [0.0, 1.45, 0.0, 60.0];
    cfg.duration = 2.0;
    match run_case(&cfg, &v.scenario.cases[0]) {
        Ok(t) => panic!(
            "left the domain and came back? θ max {}",
            t.theta.iter().fold(0.0f64, |m, v| m.max(v.abs()))
        ),
        Err(e) => {
            let e = format!("{e:#}");
            assert!(
                e.contains("case 1") && e.contains("outside the controller's domain"),
                "{e}"
            );
            assert!(!e.contains("NaN"), "{e}");
        }
    }
}
