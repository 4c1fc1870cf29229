//! The paper's case studies (docs/math/uips.md section 5) with the REAL generated controller,
//! through the experiment crate, on the independent plant: the predictions of (21) and
//! Remark 6, the CS3 and CS4 expectations, EXP with both actuators, integrator and sampling
//! cross-checks, and a smoke test of `idapbc reproduce`.
//!
//! The predictions come from the model file's `predictions`; the only numbers typed here are
//! the spec's printed ones (x* ≈ 0.1256 m, u* ≈ 3.14, ζ* = 10, 5, 5, 2.5, 0.5).

use std::collections::BTreeMap;
use std::path::Path;

use idapbc::reproduce_cmd;
use idapbc_experiment::metrics::{oscillation_amplitude, steady_state};
use idapbc_experiment::summary::{constant_d, summarize, summary, Predictions};
use idapbc_experiment::{
    load_scenario, run_case, run_variant, run_variant_case, Case, ControlMode, Prepared, Scenario,
    SimConfig, SimError, Trajectory,
};
use plant::{Method, Sensor};

fn variant(name: &str) -> Prepared {
    Prepared::new(name, load_scenario(name).unwrap(), None).unwrap()
}

fn run_all(v: &Prepared) -> BTreeMap<u32, Trajectory> {
    let cases: Vec<u32> = v.scenario.cases.iter().map(|c| c.number).collect();
    run_variant(v, &cases, &|| {}).unwrap()
}

fn run(v: &Prepared, cfg: &SimConfig, case: &Case) -> anyhow::Result<Trajectory> {
    Ok(run_case(
        v.system,
        cfg,
        &v.params(case)?,
        controller::Config::default(),
    )?)
}

fn col<'a>(t: &'a Trajectory, n: &str) -> &'a [f64] {
    t.column(n).unwrap()
}

fn last(t: &Trajectory, n: &str) -> f64 {
    *col(t, n).last().unwrap()
}

/// The model file's predictions for a case under d.
fn predictions(v: &Prepared, case: &Case, tr: &Trajectory) -> Predictions {
    summarize(v, case, tr, None, None)
        .unwrap()
        .predictions
        .unwrap()
}

/// Largest difference of x, θ, ζ between two runs on the same grid.
fn max_diff(a: &Trajectory, b: &Trajectory) -> f64 {
    assert_eq!(a.len(), b.len());
    let m = |n| {
        col(a, n)
            .iter()
            .zip(col(b, n))
            .map(|(u, v)| (u - v).abs())
            .fold(0.0, f64::max)
    };
    m("x").max(m("theta")).max(m("zeta"))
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
        assert_eq!(col(tr, "d")[14_999], 0.0);
        assert_eq!(col(tr, "d")[15_000], d);
        let p = predictions(&v, case, tr);
        let params = v.params(case).unwrap();
        let g_d0 = v.system.eval("g_d", &[0.0, 0.0], &params).unwrap()[0][0];
        let u_star = g_d0 * d;
        assert!((p.u1 - u_star).abs() < 1e-15, "u* is g_d(0) d");
        // v* = (u* − f1(0))/g1(0) = (R/kt) d.
        let pm: BTreeMap<_, _> = params
            .iter()
            .map(|(_, d, v)| (d.name.as_str(), v))
            .collect();
        assert!((p.v - pm["R"] / pm["kt"] * d).abs() < 1e-12, "v* {}", p.v);
        // The spec prints u* ≈ 3.14 (not π).
        assert_eq!(
            (u_star * 100.0).round(),
            314.0,
            "spec: u* ≈ 3.14, got {u_star}"
        );
        let (x, th, z, u1) = (
            last(tr, "x"),
            last(tr, "theta"),
            last(tr, "zeta"),
            last(tr, "u1"),
        );
        assert!(
            (u1 - u_star).abs() < 1e-3,
            "case {n}: u1(T) {u1} vs g_d(0) d {u_star}"
        );
        let x_star = p.q.get("x").copied().unwrap();
        if case.is_plain_ida_pbc(v.system) {
            assert!(
                (x_star - 0.1256).abs() < 1e-4,
                "spec: x* ≈ 0.1256 m, got {x_star}"
            );
            // Measured: 5e-9 and 2e-15; a much tighter bound than the brief's 1e-3.
            assert!(
                (x - x_star).abs() < 1e-6,
                "case {n}: x(T) {x} vs x* {x_star}"
            );
            assert!(th.abs() < 1e-4, "case {n}: θ(T) {th}");
        } else {
            assert_eq!(x_star, 0.0, "iIDA-PBC returns to q* = 0");
            let zeta_star = p.zeta.unwrap();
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
    let s = summary(&v, &paired, &trajs, &|_| None).unwrap();
    let c2: Vec<f64> = paired
        .iter()
        .map(|n| v.scenario.case(*n).unwrap().gain(v.system, "c2").unwrap())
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
        assert_eq!(col(tr, "d")[15_000], 0.2 * 30f64.sin());
        amps.push(oscillation_amplitude(&tr.t, col(tr, "x"), w).unwrap());
    }
    let c3: Vec<f64> = v
        .scenario
        .cases
        .iter()
        .map(|c| c.gain(v.system, "c3").unwrap())
        .collect();
    assert!(c3.windows(2).all(|p| p[0] < p[1]), "{c3:?}");
    // Not rejected (a residual oscillation remains), bounded, smaller as c3 grows.
    assert!(amps.iter().all(|&a| a > 1e-6 && a < 0.05), "{amps:?}");
    assert!(amps[0] > amps[1] && amps[1] > amps[2], "{amps:?}");
}

