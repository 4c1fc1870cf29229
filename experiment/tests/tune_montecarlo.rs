//! `tune` and `montecarlo` on short budgets: each does what it says, is deterministic for a
//! seed, and refuses bad requests by name.

use idapbc_experiment::catch::{Catch, CatchTest};
use idapbc_experiment::cost;
use idapbc_experiment::montecarlo::{self, Ending, McSpec};
use idapbc_experiment::robust::{DrawRunner, DrawScore, Risk, RobustEval, RobustSpec, BATCH};
use idapbc_experiment::tune::{self, Criterion, Objective, TuneSpec};
use idapbc_experiment::{load_scenario, run_variant_case, Case, Prepared, Scenario};

fn variant(name: &str) -> Prepared {
    let sc = load_scenario(name).unwrap();
    Prepared::new(name, sc, None).unwrap()
}

fn cs1_spec(budget: usize) -> TuneSpec {
    let mut s = TuneSpec::new(1);
    s.gains = vec!["k".into(), "P".into(), "K_v".into()];
    s.budget = budget;
    s.seed = 7;
    s.objective.v_limit = Some(12.0);
    s
}

#[test]
fn a_20_evaluation_tune_improves_stays_in_bounds_and_repeats_for_a_seed() {
    let v = variant("cs1");
    let spec = cs1_spec(20);
    let a = tune::tune(&v, &spec, &|_| {}).unwrap();
    let b = tune::tune(&v, &spec, &|_| {}).unwrap();
    assert!(a.evals <= 20, "{} evaluations", a.evals);
    assert_eq!(a.best, b.best, "same seed, different result");
    assert_eq!(a.best_score.cost, b.best_score.cost);
    // Never worse than where it started; the history is a non-increasing staircase.
    assert!(a.best_score.cost <= a.start_score.cost);
    assert!(a
        .history
        .windows(2)
        .all(|w| w[1].best <= w[0].best && w[1].evals >= w[0].evals));
    assert_eq!(a.history.last().unwrap().best, a.best_score.cost);
    for ((n, g), d) in a.best.iter().zip(&a.dims) {
        assert_eq!(n, &d.name);
        assert!(
            d.lo <= *g && *g <= d.hi,
            "{n} = {g} outside [{}, {}]",
            d.lo,
            d.hi
        );
    }
    // The start is the case's (1, 1, 1); the default bounds are ×/÷ 100 around it.
    assert_eq!(a.dims[0].start, 1.0);
    assert_eq!((a.dims[0].lo, a.dims[0].hi), (0.01, 100.0));
    // Another seed searches differently.
    let mut other = spec.clone();
    other.seed = 8;
    let c = tune::tune(&v, &other, &|_| {}).unwrap();
    assert_ne!(a.best, c.best);
}

