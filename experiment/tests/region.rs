//! The real loop's certified region (`idapbc_verify::certify_real_loop`) against simulation of
//! the hand-written plants: every run from inside it converges with `|v|` below the supply, and
//! the basin measured with saturation on is at least the certificate's bound from rest.
//!
//! The debug tests take the inertia-wheel pendulum (its region is proved in about 10 s) and
//! 100 runs; the 1,000-run check of every system whose region is proved is
//! `cargo test -p idapbc-experiment --test region -- --ignored --nocapture` (each system's
//! search limited to 150 s and 60,000 boxes per level).

use std::time::Duration;

use idapbc_experiment::region::{check_region, measure_basin};
use idapbc_experiment::{lookup, System};
use idapbc_verify::{certify_real_loop, RealLoop, RealLoopOptions, Status};

fn region(name: &str, opts: &RealLoopOptions) -> (&'static System, RealLoop) {
    let s = lookup(name).expect("a shipped system");
    let m = s.graphs();
    let r = certify_real_loop(m, &m.default_params(), opts).expect("a 2-DOF model with a rig");
    (s, r)
}

/// The iwp's region, started at the level the full search proves (so the debug test does
/// not repeat the ladder above it).
fn iwp() -> (&'static System, RealLoop) {
    let opts = RealLoopOptions {
        c_start: Some(2.2e-2),
        refine: 0,
        time: Duration::from_secs(120),
        ..RealLoopOptions::default()
    };
    let (s, r) = region("iwp", &opts);
    assert_eq!(r.status, Status::Proved, "{}", r.summary());
    (s, r)
}

#[test]
fn every_run_from_inside_the_iwp_region_converges_below_the_supply() {
    let (s, r) = iwp();
    let c = check_region(s, &r, r.c, 100, 20260612, 30.0).expect("runs");
    assert!(c.passed(), "{c:#?}");
    assert!(c.max_abs_v < r.supply && c.max_v_ratio <= 1.0, "{c:#?}");
    assert!(
        c.max_abs_v <= r.v_max * (1.0 + 1e-9),
        "the simulated |v| {} is above the certified bound {}",
        c.max_abs_v,
        r.v_max
    );
}

#[test]
fn the_measured_basin_is_at_least_the_certified_bound_from_rest() {
    let (s, r) = iwp();
    let b = measure_basin(s, &r, 10, 30.0)
        .expect("runs")
        .expect("a guarded coordinate");
    let bound = r.bound_from_rest.expect("a guarded coordinate");
    assert!(
        b.offset >= bound * (1.0 - 1e-2),
        "measured basin {b:#?} below the certified bound from rest {bound}"
    );
}

#[test]
fn a_level_far_outside_the_region_is_caught_by_the_simulation_check() {
    // The same P at 100 times the level: the check must be able to fail.
    let (s, r) = iwp();
    let c = check_region(s, &r, 100.0 * r.c, 50, 7, 10.0).expect("runs");
    assert!(!c.passed(), "{c:#?}");
}

#[test]
#[ignore = "the 1,000-run check of every shipped system with a proved region (minutes)"]
fn a_thousand_runs_per_system() {
    // At the supervisor's limits, so that what it prints is the hand-over region's figures
    // (BENCHMARKS.md). One system: IDAPBC_REGION_SYSTEM=uips.
    let only = std::env::var("IDAPBC_REGION_SYSTEM").ok();
    for name in idapbc_experiment::SYSTEMS.iter().map(|s| s.name) {
        if only.as_deref().is_some_and(|o| o != name) {
            continue;
        }
        let (s, r) = region(name, &idapbc_experiment::swingup::real_loop_options());
        println!("== {name}\n{}", r.summary());
        for l in &r.levels {
            println!(
                "    level c = {:.4e}, r = {:.3e}: {} boxes, {:.1} s: {}",
                l.c, l.r, l.boxes, l.seconds, l.message
            );
        }
        // The basin is measured for every system (it needs x*, P and the supply, not a proof).
        let b = measure_basin(s, &r, 14, 30.0).expect("runs");
        if let Some(b) = &b {
            println!(
                "  measured basin of {}: +{:.6e} / −{:.6e}, {} runs, {:.1} s",
                b.coordinate, b.plus, b.minus, b.runs, b.seconds
            );
        }
        if r.status != Status::Proved {
            println!("  not proved: no simulation check of a region");
            continue;
        }
        if let (Some(b), Some(bound)) = (&b, r.bound_from_rest) {
            println!(
                "  certified bound from rest {bound:.6e}: certified/measured = {:.3}",
                bound / b.offset
            );
        }
        let c = check_region(s, &r, r.c, 1000, 20260612, 30.0).expect("runs");
        println!(
            "  1000 runs: {} converged, max V/c {:.6}, worst final V/c {:.3e}, max |v| {:.4} V (certified ≤ {:.4}, supply {}), {:.1} s; failures {:?}",
            c.converged, c.max_v_ratio, c.worst_final_ratio, c.max_abs_v, r.v_max, c.supply, c.seconds, c.failures
        );
        assert!(c.passed(), "{c:#?}");
    }
}
