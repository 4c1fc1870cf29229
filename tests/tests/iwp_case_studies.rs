//! The inertia-wheel pendulum's case studies (docs/math/iwp.md section 4) with the generated
//! controller on the independent plant: the predictions of section 3 and the attenuation of a
//! sinusoidal torque.

use std::collections::BTreeMap;

use idapbc_experiment::metrics::oscillation_amplitude;
use idapbc_experiment::summary::summary;
use idapbc_experiment::{load_scenario, run_variant, Trajectory, Variant};

fn run(name: &str) -> (Variant, BTreeMap<u32, Trajectory>) {
    let v = Variant::new(name, load_scenario(name).unwrap(), None).unwrap();
    let cases: Vec<u32> = v.scenario.cases.iter().map(|c| c.number).collect();
    let t = run_variant(&v, &cases, &|| {}).unwrap();
    (v, t)
}

fn col<'a>(t: &'a Trajectory, n: &str) -> &'a [f64] {
    t.column(n).unwrap()
}

fn last(t: &Trajectory, n: &str) -> f64 {
    *col(t, n).last().unwrap()
}

/// Every case settles at the predicted equilibrium, within the supply.
fn meets_the_predictions(name: &str, d: f64) {
    let (v, trajs) = run(name);
    let cases: Vec<u32> = trajs.keys().copied().collect();
    let s = summary(&v, &cases, &trajs, &|_| None).unwrap();
    for c in &s.cases {
        let tr = &trajs[&c.case];
        assert_eq!(tr.len(), 30_001);
        assert_eq!(tr.csv_header(), "t,theta,phi,theta_dot,phi_dot,zeta,u1,v,d");
        let p = c.predictions.as_ref().unwrap();
        assert!((p.d - d).abs() < 1e-15, "{name}: d {}", p.d);
        let what = format!("{name} case {}", c.case);
        for q in ["theta", "phi"] {
            let want = p.q.get(q).copied().unwrap();
            let got = last(tr, q);
            assert!(
                (got - want).abs() < 1e-4 * want.abs().max(1.0),
                "{what}: {q} {got} vs {want}"
            );
        }
        if let Some(z) = p.zeta {
            assert!(
                (last(tr, "zeta") - z).abs() < 1e-4 * z,
                "{what}: zeta vs {z}"
            );
        }
        // In every case u1 → d and v → (R/kt) d.
        assert!(
            (last(tr, "u1") - p.u1).abs() < 1e-6,
            "{what}: u1 vs u* {}",
            p.u1
        );
        assert!((p.u1 - d).abs() < 1e-15);
        assert!(
            (last(tr, "v") - p.v).abs() < 1e-4,
            "{what}: v vs v* {}",
            p.v
        );
        // The case studies stay well inside the assumed 24 V supply.
        assert!(c.max_abs_v < 24.0, "{what}: max |v| {}", c.max_abs_v);
    }
    // Plain IDA-PBC moves the wheel, not the pendulum: φ* ≠ 0.
    let plain = s.cases[0].predictions.as_ref().unwrap();
    assert!(plain.q.get("phi").unwrap().abs() > 1.0);
}

#[test]
fn iwp_cs2_meets_the_predictions_of_section_3() {
    meets_the_predictions("iwp-cs2", 0.1);
}

#[test]
fn iwp_vd_a_voltage_offset_is_the_matched_disturbance() {
    // v_d = −2 V at the terminals is d = −(kt/R) v_d = 0.23 N m; the command settles at
    // v* = (R/kt) d = 2 V, so the motor sees v + v_d = 0.
    meets_the_predictions("iwp-vd", 0.23);
    let (_, trajs) = run("iwp-vd");
    for t in trajs.values() {
        assert!(last(t, "v_motor").abs() < 1e-4);
    }
}

#[test]
fn iwp_cs4_a_sinusoidal_torque_is_attenuated_not_rejected() {
    let (v, trajs) = run("iwp-cs4");
    let w = v.scenario.metrics.oscillation_window.unwrap();
    let amp: Vec<f64> = trajs
        .values()
        .map(|t| oscillation_amplitude(&t.t, col(t, "theta"), w).unwrap())
        .collect();
    // Bounded, not zero; more integral action attenuates θ more.
    assert!(amp.iter().all(|&a| a > 1e-5 && a < 0.1), "{amp:?}");
    assert!(amp[0] > amp[1] && amp[1] > amp[2], "{amp:?}");
}