#[test]
fn the_score_is_the_stated_objective() {
    let v = variant("cs1");
    let case = v.case(4).unwrap();
    let obj = Objective::default();
    let (s, summary) = tune::score(&obj, &v, case).unwrap();
    let summary = summary.unwrap();
    // Settled, within any limit: J is the ITAE criterion alone, and it is small but positive.
    assert!(s.failure.is_none() && s.unsettled() == 0);
    assert_eq!(s.cost, s.criterion);
    assert!(s.cost > 0.0 && s.cost < 0.01, "{}", s.cost);
    assert_eq!(s.max_abs_v, summary.max_abs_v);
    // A voltage limit below max |v| adds the penalty and the relative excess.
    let tight = Objective {
        v_limit: Some(0.5 * s.max_abs_v),
        ..Objective::default()
    };
    let (t, _) = tune::score(&tight, &v, case).unwrap();
    let want = s.cost + cost::VOLTAGE_PENALTY + 1.0;
    assert!((t.cost - want).abs() < 1e-12, "{} vs {want}", t.cost);
    // The overshoot term is the weight times the swing past 0 over the 0.1 m start.
    let os = Objective {
        overshoot: [("x".to_string(), 2.0)].into(),
        ..Objective::default()
    };
    let (o, _) = tune::score(&os, &v, case).unwrap();
    assert!((o.cost - (s.cost + 2.0 * s.overshoot[0] / 0.1)).abs() < 1e-12);
    // Two criteria add up.
    let both = Objective {
        criteria: vec![(Criterion::Itae, 1.0), (Criterion::Iae, 0.5)],
        ..Objective::default()
    };
    let iae = Objective {
        criteria: vec![(Criterion::Iae, 1.0)],
        ..Objective::default()
    };
    let (b, _) = tune::score(&both, &v, case).unwrap();
    let (i, _) = tune::score(&iae, &v, case).unwrap();
    assert!((b.cost - (s.cost + 0.5 * i.cost)).abs() < 1e-12);
    // A run that fails (here: more integrator steps than allowed) scores as failed, above
    // every completed run, by how much of the run it did not complete.
    let mut short = v.clone();
    short.config.integrator.max_steps = 50;
    let (f, _) = tune::score(&obj, &short, case).unwrap();
    assert!(
        f.failure.as_deref().unwrap_or("").contains("steps"),
        "{f:?}"
    );
    assert!(f.cost > cost::FAIL_COST && f.cost <= cost::FAIL_COST + 1.0);
    // A gain set that lets the pendulum go unsettled pays the settling penalty.
    let mut slow = case.clone();
    slow.gains.insert("k".into(), 1e-4);
    slow.gains.insert("P".into(), 1e-4);
    let (u, _) = tune::score(&obj, &v, &slow).unwrap();
    assert_eq!(u.unsettled(), 2);
    assert!((u.cost - (u.criterion + cost::SETTLE_PENALTY)).abs() < 1e-12);
}

#[test]
fn tune_requests_are_refused_by_name() {
    let v = variant("cs1");
    let err = |f: &dyn Fn(&mut TuneSpec)| {
        let mut s = cs1_spec(20);
        f(&mut s);
        format!("{:#}", tune::tune(&v, &s, &|_| {}).unwrap_err())
    };
    assert!(err(&|s| s.gains = vec!["kk".into()]).contains("unknown gain \"kk\""));
    assert!(err(&|s| s.gains = vec!["M".into()]).contains("physical parameter"));
    assert!(err(&|s| s.gains = vec!["k".into(), "k".into()]).contains("named twice"));
    assert!(err(&|s| s.gains = vec!["c1".into()]).contains("plain IDA-PBC"));
    assert!(err(&|s| {
        s.start.insert("k".into(), 0.0);
    })
    .contains("must be finite and > 0"));
    assert!(err(&|s| {
        s.bounds.insert("k".into(), (2.0, 3.0));
    })
    .contains("outside its bounds"));
    assert!(err(&|s| {
        s.bounds.insert("P".into(), (3.0, 2.0));
    })
    .contains("lo < hi"));
    assert!(err(&|s| {
        s.bounds.insert("c1".into(), (0.1, 1.0));
    })
    .contains("not tuned"));
    assert!(err(&|s| s.ties = vec![("K_v_hat".into(), "c2".into())]).contains("not tuned"));
    assert!(err(&|s| s.ties = vec![("k".into(), "P".into())]).contains("tuned itself"));
    assert!(err(&|s| s.budget = 1).contains("too small"));
    assert!(
        err(&|s| s.objective.criteria = vec![(Criterion::Amplitude, 1.0)])
            .contains("oscillation_window")
    );
    assert!(err(&|s| {
        s.objective.weights.insert("alpha".into(), 1.0);
    })
    .contains("not a configuration coordinate"));
    assert!(err(&|s| s.objective.v_limit = Some(-1.0)).contains("voltage limit"));
}

#[test]
fn default_gains_are_the_ones_the_voltage_depends_on() {
    let v = variant("cs1");
    // Plain IDA-PBC: K_v_hat only enters ζ̇ (25), so it is not tuned.
    let g = tune::default_gains(&v, v.case(1).unwrap()).unwrap();
    assert_eq!(g, ["k", "P", "K_v"]);
    let v = variant("cs2");
    let g = tune::default_gains(&v, v.case(2).unwrap()).unwrap();
    assert_eq!(g, ["c1", "c2", "c3"]);
}

