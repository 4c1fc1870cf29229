//! `idapbc_verify::certify_real_loop`: the region of the loop as it runs (docs/math/certificate.md,
//! "The loop as it runs"). The inertia-wheel pendulum's region is proved from the level the full
//! search reaches, by contraction on the whole ball and by the shell; the cart-pole's by
//! contraction on the whole ball; a destabilising gain or damping turned into negative damping
//! must not be proved; the containment API; a model without a rig is an error.

use std::time::Duration;

use idapbc_codegen::Model;
use idapbc_verify::certify::real_loop::{lyapunov, uniform_in_ball, DIM};
use idapbc_verify::{certify_real_loop, RealLoopOptions, Status, VerifyError};

fn model(name: &str) -> Model {
    let path = format!(
        "{}/../controller/model/{name}.json",
        env!("CARGO_MANIFEST_DIR")
    );
    idapbc_codegen::parse(&std::fs::read(path).expect("the shipped model")).expect("valid")
}

fn quick() -> RealLoopOptions {
    RealLoopOptions {
        c_start: Some(2.2e-2),
        refine: 0,
        time: Duration::from_secs(120),
        ..RealLoopOptions::default()
    }
}

fn with(m: &Model, changes: &[(&str, f64)]) -> Vec<f64> {
    let mut p = m.default_params();
    for (name, v) in changes {
        let i = m
            .params
            .iter()
            .position(|q| q.name == *name)
            .expect("a parameter");
        p[i] = *v;
    }
    p
}

#[test]
fn the_iwp_region_is_proved_and_its_containment_api_agrees_with_v() {
    let m = model("iwp");
    let r = certify_real_loop(&m, &m.default_params(), &quick()).expect("runs");
    assert_eq!(r.status, Status::Proved, "{}", r.summary());
    assert!(r.c > 0.0 && r.r > 0.0 && r.r <= r.c && r.c <= r.c_domain);
    assert_eq!(r.state, ["theta", "phi", "theta_dot", "phi_dot", "zeta"]);
    assert!(r.v_max < r.supply && r.supply == 24.0);
    // x* is rest at the origin for this model, and F(x*) is enclosed around 0.
    assert!(r.x_star.iter().all(|v| v.abs() < 1e-9), "{:?}", r.x_star);
    assert!(r.f_star.iter().all(|[lo, hi]| *lo <= 0.0 && *hi >= 0.0));
    // The bound from rest is where V reaches c along the guarded coordinate.
    let b = r.bound_from_rest.expect("theta is guarded");
    let mut x = r.x_star.clone();
    x[0] = 0.999 * b;
    assert!(r.contains(&x));
    x[0] = 1.001 * b;
    assert!(!r.contains(&x));
    assert!(!r.contains(&r.x_star[..4]), "a state of the wrong length");
    assert!(!r.contains(&[f64::NAN, 0.0, 0.0, 0.0, 0.0]));
    // Points of the unit ball map into the region, those of the sphere onto its boundary.
    let mut rng = idapbc_rng::SplitMix64(3);
    for _ in 0..200 {
        let u = uniform_in_ball(&mut rng, DIM);
        let x = r.from_unit_ball(&u, r.c).expect("a point");
        let n2: f64 = u.iter().map(|v| v * v).sum();
        assert!(
            (r.value(&x) - n2 * r.c).abs() <= 1e-9 * r.c,
            "{} vs {}",
            r.value(&x),
            n2 * r.c
        );
        assert_eq!(
            r.contains(&x),
            n2 < 1.0 - 1e-6 || r.value(&x) < r.c * (1.0 - 1e-9)
        );
    }
    // P is symmetric and V is its quadratic form.
    for (i, row) in r.p.iter().enumerate() {
        for (j, pij) in row.iter().enumerate() {
            assert!((pij - r.p[j][i]).abs() <= 1e-12 * r.p[i][i].abs().max(r.p[j][j].abs()));
        }
    }
    let json = serde_json::to_value(&r).expect("serialisable");
    assert_eq!(json["status"], "proved");
}

#[test]
fn the_iwp_region_is_proved_by_the_shell_too_and_the_whole_ball_covers_it() {
    // The shell argument (V̇ < 0 on {r ≤ V ≤ c}, the quadratic split, the split rule) proves the
    // level the contraction on the whole ball proves; each is a proof of its own.
    let m = model("iwp");
    let whole = certify_real_loop(&m, &m.default_params(), &quick()).expect("runs");
    assert_eq!(whole.status, Status::Proved, "{}", whole.summary());
    assert_eq!(whole.r, whole.c, "the whole ball: {}", whole.summary());
    let shell_opts = RealLoopOptions {
        whole_ball: false,
        ..quick()
    };
    let shell = certify_real_loop(&m, &m.default_params(), &shell_opts).expect("runs");
    assert_eq!(shell.status, Status::Proved, "{}", shell.summary());
    assert!(
        shell.r < shell.c && shell.c == whole.c,
        "{}",
        shell.summary()
    );
    assert!(shell.levels.iter().all(|l| !l.message.contains("whole")));
}

