//! Every system's case studies (docs/math/<name>.md, section 4) with the generated controller on
//! the independent plant: each case of a scenario settles at the equilibrium its model file
//! predicts (section 3), within the supply and the certified domain. One generic check, driven
//! by what each system declares below (its scenarios, its tolerances, its bounds),
//! plus the few facts that are one system's own (`extra`).
//!
//! The cart-pole's case studies (the paper's printed numbers, CS3, CS4, EXP, the integrator
//! and sampling cross-checks) are of another kind: `uips_case_studies.rs`. The IWP's sinusoid
//! (attenuation, not a prediction): `iwp_case_studies.rs`.

use std::collections::BTreeMap;

use idapbc_experiment::summary::{constant_d, summary, Summary};
use idapbc_experiment::{load_scenario, run_variant, Prepared, Trajectory};

/// What a system's case studies must show.
struct Expect {
    system: &'static str,
    /// The scenarios whose every case meets the predictions. Each one's matched d is its
    /// TOML's (`scenarios.rs` checks that against the doc).
    predicted: &'static [&'static str],
    /// q* and ζ* at T: relative (to max(|q*|, 1) and ζ*) tolerance.
    tol: f64,
    /// v* at T: absolute tolerance (V).
    v_tol: f64,
    /// max |v| stays under this (the supply or amplifier, V).
    v_bound: f64,
    /// The rows of every trajectory, if the doc fixes them.
    rows: Option<usize>,
    /// A coordinate that stays inside |·| < bound all along (the certified domain).
    within: Option<(&'static str, f64)>,
    /// The system's own checks, on each scenario's summary and trajectories.
    extra: fn(&str, f64, &Summary, &BTreeMap<u32, Trajectory>),
}

fn none(_: &str, _: f64, _: &Summary, _: &BTreeMap<u32, Trajectory>) {}

const EXPECT: &[Expect] = &[
    Expect {
        system: "uips",
        predicted: &[], // uips_case_studies.rs: against the paper's printed numbers
        tol: 0.0,
        v_tol: 0.0,
        v_bound: 0.0,
        rows: None,
        within: None,
        extra: none,
    },
    Expect {
        system: "iwp",
        predicted: &["iwp-cs2", "iwp-vd"],
        tol: 1e-4,
        v_tol: 1e-4,
        v_bound: 24.0, // the assumed 24 V supply
        rows: Some(30_001),
        within: None,
        extra: iwp,
    },
    Expect {
        system: "furuta",
        predicted: &["furuta-cs2", "furuta-vd"],
        // θ of the slowest integral case is still 2e-4 rad from 0 at T.
        tol: 1e-3,
        v_tol: 1e-3,
        v_bound: 10.0, // the ±10 V amplifier
        rows: None,
        within: Some(("alpha", 0.45)),
        extra: none,
    },
    Expect {
        system: "nxt",
        predicted: &["nxt-cs2", "nxt-vd"],
        // φ of the slowest integral case (2, pole −0.45/s) is still 1.6e-4 rad from 0 at T.
        tol: 1e-3,
        v_tol: 1e-3,
        v_bound: 8.0, // the 8 V battery, not reached with an ideal actuator
        rows: None,
        within: Some(("psi", 1.0)),
        extra: nxt,
    },
];

fn col<'a>(t: &'a Trajectory, n: &str) -> &'a [f64] {
    t.column(n).unwrap()
}

fn last(t: &Trajectory, n: &str) -> f64 {
    *col(t, n).last().unwrap()
}

fn run(name: &str) -> (Prepared, BTreeMap<u32, Trajectory>, Summary) {
    let v = Prepared::new(name, load_scenario(name).unwrap(), None).unwrap();
    let cases: Vec<u32> = v.scenario.cases.iter().map(|c| c.number).collect();
    let trajs = run_variant(&v, &cases, &|| {}).unwrap();
    let s = summary(&v, &cases, &trajs, &|_| None).unwrap();
    (v, trajs, s)
}

#[test]
fn every_registered_system_declares_its_case_studies() {
    let table: Vec<&str> = EXPECT.iter().map(|e| e.system).collect();
    assert_eq!(table, idapbc_experiment::system::names());
}