#[test]
fn exp_with_the_ideal_actuator_meets_21_and_remark_6_with_the_rig_values() {
    let sc = load_scenario("exp").unwrap();
    let v = Prepared::new("exp-ideal", sc, Some("ideal")).unwrap();
    assert!(v.config.actuator.is_ideal());
    let p: BTreeMap<_, _> = v.config.plant.params().into_iter().collect();
    let rig = plant::systems::uips::UipsParams::rig();
    assert_eq!(
        (p["M"], p["J"], p["kt"], p["R"]),
        (rig.M, rig.J, rig.kt, rig.R)
    );
    // A voltage offset v_d = −2 V is d = −(kt/R) v_d (docs/math/uips.md section 1).
    let d = -(p["kt"] / p["R"]) * -2.0;
    assert_eq!(constant_d(&v), Some(d));
    let trajs = run_all(&v);
    for case in &v.scenario.cases {
        let n = case.number;
        let tr = &trajs[&n];
        assert_eq!(tr.len(), 60_001);
        assert!((last(tr, "d") - d).abs() < 1e-15);
        assert!((last(tr, "v_motor") - (last(tr, "v") - 2.0)).abs() < 1e-12);
        let pr = predictions(&v, case, tr);
        let (x, th, z, u1) = (
            last(tr, "x"),
            last(tr, "theta"),
            last(tr, "zeta"),
            last(tr, "u1"),
        );
        assert!(
            (u1 - pr.u1).abs() < 1e-3,
            "case {n}: u1 {u1} vs u* {}",
            pr.u1
        );
        assert!(
            (last(tr, "v") - pr.v).abs() < 1e-3,
            "case {n}: v vs v* {}",
            pr.v
        );
        assert!(th.abs() < 1e-6, "case {n}: θ {th}");
        let x_star = pr.q.get("x").copied().unwrap();
        if case.is_plain_ida_pbc(v.system) {
            assert!((x - x_star).abs() < 1e-6, "case {n}: x {x} vs x* {x_star}");
        } else {
            let zeta_star = pr.zeta.unwrap();
            assert!(x.abs() < 1e-6, "case {n}: x {x}");
            assert!(
                (z - zeta_star).abs() < 1e-3 * zeta_star,
                "case {n}: ζ {z} vs ζ* {zeta_star}"
            );
        }
    }
}

