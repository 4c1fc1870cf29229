//! The rotary pendulum's case studies (docs/math/furuta.md section 4) with the generated
//! controller on the independent Euler-Lagrange plant: the predictions of section 3.

use idapbc_experiment::summary::summary;
use idapbc_experiment::{load_scenario, run_variant, Trajectory, Variant};

fn col<'a>(t: &'a Trajectory, n: &str) -> &'a [f64] {
    t.column(n).unwrap()
}

fn meets_the_predictions(name: &str, d: f64) {
    let v = Variant::new(name, load_scenario(name).unwrap(), None).unwrap();
    let cases: Vec<u32> = v.scenario.cases.iter().map(|c| c.number).collect();
    let trajs = run_variant(&v, &cases, &|| {}).unwrap();
    let s = summary(&v, &cases, &trajs, &|_| None).unwrap();
    for c in &s.cases {
        let tr = &trajs[&c.case];
        assert_eq!(
            tr.csv_header(),
            "t,theta,alpha,theta_dot,alpha_dot,zeta,u1,v,d"
        );
        let last = |n| *col(tr, n).last().unwrap();
        let p = c.predictions.as_ref().unwrap();
        assert!((p.d - d).abs() < 1e-15);
        let what = format!("{name} case {}", c.case);
        // θ of the slowest integral case is still 2e-4 rad from 0 at T.
        for q in ["theta", "alpha"] {
            let want = p.q.get(q).copied().unwrap();
            assert!(
                (last(q) - want).abs() < 1e-3 * want.abs().max(1.0),
                "{what}: {q} {} vs {want}",
                last(q)
            );
        }
        if let Some(z) = p.zeta {
            assert!((last("zeta") - z).abs() < 1e-3 * z, "{what}: zeta vs {z}");
        }
        assert!((last("u1") - d).abs() < 1e-6, "{what}: u1 -> d");
        assert!(
            (last("v") - p.v).abs() < 1e-3,
            "{what}: v -> (Rm/kt) d = {}",
            p.v
        );
        // The ±10 V amplifier is not reached.
        assert!(c.max_abs_v < 10.0, "{what}: max |v| {}", c.max_abs_v);
        // The pendulum never leaves the certified domain |α| ≤ 0.45.
        assert!(col(tr, "alpha").iter().all(|a| a.abs() < 0.45));
    }
}

#[test]
fn furuta_cs2_meets_the_predictions_of_section_3() {
    meets_the_predictions("furuta-cs2", 0.005);
}

#[test]
fn furuta_vd_a_voltage_offset_is_the_matched_disturbance() {
    meets_the_predictions("furuta-vd", 0.0025);
}