fn cs2_mc(runs: usize, spread: f64) -> (Prepared, McSpec) {
    let v = variant("cs2");
    let spec = McSpec {
        keep: vec!["g".into()],
        output_dt: Some(0.01),
        ..McSpec::new(5, spread, runs, 3)
    };
    (v, spec)
}

#[test]
fn a_20_run_monte_carlo_draws_within_the_spread_and_repeats_for_a_seed() {
    let (v, spec) = cs2_mc(20, 0.2);
    let a = montecarlo::montecarlo(&v, &spec, &|| {}).unwrap();
    let b = montecarlo::montecarlo(&v, &spec, &|| {}).unwrap();
    assert_eq!(a.runs.len(), 20);
    let nominal = v.config.plant.params();
    assert!(!a.nominal.iter().any(|(n, _)| n == "g"), "g is kept");
    assert_eq!(a.nominal.len(), nominal.len() - 1);
    for (ra, rb) in a.runs.iter().zip(&b.runs) {
        assert_eq!(ra.params, rb.params);
        assert_eq!(ra.finals.map(f64::to_bits), rb.finals.map(f64::to_bits));
        for ((n, x, u), (m, x0)) in ra.params.iter().zip(&a.nominal) {
            assert_eq!(n, m);
            assert!(u.abs() <= 1.0);
            assert!((x - x0 * (1.0 + 0.2 * u)).abs() <= 1e-15 * x0.abs());
        }
    }
    // The draws differ between runs and cover the interval.
    let us: Vec<f64> = a.runs.iter().map(|r| r.params[0].2).collect();
    assert!(
        us.iter().any(|&u| u < -0.5) && us.iter().any(|&u| u > 0.5),
        "{us:?}"
    );
    // With no spread every run is the nominal one, stable, ζ at ζ* = d/(c1 c3).
    let (v0, s0) = cs2_mc(4, 0.0);
    let z = montecarlo::montecarlo(&v0, &s0, &|| {}).unwrap();
    assert!(z.runs.iter().all(|r| r.stable()));
    let zs = z.zeta_star.unwrap();
    assert!((zs - 0.1 / (0.2 * 0.2)).abs() < 1e-12);
    for r in &z.runs {
        assert!((r.zeta - zs).abs() < 1e-6 * zs, "{} vs {zs}", r.zeta);
        assert_eq!(r.finals, z.runs[0].finals);
    }
}

#[test]
fn the_worst_run_replays_as_a_scenario_with_the_nominal_controller() {
    let (v, mut spec) = cs2_mc(20, 0.2);
    spec.output_dt = None; // the scenario's grid, as the replay uses
    let res = montecarlo::montecarlo(&v, &spec, &|| {}).unwrap();
    let worst = res.worst().unwrap();
    assert!(res.runs.iter().all(|r| r.badness <= worst.badness));
    let case = v.case(5).unwrap();
    let sc = idapbc_experiment::replay::replay_scenario(&v, case, worst, "replay".into());
    let text = toml::to_string(&sc).unwrap();
    let back = Scenario::from_toml_str(&text).unwrap();
    let rv = Prepared::new(&back.name.clone(), back, None).unwrap();
    // The simulated plant is the run's draw, the controller's parameters the nominal ones.
    for (n, x, _) in &worst.params {
        let got = rv
            .config
            .plant
            .params()
            .iter()
            .find(|(m, _)| m == n)
            .unwrap()
            .1;
        assert_eq!(got, *x, "{n}");
    }
    assert_eq!(
        rv.params(&rv.scenario.cases[0]).unwrap(),
        v.params(case).unwrap()
    );
    let t = run_variant_case(&rv, &rv.scenario.cases[0]).unwrap();
    let last = t.len() - 1;
    for (i, name) in t.state_names().iter().enumerate() {
        let got = t.column(name).unwrap()[last];
        assert_eq!(
            got.to_bits(),
            worst.finals[i].to_bits(),
            "{name}: {got} vs {}",
            worst.finals[i]
        );
    }
    assert!(matches!(worst.ending, Ending::Completed { .. }));
}

