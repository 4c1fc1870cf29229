//! The two-wheeled robot's case studies (docs/math/nxt.md section 4) with the generated
//! controller on the independent plant in Yamamoto's coordinates: the predictions of section 3,
//! and the travel x = R (φ + ψ) the plant declares as an observable.

use idapbc_experiment::summary::summary;
use idapbc_experiment::{load_scenario, run_variant, Trajectory, Variant};

fn col<'a>(t: &'a Trajectory, n: &str) -> &'a [f64] {
    t.column(n).unwrap()
}

const R: f64 = 0.04;

fn meets_the_predictions(name: &str, d: f64) {
    let v = Variant::new(name, load_scenario(name).unwrap(), None).unwrap();
    let cases: Vec<u32> = v.scenario.cases.iter().map(|c| c.number).collect();
    let trajs = run_variant(&v, &cases, &|| {}).unwrap();
    let s = summary(&v, &cases, &trajs, &|_| None).unwrap();
    for c in &s.cases {
        let tr = &trajs[&c.case];
        assert_eq!(tr.csv_header(), "t,phi,psi,phi_dot,psi_dot,zeta,u1,v,d");
        let last = |n| *col(tr, n).last().unwrap();
        let p = c.predictions.as_ref().unwrap();
        assert!((p.d - d).abs() < 1e-15);
        let what = format!("{name} case {}", c.case);
        // φ of the slowest integral case (2, pole −0.45/s) is still 1.6e-4 rad from 0 at T.
        for q in ["phi", "psi"] {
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
        let alpha = 0.317 / 6.69;
        assert!(
            (p.v - d / (2.0 * alpha)).abs() < 1e-14 && (last("v") - p.v).abs() < 1e-3,
            "{what}: v -> d/(2 alpha) = {}",
            p.v
        );
        // The 8 V battery is not reached with an ideal actuator.
        assert!(c.max_abs_v < 8.0, "{what}: max |v| {}", c.max_abs_v);
        // The body never leaves the certified domain |ψ| ≤ 1.
        assert!(col(tr, "psi").iter().all(|a| a.abs() < 1.0));
        // The travel: x = R θ = R (φ + ψ) along the run, and at the predicted equilibrium.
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
        assert!((x.max_abs - R * max_th).abs() < 1e-15 && (x.last - R * theta.last).abs() < 1e-15);
        let th_star = p.q.get("phi").unwrap() + p.q.get("psi").unwrap();
        assert_eq!(theta.predicted, Some(th_star));
        assert!((x.predicted.unwrap() - R * th_star).abs() < 1e-16);
        // The wheels roll: the robot travels a few centimetres while it catches itself.
        assert!(x.max_abs > 1e-3, "{what}: largest travel {} m", x.max_abs);
    }
}

#[test]
fn nxt_cs2_meets_the_predictions_of_section_3() {
    meets_the_predictions("nxt-cs2", 0.02);
}

#[test]
fn nxt_vd_a_voltage_offset_is_the_matched_disturbance() {
    meets_the_predictions("nxt-vd", 2.0 * 0.317 / 6.69 * 0.5);
}

#[test]
fn a_plant_without_observables_writes_none() {
    let v = Variant::new("furuta-cs2", load_scenario("furuta-cs2").unwrap(), None).unwrap();
    let trajs = run_variant(&v, &[1], &|| {}).unwrap();
    let s = summary(&v, &[1], &trajs, &|_| None).unwrap();
    assert!(s.cases[0].observables.is_empty());
    let json = serde_json::to_string(&s).unwrap();
    assert!(!json.contains("observables"), "{json}");
}