#[test]
fn rig_dead_zone_leaves_an_oscillation_the_ideal_actuator_does_not() {
    let sc = load_scenario("exp").unwrap();
    let rig = Prepared::new("exp", sc.clone(), None).unwrap();
    assert_eq!(rig.config.actuator, plant::systems::uips::RIG_ACTUATOR);
    assert!(matches!(rig.config.mode, ControlMode::Sampled { .. }));
    let ideal = Prepared::new("exp-ideal", sc, Some("ideal")).unwrap();
    let case = &rig.scenario.cases[1];
    let a = run_variant_case(&rig, case).unwrap();
    let b = run_variant_case(&ideal, case).unwrap();
    // The motor only ever sees 0 or 2..12 V in magnitude; the command does exceed 12 V.
    assert!(col(&a, "v_motor")
        .iter()
        .all(|&v| v == 0.0 || (2.0..=12.0).contains(&v.abs())));
    assert!(
        col(&a, "v").iter().any(|v| v.abs() > 12.0),
        "saturation never active"
    );
    let amp_rig = oscillation_amplitude(&a.t, col(&a, "x"), 10.0).unwrap();
    let amp_ideal = oscillation_amplitude(&b.t, col(&b, "x"), 10.0).unwrap();
    assert!(amp_rig > 5e-3, "rig amplitude {amp_rig}");
    assert!(amp_ideal < 1e-5, "ideal amplitude {amp_ideal}");
}

#[test]
fn dead_zone_compensation_and_tuned_gains_quench_the_exp_oscillation() {
    // Issue target: over the last 10 s, x within 5 mm and θ within 10 mrad in all four EXP
    // cases with the rig actuator, where the uncompensated EXP oscillates by 37-56 mm.
    use rayon::prelude::*;
    let comp = variant("exp-compensated");
    let exp = variant("exp");
    assert_eq!(comp.config.actuator, plant::systems::uips::RIG_ACTUATOR);
    assert_eq!(comp.config.disturbance, exp.config.disturbance);
    assert!(comp.scenario.controller.dead_zone.is_some());
    let amps = |v: &Prepared| -> Vec<(f64, f64)> {
        v.scenario
            .cases
            .par_iter()
            .map(|c| {
                let t = run_variant_case(v, c).unwrap();
                (
                    oscillation_amplitude(&t.t, col(&t, "x"), 10.0).unwrap(),
                    oscillation_amplitude(&t.t, col(&t, "theta"), 10.0).unwrap(),
                )
            })
            .collect()
    };
    let (a, b) = (amps(&comp), amps(&exp));
    println!("case  compensated x, θ     EXP x, θ");
    for (i, ((xc, tc), (xe, te))) in a.iter().zip(&b).enumerate() {
        println!("{}     {xc:.2e}, {tc:.2e}    {xe:.2e}, {te:.2e}", i + 1);
        assert!(*xc <= 5e-3 && *tc <= 10e-3, "case {}: {xc}, {tc}", i + 1);
        assert!(*xe > 30e-3, "EXP case {} should oscillate: {xe}", i + 1);
    }
}