#[test]
fn monte_carlo_requests_are_refused_by_name() {
    let (v, spec) = cs2_mc(20, 0.2);
    let err = |f: &dyn Fn(&mut McSpec)| {
        let mut s = spec.clone();
        f(&mut s);
        format!("{:#}", montecarlo::montecarlo(&v, &s, &|| {}).unwrap_err())
    };
    assert!(err(&|s| s.spread = 1.0).contains("spread"));
    assert!(err(&|s| s.spread = f64::NAN).contains("spread"));
    assert!(err(&|s| s.runs = 0).contains("runs"));
    assert!(err(&|s| s.keep = vec!["gravity".into()]).contains("not a physical parameter"));
    assert!(err(&|s| s.case = 9).contains("no case 9"));
    assert!(err(&|s| s.output_dt = Some(0.007)).contains("output_dt"));
}

/// A search's history, bit for bit: (candidates evaluated, the best cost's bits).
fn history_bits(r: &tune::TuneResult) -> Vec<(usize, u64)> {
    r.history
        .iter()
        .map(|h| (h.evals, h.best.to_bits()))
        .collect()
}

fn robust_spec(budget: usize, seed: u64) -> TuneSpec {
    let mut s = cs1_spec(budget);
    s.seed = seed;
    s.robust = Some(RobustSpec {
        spread: 0.2,
        draws: 2 * BATCH,
        risk: Risk::Mean,
        keep: Vec::new(),
    });
    s
}

#[test]
fn a_20_candidate_robust_tune_repeats_for_a_seed_on_the_monte_carlo_s_draws() {
    let v = variant("cs1");
    let spec = robust_spec(20, 7);
    let a = tune::tune(&v, &spec, &|_| {}).unwrap();
    // The same on one thread: nothing depends on the order the draws finish in.
    let one = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .unwrap();
    let b = one.install(|| tune::tune(&v, &spec, &|_| {}).unwrap());
    let (ra, rb) = (a.robust.as_ref().unwrap(), b.robust.as_ref().unwrap());
    assert!(a.evals <= 20, "{} candidates", a.evals);
    assert_eq!(a.best, b.best, "same seed, different result");
    assert_eq!(ra.best, rb.best);
    assert_eq!((ra.sims, ra.abandoned), (rb.sims, rb.abandoned));
    // Some candidates were abandoned after their first batch, and that too repeats.
    assert!(
        ra.abandoned > 0,
        "no candidate abandoned: the test shows nothing"
    );
    assert!(ra.sims < 2 * BATCH * a.evals, "{} simulations", ra.sims);
    assert_eq!(history_bits(&a), history_bits(&b));
    // The history is the robust score: a non-increasing staircase from the start's to the
    // best's, which is the mean of its draws' objectives.
    assert_eq!(a.history[0].best, ra.start.cost);
    assert!(a.history.windows(2).all(|w| w[1].best <= w[0].best));
    assert!(ra.best.cost <= ra.start.cost);
    assert!(!ra.best.abandoned && ra.best.draws.len() == 2 * BATCH);
    let costs: Vec<f64> = ra.best.draws.iter().map(|d| d.cost).collect();
    assert_eq!(ra.best.cost, Risk::Mean.of(&costs));
    // The draws are the Monte Carlo's of the tune's seed: the same plants, the same runs, and
    // each draw's cost is the objective of that Monte Carlo run.
    let case = tune::with_gains(v.case(1).unwrap(), &a.best, &[], "best".into());
    let mut mv = v.clone();
    mv.scenario.cases = vec![case];
    mv.scenario.cases[0].number = 1;
    let mc = McSpec {
        output_dt: Some(montecarlo::default_output_dt(&v)),
        objective: Some(spec.objective.clone()),
        ..McSpec::new(1, 0.2, 2 * BATCH, 7)
    };
    let res = montecarlo::montecarlo(&mv, &mc, &|| {}).unwrap();
    for (d, r) in ra.best.draws.iter().zip(&res.runs) {
        assert_eq!(d.index, r.index);
        assert_eq!(
            d.cost.to_bits(),
            r.cost.unwrap().to_bits(),
            "draw {}",
            d.index
        );
        assert_eq!(d.stable, r.stable());
    }
    // Another seed draws other plants and searches differently.
    let c = tune::tune(&v, &robust_spec(20, 8), &|_| {}).unwrap();
    assert_ne!(c.robust.unwrap().start.cost, ra.start.cost);
}