#[test]
fn the_cart_poles_region_is_proved_by_contraction_on_the_whole_ball() {
    // From the level the full search proves first (its ladder reaches it from c_dom/256).
    let m = model("uips");
    let opts = RealLoopOptions {
        c_start: Some(8.5e-5),
        ..quick()
    };
    let r = certify_real_loop(&m, &m.default_params(), &opts).expect("runs");
    assert_eq!(r.status, Status::Proved, "{}", r.summary());
    assert_eq!(r.r, r.c);
    assert!(r.v_max < r.supply);
    let b = r.bound_from_rest.expect("theta is guarded");
    let mut x = r.x_star.clone();
    x[1] = 0.999 * b;
    assert!(r.contains(&x));
    x[1] = 1.001 * b;
    assert!(!r.contains(&x));
}

#[test]
fn a_destabilising_damping_gain_is_not_proved() {
    let m = model("iwp");
    let r = certify_real_loop(&m, &with(&m, &[("K_v", -5.0), ("K_v_hat", -5.0)]), &quick())
        .expect("runs");
    assert_eq!(r.status, Status::Refuted, "{}", r.summary());
    assert!(r.message.contains("not Hurwitz"), "{}", r.message);
    assert!(r.c == 0.0 && !r.contains(&r.x_star));
}

#[test]
fn negative_friction_is_not_proved() {
    // Friction turned into a strong negative damping on the pendulum and the wheel (the law's
    // nominal model and the plant alike: one parameter vector).
    let m = model("iwp");
    let r =
        certify_real_loop(&m, &with(&m, &[("b1", -2.0), ("b2", -2.0)]), &quick()).expect("runs");
    assert_ne!(r.status, Status::Proved, "{}", r.summary());
}

#[test]
fn a_model_without_a_rig_is_refused_by_name() {
    let mut m = model("iwp");
    m.rig = None;
    let e = certify_real_loop(&m, &m.default_params(), &quick()).expect_err("no supply");
    assert!(matches!(e, VerifyError::NoRig { .. }), "{e}");
    assert!(e.to_string().contains("rig"));
}

#[test]
fn the_lyapunov_solution_of_a_diagonal_system_is_diagonal() {
    // A = diag(−1, −2, …): AᵀP + PA = −I gives P = diag(1/2, 1/4, …).
    let mut a = [[0.0; DIM]; DIM];
    for (i, r) in a.iter_mut().enumerate() {
        r[i] = -((i + 1) as f64);
    }
    let p = lyapunov(&a, &[1.0; DIM]).expect("solvable");
    for (i, row) in p.iter().enumerate() {
        for (j, pij) in row.iter().enumerate() {
            let want = if i == j { 0.5 / (i + 1) as f64 } else { 0.0 };
            assert!((pij - want).abs() < 1e-14, "P[{i}][{j}] = {pij}");
        }
    }
}

/// A search ended by its box budget is the same search wherever it runs: run twice, it tries
/// the same levels with the same boxes and proves the same level, and it is not marked as
/// time-limited. One the clock ends is marked.
#[test]
fn a_box_budget_gives_the_same_region_every_time_and_a_time_limit_is_marked() {
    let m = model("iwp");
    let budget = RealLoopOptions {
        max_boxes: 4_000,
        total_boxes: 2_000,
        time: Duration::from_secs(600),
        ..RealLoopOptions::default()
    };
    let a = certify_real_loop(&m, &m.default_params(), &budget).expect("runs");
    let b = certify_real_loop(&m, &m.default_params(), &budget).expect("runs");
    let levels = |r: &idapbc_verify::RealLoop| -> Vec<(u64, u64, Status)> {
        r.levels
            .iter()
            .map(|l| (l.c.to_bits(), l.boxes, l.status))
            .collect()
    };
    assert!(!a.time_limited, "{}", a.summary());
    assert_eq!(levels(&a), levels(&b));
    assert_eq!(
        (a.c.to_bits(), a.boxes, a.status),
        (b.c.to_bits(), b.boxes, b.status)
    );
    // The budget stopped it: no level started once the total was reached, and the last level
    // started below it.
    let before_last: u64 = a.boxes - a.levels.last().map_or(0, |l| l.boxes);
    assert!(a.boxes >= budget.total_boxes, "{}", a.summary());
    assert!(before_last < budget.total_boxes, "{}", a.summary());
    assert!(a.levels.len() < 60, "{}", a.summary());

    let clock = RealLoopOptions {
        time: Duration::from_millis(1),
        ..RealLoopOptions::default()
    };
    let t = certify_real_loop(&m, &m.default_params(), &clock).expect("runs");
    assert!(t.time_limited, "{}", t.summary());
    assert!(t.summary().contains("the time limit stopped the search"));
}