#[test]
fn every_case_settles_at_the_predicted_equilibrium() {
    for e in EXPECT {
        for &name in e.predicted {
            let (v, trajs, s) = run(name);
            let d = constant_d(&v).unwrap_or_else(|| panic!("{name}: no constant matched d"));
            assert_eq!(v.system.name, e.system, "{name}");
            let q = &v.system.state[..2];
            let header = format!("t,{},zeta,u1,v,d", v.system.state.join(","));
            for c in &s.cases {
                let tr = &trajs[&c.case];
                let what = format!("{name} case {}", c.case);
                assert_eq!(tr.csv_header(), header, "{what}");
                if let Some(rows) = e.rows {
                    assert_eq!(tr.len(), rows, "{what}");
                }
                let p = c.predictions.as_ref().unwrap();
                assert!((p.d - d).abs() < 1e-15, "{what}: d {}", p.d);
                for &n in q {
                    let want = p.q.get(n).copied().unwrap();
                    let got = last(tr, n);
                    assert!(
                        (got - want).abs() < e.tol * want.abs().max(1.0),
                        "{what}: {n} {got} vs {want}"
                    );
                }
                if let Some(z) = p.zeta {
                    assert!(
                        (last(tr, "zeta") - z).abs() < e.tol * z,
                        "{what}: zeta vs {z}"
                    );
                }
                // In every case u1 → d (the matched disturbance is compensated) and v → v*.
                assert!((last(tr, "u1") - d).abs() < 1e-6, "{what}: u1 -> d");
                assert!(
                    (last(tr, "v") - p.v).abs() < e.v_tol,
                    "{what}: v vs v* {}",
                    p.v
                );
                assert!(c.max_abs_v < e.v_bound, "{what}: max |v| {}", c.max_abs_v);
                if let Some((n, b)) = e.within {
                    assert!(
                        col(tr, n).iter().all(|a| a.abs() < b),
                        "{what}: |{n}| < {b}"
                    );
                }
            }
            (e.extra)(name, d, &s, &trajs);
        }
    }
}

/// The IWP: u* = d exactly; plain IDA-PBC moves the wheel, not the pendulum (φ* ≠ 0); a
/// voltage offset v_d = −2 V is d = −(kt/R) v_d = 0.23 N m, and the command settles at
/// v* = (R/kt) d = 2 V, so the motor sees v + v_d = 0.
fn iwp(name: &str, d: f64, s: &Summary, trajs: &BTreeMap<u32, Trajectory>) {
    for c in &s.cases {
        let p = c.predictions.as_ref().unwrap();
        assert!((p.u1 - d).abs() < 1e-15, "{name} case {}", c.case);
        assert!(
            (last(&trajs[&c.case], "u1") - p.u1).abs() < 1e-6,
            "{name} case {}: u1 vs u* {}",
            c.case,
            p.u1
        );
    }
    let plain = s.cases[0].predictions.as_ref().unwrap();
    assert!(plain.q.get("phi").unwrap().abs() > 1.0);
    if name == "iwp-vd" {
        for t in trajs.values() {
            assert!(last(t, "v_motor").abs() < 1e-4);
        }
    }
}

const NXT_R: f64 = 0.04;

/// The robot: v* = d/(2 α) with α = K_t/R_m, and the travel x = R θ = R (φ + ψ) the plant
/// declares as an observable, along the run and at the predicted equilibrium.
fn nxt(name: &str, d: f64, s: &Summary, trajs: &BTreeMap<u32, Trajectory>) {
    for c in &s.cases {
        let tr = &trajs[&c.case];
        let what = format!("{name} case {}", c.case);
        let p = c.predictions.as_ref().unwrap();
        let alpha = 0.317 / 6.69;
        assert!(
            (p.v - d / (2.0 * alpha)).abs() < 1e-14,
            "{what}: v* = d/(2 alpha) = {}",
            p.v
        );
        let x = c.observables.get("x").expect("the travel");
        let theta = c.observables.get("theta").expect("the wheel angle");
        assert_eq!((x.unit.as_str(), theta.unit.as_str()), ("m", "rad"));
        let th: Vec<f64> = col(tr, "phi")
            .iter()
            .zip(col(tr, "psi"))
            .map(|(a, b)| a + b)
            .collect();
        let max_th = th.iter().fold(0.0f64, |m, t| m.max(t.abs()));
        assert_eq!(theta.last, th[th.len() - 1]);
        assert_eq!(theta.max_abs, max_th);
        assert!(
            (x.max_abs - NXT_R * max_th).abs() < 1e-15
                && (x.last - NXT_R * theta.last).abs() < 1e-15
        );
        let th_star = p.q.get("phi").unwrap() + p.q.get("psi").unwrap();
        assert_eq!(theta.predicted, Some(th_star));
        assert!((x.predicted.unwrap() - NXT_R * th_star).abs() < 1e-16);
        // The wheels roll: the robot travels a few centimetres while it catches itself.
        assert!(x.max_abs > 1e-3, "{what}: largest travel {} m", x.max_abs);
    }
}

#[test]
fn a_plant_without_observables_writes_none() {
    let v = Prepared::new("furuta-cs2", load_scenario("furuta-cs2").unwrap(), None).unwrap();
    let trajs = run_variant(&v, &[1], &|| {}).unwrap();
    let s = summary(&v, &[1], &trajs, &|_| None).unwrap();
    assert!(s.cases[0].observables.is_empty());
    let json = serde_json::to_string(&s).unwrap();
    assert!(!json.contains("observables"), "{json}");
}