/// A worker elsewhere: its own scenario load and its own draws, from the spec and seed alone
/// (as the Python package's `robust_draws` on an executor), counting the batches it ran.
struct Remote {
    spec: TuneSpec,
    batches: std::sync::atomic::AtomicUsize,
    shift: usize,
}

impl DrawRunner for Remote {
    fn run(
        &self,
        case: &Case,
        draws: std::ops::Range<usize>,
    ) -> idapbc_experiment::Result<Vec<DrawScore>> {
        self.batches
            .fetch_add(1, std::sync::atomic::Ordering::Relaxed);
        let v = variant("cs1");
        let eval = RobustEval::new(
            &v,
            self.spec.robust.as_ref().unwrap(),
            self.spec.seed,
            self.spec.max_steps,
        )?;
        let mut got = eval.run_draws(&self.spec.objective, case, draws)?;
        for d in &mut got {
            d.index += self.shift;
        }
        Ok(got)
    }
}

#[test]
fn a_robust_tune_whose_draws_run_elsewhere_is_the_same_tune() {
    let v = variant("cs1");
    let spec = robust_spec(12, 7);
    let here = tune::tune(&v, &spec, &|_| {}).unwrap();
    let remote = Remote {
        spec: spec.clone(),
        batches: Default::default(),
        shift: 0,
    };
    let there = tune::tune_with(&v, &spec, &|_| {}, Some(&remote)).unwrap();
    assert!(remote.batches.into_inner() > 0, "the runner never ran");
    let (a, b) = (here.robust.clone().unwrap(), there.robust.clone().unwrap());
    assert_eq!(here.best, there.best);
    assert_eq!(a.best, b.best);
    assert_eq!(a.start, b.start);
    assert_eq!((a.sims, a.abandoned), (b.sims, b.abandoned));
    assert_eq!(history_bits(&here), history_bits(&there));
    // A runner that answers for other draws is refused by name, not used.
    let wrong = Remote {
        spec: spec.clone(),
        batches: Default::default(),
        shift: 1,
    };
    let e = tune::tune_with(&v, &spec, &|_| {}, Some(&wrong)).unwrap_err();
    assert!(
        format!("{e:#}").contains("the draw runner returned draws [1, 2, 3, 4] for draws 0..4"),
        "{e:#}"
    );
}

#[test]
fn a_candidate_is_abandoned_after_a_batch_only_when_it_cannot_beat_the_incumbent() {
    let v = variant("cs1");
    let spec = RobustSpec {
        spread: 0.2,
        draws: BATCH + 2,
        risk: Risk::Mean,
        keep: Vec::new(),
    };
    let r = RobustEval::new(&v, &spec, 5, None).unwrap();
    assert_eq!(r.plants().len(), BATCH + 2);
    let case = v.case(4).unwrap();
    let obj = Objective::default();
    let all = r.score(&obj, case, f64::INFINITY).unwrap();
    assert!(!all.abandoned);
    assert_eq!(all.draws.len(), BATCH + 2);
    // Above the incumbent after the first batch even with the rest at 0: abandoned there,
    // scored by the risk of the draws it ran, which is above the incumbent too.
    let costs: Vec<f64> = all.draws.iter().map(|d| d.cost).collect();
    let bound = Risk::Mean.lower_bound(&costs[..BATCH], BATCH + 2);
    let cut = r.score(&obj, case, 0.99 * bound).unwrap();
    assert!(cut.abandoned);
    assert_eq!(cut.draws, all.draws[..BATCH]);
    assert_eq!(cut.cost, Risk::Mean.of(&costs[..BATCH]));
    assert!(cut.cost > 0.99 * bound);
    // An incumbent it might still beat: every draw runs.
    let kept = r.score(&obj, case, 1.01 * bound).unwrap();
    assert_eq!(kept, all);
    // Requests refused by name.
    let bad = |f: &dyn Fn(&mut RobustSpec)| {
        let mut s = spec.clone();
        f(&mut s);
        format!("{:#}", RobustEval::new(&v, &s, 5, None).unwrap_err())
    };
    assert!(bad(&|s| s.draws = 0).contains("draws"));
    assert!(bad(&|s| s.spread = 1.5).contains("spread"));
    assert!(bad(&|s| s.risk = Risk::Cvar(1.0)).contains("[0, 1)"));
    assert!(bad(&|s| s.keep = vec!["gravity".into()]).contains("not a physical parameter"));
}

