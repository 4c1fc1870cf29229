//! The inertia-wheel pendulum's sinusoidal case study (docs/math/iwp.md section 4): attenuated,
//! not rejected, so no prediction to meet; its own kind of check. The predicted case studies
//! are the generic `case_studies.rs`.

use idapbc_experiment::metrics::oscillation_amplitude;
use idapbc_experiment::{load_scenario, run_variant, Prepared};

#[test]
fn iwp_cs4_a_sinusoidal_torque_is_attenuated_not_rejected() {
    let v = Prepared::new("iwp-cs4", load_scenario("iwp-cs4").unwrap(), None).unwrap();
    let cases: Vec<u32> = v.scenario.cases.iter().map(|c| c.number).collect();
    let trajs = run_variant(&v, &cases, &|| {}).unwrap();
    let w = v.scenario.metrics.oscillation_window.unwrap();
    let amp: Vec<f64> = trajs
        .values()
        .map(|t| oscillation_amplitude(&t.t, t.column("theta").unwrap(), w).unwrap())
        .collect();
    // Bounded, not zero; more integral action attenuates θ more.
    assert!(amp.iter().all(|&a| a > 1e-5 && a < 0.1), "{amp:?}");
    assert!(amp[0] > amp[1] && amp[1] > amp[2], "{amp:?}");
}