#[test]
fn dopri5_and_rk4_at_a_tenth_of_a_millisecond_agree_on_cs2() {
    let v = variant("cs2");
    let mut rk = v.config.clone();
    rk.integrator.method = Method::Rk4;
    rk.integrator.h = 1e-4;
    use rayon::prelude::*;
    let errs: Vec<f64> = v
        .scenario
        .cases
        .par_iter()
        .map(|c| max_diff(&run(&v, &v.config, c).unwrap(), &run(&v, &rk, c).unwrap()))
        .collect();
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
    let a = run(&v, &cfg, case).unwrap();
    let errs: Vec<f64> = [200.0, 2000.0]
        .iter()
        .map(|&fs| {
            let mut s = cfg.clone();
            s.mode = ControlMode::Sampled { fs };
            max_diff(&a, &run(&v, &s, case).unwrap())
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
    let err = run(&v, &cfg, case).unwrap_err();
    assert!(
        matches!(
            err.downcast_ref::<idapbc_experiment::Error>()
                .and_then(idapbc_experiment::Error::sim),
            Some(&SimError::DeadZoneNeedsFixedStep)
        ),
        "{err:#}"
    );
    cfg.integrator.method = Method::Rk4;
    let tr = run(&v, &cfg, case).unwrap();
    assert_eq!(tr.len(), 20_001);
}

#[test]
fn sensor_noise_is_seeded_and_reaches_the_controller() {
    let v = variant("cs2");
    let mut cfg = v.config.clone();
    cfg.duration = 16.0;
    cfg.mode = ControlMode::Sampled { fs: 1000.0 };
    cfg.sensor = Sensor {
        counts_per_rev: [Some(2048), Some(4096)],
        noise_std: [0.0, 0.0, 1e-3, 1e-2],
        seed: 42,
    };
    let case = &v.scenario.cases[0];
    let go = |cfg: &SimConfig| run(&v, cfg, case).unwrap();
    let a = go(&cfg);
    assert_eq!(a, go(&cfg), "same seed, same run");
    let mut other = cfg.clone();
    other.sensor.seed = 43;
    assert_ne!(col(&a, "v"), col(&go(&other), "v"));
    // Still balanced, near the ideal run.
    let mut ideal = cfg.clone();
    ideal.sensor = Sensor::ideal();
    let i = go(&ideal);
    let ss_a = steady_state(&a.t, col(&a, "theta"), 0.5).unwrap();
    let ss_i = steady_state(&i.t, col(&i, "theta"), 0.5).unwrap();
    assert!((ss_a - ss_i).abs() < 5e-3, "{ss_a} vs {ss_i}");
    assert!(col(&a, "v")
        .iter()
        .zip(col(&i, "v"))
        .any(|(p, q)| (p - q).abs() > 1e-3));
}

const TINY: &str = r#"
name = "tiny"
system = "uips"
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

fn tiny_plan() -> Vec<Prepared> {
    let sc = Scenario::from_toml_str(TINY).unwrap();
    // The dead zone needs a fixed step in continuous mode.
    let mut rk4 = sc.clone();
    rk4.integrator.method = Method::Rk4;
    vec![
        Prepared::new("tiny", sc, None).unwrap(),
        Prepared::new("tiny-rig", rk4, Some("rig")).unwrap(),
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
    let o = reproduce_cmd::reproduce(&plan, &out, 1, false, false).unwrap();
    assert_eq!(o.csvs.len(), 6);
    for name in ["tiny", "tiny-rig"] {
        for n in 1..=3 {
            let csv = read(&out.join(format!("{name}-case{n}.csv")));
            let mut lines = csv.lines();
            assert_eq!(lines.next(), Some("t,x,theta,x_dot,theta_dot,zeta,u1,v,d"));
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
        "### Predicted and simulated equilibria",
        "| case | label | d | x* [m] | x [m] | θ* [rad] | θ [rad] | ζ* [m/s] | ζ [m/s] | u* [m/s²] | u1 [m/s²] | v* [V] | v [V] |",
        "| case | label | reference | NMAE x | NRMSE x | NMAE θ | NRMSE θ | NMAE ζ | NRMSE ζ |",
        "| 1 | iIDA-PBC K_v=3 | case 2 |",
        "Residual oscillation amplitude",
        "### tiny: the actuators side by side",
        "![tiny trajectories](figures/tiny.svg)",
        "![tiny-rig trajectories](figures/tiny-rig.svg)",
        // The certificate of the plan's system (idapbc verify --certify), with the frictionless
        // plant's after it: the pivot friction refutes the dissipation.
        "## Certificates over the whole domain",
        "### `uips`, plain IDA-PBC, damping as in the model",
        "| `dissipation` | **refuted** |",
        "### `uips`, plain IDA-PBC, damping none (b2 = 0)",
        "### `uips`, iIDA-PBC (Proposition 2), damping none (b2 = 0)",
        "- Friction: structural:",
        "- Region of attraction: `H_d < ",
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
        variants[0]["cases"][2]["predictions"]["q"]["x"]
            .as_f64()
            .unwrap()
            > 0.0
    );

    // The certificates are written beside the report (with their seconds: not compared).
    let cert: serde_json::Value =
        serde_json::from_str(&read(&out.join("certificates/uips.json"))).unwrap();
    assert_eq!(cert["format"], "idapbc-certificate");
    assert!(out.join("certificates/uips-damping-none.json").exists());
    // Proposition 2's certificate of the integral law, and its region (frictionless).
    let iida: serde_json::Value =
        serde_json::from_str(&read(&out.join("certificates/uips-iida-damping-none.json"))).unwrap();
    assert_eq!(iida["law"], "iida");
    assert!(iida["roa_level"].as_f64().unwrap() > 0.0);
    assert!(report.contains("iIDA-PBC (Proposition 2)") && report.contains("`L < "));

    // Deterministic: a second run gives the same bytes.
    let out2 = dir.path().join("out2");
    reproduce_cmd::reproduce(&plan, &out2, 1, false, false).unwrap();
    // The default CSV step writes every 10th row and the last one.
    let out3 = dir.path().join("out3");
    reproduce_cmd::reproduce(&plan, &out3, reproduce_cmd::DEFAULT_CSV_EVERY, false, false).unwrap();
    let short = read(&out3.join("tiny-case1.csv"));
    assert_eq!(short.lines().count(), 1 + 51, "rows every 10 ms, 0..0.5 s");
    assert_eq!(
        read(&out3.join("report.md")),
        read(&out.join("report.md")),
        "same numbers"
    );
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
    let e = load_scenario("no-such-scenario").unwrap_err().to_string();
    assert!(
        e.contains("no scenario named `no-such-scenario`") && e.contains("cs2"),
        "{e}"
    );
    let e = load_scenario("/nonexistent/x.toml")
        .unwrap_err()
        .to_string();
    assert!(e.contains("does not exist"), "{e}");
    let e = idapbc_experiment::run::check_name("../evil")
        .unwrap_err()
        .to_string();
    assert!(e.contains("file name"), "{e}");
    // A bad scenario file: the named error, with the path.
    let dir = tempfile::tempdir().unwrap();
    let bad = dir.path().join("bad.toml");
    std::fs::write(&bad, TINY.replace("k = 5.0", "k = -5.0")).unwrap();
    let e = format!("{:#}", load_scenario(bad.to_str().unwrap()).unwrap_err());
    assert!(e.contains("bad.toml") && e.contains("`k` = -5"), "{e}");
    // --actuator rig on a continuous Dopri5 scenario: refused by name, not a stall.
    let sc = Scenario::from_toml_str(TINY).unwrap();
    let e = format!("{:#}", Prepared::new("tiny", sc, Some("rig")).unwrap_err());
    assert!(e.contains("dead zone"), "{e}");
    // A missing case.
    let v = variant("cs2");
    let e = format!("{:#}", run_variant(&v, &[9], &|| {}).unwrap_err());
    assert!(
        e.contains("no case 9") && e.contains("1, 2, 3, 4, 5, 6"),
        "{e}"
    );
    // Out of the law's domain: the controller's error, with time and state, not a NaN.
    let mut cfg = v.config.clone();
    cfg.initial_state = [0.0, 1.45, 0.0, 60.0];
    cfg.duration = 2.0;
    match run(&v, &cfg, &v.scenario.cases[0]) {
        Ok(t) => panic!(
            "left the domain and came back? θ max {}",
            col(&t, "theta").iter().fold(0.0f64, |m, v| m.max(v.abs()))
        ),
        Err(e) => {
            let e = format!("{e:#}");
            assert!(e.contains("outside the controller's domain"), "{e}");
            assert!(!e.contains("NaN"), "{e}");
        }
    }
}