/// EXP with the compensation, cut to its first 3 s: the catch is over by then.
fn exp_short() -> Prepared {
    let mut v = variant("exp-compensated");
    v.config.duration = 3.0;
    v.scenario.duration = 3.0;
    v.scenario.metrics.steady_state_window = 0.5;
    v.scenario.metrics.oscillation_window = Some(0.5);
    v
}

#[test]
fn the_catch_test_reads_the_supply_and_the_unactuated_domain() {
    let v = exp_short();
    let case = v.case(2).unwrap();
    let test = CatchTest::new(&v, case).unwrap();
    // uips: θ is the guarded coordinate; the rig's 12 V supply.
    assert_eq!((test.name, test.coordinate), ("theta", 1));
    assert_eq!(test.v_max, Some(12.0));
    assert_eq!(test.target, 0.0);
    // The rig's plant is caught, pushing the cart towards the fall, without θ growing
    // much past its start.
    match test.run(&*v.config.plant) {
        Catch::Caught { t, peak, .. } => {
            assert!(t > 0.0 && t < 1.0, "{t}");
            assert!((0.3..0.5).contains(&peak), "{peak}");
        }
        c => panic!("{c:?}"),
    }
    // Half the motor's torque constant: 12 V cannot catch θ₀ = 0.3 rad either way.
    let mut spec = v.scenario.plant.clone();
    spec.overrides.insert("kt".into(), 0.5 * 0.065);
    let weak = v.system.plant.build(&spec).unwrap();
    assert!(matches!(
        test.run(&*weak),
        Catch::NotCaught {
            left: [Some(_), Some(_)]
        }
    ));
    // The other systems, from their own declarations: the guarded coordinate, the supply of
    // the rig's actuator.
    for (name, actuator, q_u, at, supply) in [
        ("iwp-cs2", "supply", "theta", 0, 24.0),
        ("furuta-cs2", "qube", "alpha", 1, 10.0),
        ("nxt-cs2", "nxt", "psi", 1, 8.0),
    ] {
        let sc = load_scenario(name).unwrap();
        let v = Prepared::new(name, sc, Some(actuator)).unwrap();
        let t = CatchTest::new(&v, v.case(2).unwrap()).unwrap();
        assert_eq!((t.name, t.coordinate, t.v_max), (q_u, at, Some(supply)));
        assert!(t.run(&*v.config.plant).catchable(), "{name}");
    }
    // No supply, no bound.
    let cs2 = variant("cs2");
    let t2 = CatchTest::new(&cs2, cs2.case(6).unwrap()).unwrap();
    assert_eq!(t2.run(&*cs2.config.plant), Catch::Unbounded);
}

#[test]
fn no_run_stays_in_the_domain_on_a_plant_the_catch_test_calls_uncatchable() {
    let v = exp_short();
    let spec = McSpec {
        output_dt: Some(0.01),
        catchable: true,
        ..McSpec::new(2, 0.2, 12, 1)
    };
    let res = montecarlo::montecarlo(&v, &spec, &|| {}).unwrap();
    let lost = res
        .runs
        .iter()
        .filter(|r| r.catchable() == Some(false))
        .count();
    assert!(
        lost > 0 && lost < 12,
        "{lost} of 12 not catchable: the test shows nothing"
    );
    for r in &res.runs {
        if r.catchable() == Some(false) {
            assert!(
                !r.in_domain(),
                "run {} beat the bound: {:?}",
                r.index,
                r.ending
            );
        }
    }
}
