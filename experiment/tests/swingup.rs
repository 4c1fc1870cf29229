//! The supervisor's contract (docs/math/swingup.md §3), on a region of the test's own (not
//! a certificate: these tests are about when the loop is handed over, not about the region):
//! the hand-over happens at the first sample inside the region and never before, leaving the
//! region after it fails the run by name, `recover` takes the loop back, and `free` is only a
//! coordinate the plant does not depend on.

use std::sync::Arc;

use idapbc_experiment::swingup::{run_in, Region, SwingUpSpec};
use idapbc_experiment::{load_scenario, ControlError, Error, Prepared, SimError};

fn prepared(name: &str) -> Prepared {
    Prepared::new(name, load_scenario(name).unwrap(), None).unwrap()
}

/// A box-like region about the upright: `Σ p_i x_i² < c`.
fn region(diag: [f64; 5], c: f64) -> Arc<Region> {
    let mut p = [[0.0; 5]; 5];
    for i in 0..5 {
        p[i][i] = diag[i];
    }
    Arc::new(Region {
        x_star: [0.0; 5],
        p,
        c,
    })
}

#[test]
fn the_hand_over_is_the_first_sample_inside_the_region_and_no_earlier() {
    let v = prepared("uips-swingup");
    let params = v.params(v.scenario.case(1).unwrap()).unwrap();
    let r = region([1.0, 10.0, 0.01, 0.1, 0.0], 0.3);
    let spec = SwingUpSpec {
        recover: true,
        free: None,
        handover: 1.0,
    };
    let (traj, h) = run_in(&v, &v.config, &params, spec, r.clone()).unwrap();
    assert!(
        h.t.is_some(),
        "the swing-up brings the cart-pole into the region"
    );
    let mode = traj.column("mode").unwrap();
    let first = mode.iter().position(|&m| m == 1.0).unwrap();
    // The supervisor sees the encoders' counts, the log the plant's state: a margin of 1 %
    // of c covers the quantisation (4096 counts per revolution).
    let value = |i: usize| {
        let s = traj.state(i).unwrap();
        r.value(&[s[0], s[1], s[2], s[3], 0.0])
    };
    for i in 0..first {
        assert!(
            value(i) > 0.99 * r.c,
            "t = {}: inside the region, yet the swing-up ran on",
            traj.t[i]
        );
    }
    assert!(
        value(first) < 1.01 * r.c,
        "the hand-over sample is inside the region"
    );
    assert!(
        traj.t[first] > 0.5,
        "the cart-pole starts hanging: no hand-over at once"
    );
}

#[test]
fn leaving_the_region_after_the_hand_over_fails_the_run_by_name() {
    let v = prepared("uips-swingup");
    let params = v.params(v.scenario.case(1).unwrap()).unwrap();
    // A region too small for the law's transient: the loop leaves it at once.
    let r = region([1.0, 10.0, 0.01, 0.1, 0.0], 0.3);
    let spec = SwingUpSpec {
        recover: false,
        free: None,
        handover: 1.0,
    };
    let e = run_in(&v, &v.config, &params, spec, r).unwrap_err();
    assert!(
        matches!(
            e.sim(),
            Some(SimError::Controller {
                cause: ControlError::LeftRegion(_),
                ..
            })
        ),
        "{e}"
    );
}

#[test]
fn free_is_only_a_coordinate_the_plant_does_not_depend_on() {
    let v = prepared("iwp-swingup");
    let params = v.params(v.scenario.case(1).unwrap()).unwrap();
    let r = region([100.0, 0.0, 1.0, 0.0, 0.0], 1.0);
    let spec = |free: &str| SwingUpSpec {
        recover: true,
        free: Some(free.into()),
        handover: 1.0,
    };
    let e = run_in(&v, &v.config, &params, spec("theta"), r.clone()).unwrap_err();
    assert!(matches!(e, Error::SwingUp { .. }), "{e}");
    assert!(e.to_string().contains("depends on it"), "{e}");
    let e = run_in(&v, &v.config, &params, spec("psi"), r.clone()).unwrap_err();
    assert!(
        e.to_string().contains("not a configuration coordinate"),
        "{e}"
    );
    // The wheel's angle is free: the law balances with the wheel where it was handed over.
    let (traj, h) = run_in(&v, &v.config, &params, spec("phi"), r).unwrap();
    assert!(h.t.is_some());
    let n = traj.len() - 1;
    let theta = traj.column("theta").unwrap()[n];
    let phi = traj.column("phi").unwrap()[n];
    assert!(theta.abs() < 0.01, "balanced: θ(T) = {theta}");
    assert!(
        phi.abs() > 1.0,
        "the wheel's angle is not driven back to 0: φ(T) = {phi}"
    );
}

#[test]
fn the_hand_over_waits_for_its_level_and_a_level_outside_0_1_is_refused() {
    let v = prepared("uips-swingup");
    let params = v.params(v.scenario.case(1).unwrap()).unwrap();
    let r = region([1.0, 10.0, 0.01, 0.1, 0.0], 0.3);
    let spec = |handover| SwingUpSpec {
        recover: true,
        free: None,
        handover,
    };
    let first = |handover| {
        let (traj, _) = run_in(&v, &v.config, &params, spec(handover), r.clone()).unwrap();
        let mode = traj.column("mode").unwrap();
        let i = mode.iter().position(|&m| m == 1.0).expect("a hand-over");
        let s = traj.state(i).unwrap();
        (traj.t[i], r.value(&[s[0], s[1], s[2], s[3], 0.0]))
    };
    let (t_full, _) = first(1.0);
    let (t_half, v_half) = first(0.5);
    // Half the level: later, and below half of c (1 % for the encoders' quantisation).
    assert!(t_half > t_full, "{t_half} after {t_full}");
    assert!(
        v_half < 0.51 * r.c,
        "V = {v_half} at the hand-over, c = {}",
        r.c
    );
    for bad in [0.0, 1.5, f64::NAN] {
        let e = run_in(&v, &v.config, &params, spec(bad), r.clone()).unwrap_err();
        assert!(e.to_string().contains("must be in (0, 1]"), "{e}");
    }
}
