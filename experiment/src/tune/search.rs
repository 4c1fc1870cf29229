//! The search: CMA-ES (the `cmaes` crate) with increasing-population restarts from uniform
//! points of the box, each candidate scored by the objective (nominal, or robust over drawn
//! plants); deterministic for a seed whatever order rayon runs the evaluations in.

use std::collections::BTreeMap;
use std::sync::atomic::{AtomicU64, AtomicUsize, Ordering};
use std::sync::Mutex;

use cmaes::{CMAESOptions, DVector};

use super::objective::{score, Objective, Score};
use super::space::{dimensions, with_gains, Dimension};
use crate::error::{Error, Result};
use crate::robust::{DrawRunner, RobustEval, RobustScore, RobustSpec};
use crate::run::Prepared;
use crate::scenario::Case;

/// What to tune and how.
#[derive(Debug, Clone, PartialEq)]
pub struct TuneSpec {
    /// The case whose other gains are kept, and whose tuned gains start the search.
    pub case: u32,
    /// The gains to tune; empty: [`default_gains`].
    pub gains: Vec<String>,
    /// Start values replacing the case's.
    pub start: BTreeMap<String, f64>,
    /// Search intervals `[lo, hi]`; default `[start/100, start·100]`.
    pub bounds: BTreeMap<String, (f64, f64)>,
    /// `(follower, leader)`: the follower gain is set equal to the tuned leader.
    pub ties: Vec<(String, String)>,
    /// The number of simulations, at most.
    pub budget: usize,
    pub seed: u64,
    /// CMA-ES population of the first run (doubled at each restart); default 4 + 3 ln n,
    /// at least 8.
    pub population: Option<usize>,
    /// Integrator steps per evaluation, at most (a run that needs more, a stiff or
    /// chattering loop, scores as failed); default [`default_max_steps`].
    pub max_steps: Option<u64>,
    pub objective: Objective,
    /// Score each candidate on drawn plants instead of the nominal one ([`crate::robust`]);
    /// the draws are the seed's.
    pub robust: Option<RobustSpec>,
}

impl TuneSpec {
    pub fn new(case: u32) -> Self {
        Self {
            case,
            gains: Vec::new(),
            start: BTreeMap::new(),
            bounds: BTreeMap::new(),
            ties: Vec::new(),
            budget: 2000,
            seed: 1,
            population: None,
            max_steps: None,
            objective: Objective::default(),
            robust: None,
        }
    }
}

/// The best cost after a number of evaluations.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HistoryPoint {
    pub evals: usize,
    pub best: f64,
}

/// What a search found.
#[derive(Debug, Clone)]
pub struct TuneResult {
    pub dims: Vec<Dimension>,
    /// The best gains, by name, in `dims` order.
    pub best: Vec<(String, f64)>,
    /// The best and the start gains on the nominal plant (the scenario's grid and step cap).
    pub best_score: Score,
    pub start_score: Score,
    /// Candidates evaluated.
    pub evals: usize,
    /// CMA-ES runs (1 + restarts).
    pub runs: usize,
    /// The best score (robust when the search is) against candidates evaluated.
    pub history: Vec<HistoryPoint>,
    /// What a robust search adds.
    pub robust: Option<RobustOutcome>,
}

/// The robust scores of the best and the start gains (every draw run), and the search's work.
#[derive(Debug, Clone)]
pub struct RobustOutcome {
    pub best: RobustScore,
    pub start: RobustScore,
    /// Simulations run (draws of all candidates).
    pub sims: usize,
    /// Candidates abandoned before their last batch.
    pub abandoned: usize,
    /// The grid and the step budget of each draw's run.
    pub output_dt: f64,
    pub max_steps: u64,
}

/// Where the search is, after each candidate (for a progress bar).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Progress {
    /// The best score so far.
    pub best: f64,
    /// A robust search: the fraction of the best candidate's draws that are stable.
    pub stable: Option<f64>,
}

/// Ten integrator steps per output row and per control sample: a good design needs a few
/// per row; a gain set that makes the loop stiff would otherwise take up to the scenario's
/// `max_steps` (20 million by default) and stall the search.
pub fn default_max_steps(v: &Prepared) -> u64 {
    let c = &v.config;
    let rows = c.duration / c.output_dt + 1.0;
    let samples = match c.mode {
        crate::ControlMode::Sampled { fs } => c.duration * fs,
        crate::ControlMode::Continuous => 0.0,
    };
    (10.0 * (rows + samples)).ceil().min(u64::MAX as f64) as u64
}

/// Runs the search. `on_eval` is called after every candidate (from rayon's threads; for a
/// progress bar).
pub fn tune(
    v: &Prepared,
    spec: &TuneSpec,
    on_eval: &(dyn Fn(&Progress) + Sync),
) -> Result<TuneResult> {
    tune_with(v, spec, on_eval, None)
}

/// [`tune`] with a robust search's draws run by `runner` (the Python package's executor); the
/// result is the same as [`tune`]'s.
pub fn tune_with(
    v: &Prepared,
    spec: &TuneSpec,
    on_eval: &(dyn Fn(&Progress) + Sync),
    runner: Option<&dyn DrawRunner>,
) -> Result<TuneResult> {
    spec.objective.validate(v)?;
    let robust = spec
        .robust
        .as_ref()
        .map(|r| RobustEval::new(v, r, spec.seed, spec.max_steps))
        .transpose()?;
    let mut capped = v.clone();
    let cap = spec.max_steps.unwrap_or_else(|| default_max_steps(v));
    if cap == 0 {
        return Err(Error::Search("max_steps must be > 0".into()));
    }
    capped.config.integrator.max_steps = capped.config.integrator.max_steps.min(cap);
    let v = &capped;
    let dims = dimensions(v, spec)?;
    if spec.budget < 2 {
        return Err(Error::Search(format!(
            "budget {} is too small: at least 2 evaluations",
            spec.budget
        )));
    }
    let case = v.case(spec.case)?.clone();
    let n = dims.len();
    let pop0 = spec
        .population
        .unwrap_or_else(|| (4.0 + 3.0 * (n as f64).ln()).floor().max(8.0) as usize);
    if pop0 < 2 {
        return Err(Error::Search(format!(
            "population {pop0} must be at least 2"
        )));
    }
    let gains_of = |x: &[f64]| -> Vec<(String, f64)> {
        dims.iter()
            .zip(x)
            .map(|(d, &xi)| {
                let (lo, hi) = d.bounds();
                (d.name.clone(), d.gain_of(xi.clamp(lo, hi)))
            })
            .collect()
    };
    // Outside the box: the clamped point's score plus the squared distance (search units).
    let outside = |x: &[f64]| -> f64 {
        dims.iter()
            .zip(x)
            .map(|(d, &xi)| {
                let (lo, hi) = d.bounds();
                let e = if xi < lo {
                    lo - xi
                } else if xi > hi {
                    xi - hi
                } else {
                    0.0
                };
                e * e
            })
            .sum()
    };
    // One candidate's cost, and its stable fraction when robust; `incumbent` is the best
    // score before its generation (for abandoning a robust candidate).
    let sims = AtomicUsize::new(0);
    let abandoned = AtomicUsize::new(0);
    let cost_of = |c: &Case, incumbent: f64| -> Result<(f64, Option<f64>)> {
        match &robust {
            Some(r) => {
                let s = r.score_with(&spec.objective, c, incumbent, runner)?;
                sims.fetch_add(s.draws.len(), Ordering::Relaxed);
                if s.abandoned {
                    abandoned.fetch_add(1, Ordering::Relaxed);
                }
                Ok((s.cost, Some(s.stable_fraction())))
            }
            None => {
                sims.fetch_add(1, Ordering::Relaxed);
                Ok((score(&spec.objective, v, c)?.0.cost, None))
            }
        }
    };
    let evals = AtomicUsize::new(0);
    let incumbent = AtomicU64::new(f64::INFINITY.to_bits());
    let best_seen = Mutex::new((f64::INFINITY, None::<f64>));
    let failure: Mutex<Option<Error>> = Mutex::new(None);
    let report = |cost: f64, stable: Option<f64>| {
        let p = {
            let mut b = best_seen.lock().unwrap_or_else(|p| p.into_inner());
            if cost < b.0 {
                *b = (cost, stable);
            }
            Progress {
                best: b.0,
                stable: b.1,
            }
        };
        on_eval(&p);
    };
    let evaluate = |x: &[f64]| -> f64 {
        let gains = gains_of(x);
        let c = with_gains(&case, &gains, &spec.ties, String::new());
        let penalty = outside(x);
        let bound = f64::from_bits(incumbent.load(Ordering::Relaxed)) - penalty;
        let (cost, stable) = match cost_of(&c, bound) {
            Ok((cost, stable)) => (cost + penalty, stable),
            Err(e) => {
                failure
                    .lock()
                    .unwrap_or_else(|p| p.into_inner())
                    .get_or_insert(e);
                (f64::INFINITY, None)
            }
        };
        evals.fetch_add(1, Ordering::Relaxed);
        report(cost, stable);
        // cmaes rejects NaN only; an internal error is +inf (the search moves away) and is
        // reported after the run.
        cost
    };

    let x0: Vec<f64> = dims.iter().map(|d| d.to_search(d.start)).collect();
    let start_case = with_gains(&case, &gains_of(&x0), &spec.ties, String::new());
    let (start_score, _) = score(&spec.objective, v, &start_case)?;
    let start_robust = robust
        .as_ref()
        .map(|r| r.score_with(&spec.objective, &start_case, f64::INFINITY, runner))
        .transpose()?;
    evals.fetch_add(1, Ordering::Relaxed);
    sims.fetch_add(
        start_robust.as_ref().map(|s| s.draws.len()).unwrap_or(1),
        Ordering::Relaxed,
    );
    let mut best_x = x0.clone();
    let mut best_cost = start_robust
        .as_ref()
        .map(|s| s.cost)
        .unwrap_or(start_score.cost);
    report(
        best_cost,
        start_robust.as_ref().map(|s| s.stable_fraction()),
    );
    let mut history = vec![HistoryPoint {
        evals: 1,
        best: best_cost,
    }];
    // The restart points' uniform numbers (the search itself uses the cmaes crate's RNG).
    let mut rng = idapbc_rng::SplitMix64::new(spec.seed ^ 0xD1B5_4A32_D192_ED03);
    let mut runs = 0;
    let mut mean = x0.clone();
    // One e-fold for log gains; a fifth of the interval for linear ones.
    let sigma0 = if dims.iter().all(|d| d.log) {
        1.0
    } else {
        dims.iter()
            .map(|d| {
                let (lo, hi) = d.bounds();
                if d.log {
                    1.0
                } else {
                    0.2 * (hi - lo)
                }
            })
            .fold(f64::INFINITY, f64::min)
    };
    while evals.load(Ordering::Relaxed) + pop0 <= spec.budget {
        let done = evals.load(Ordering::Relaxed);
        let pop = pop0 << runs.min(6);
        let remaining = spec.budget - done;
        if pop > remaining {
            break;
        }
        let f = |x: &DVector<f64>| evaluate(x.as_slice());
        let mut cma = CMAESOptions::new(mean.clone(), sigma0)
            .population_size(pop)
            .max_function_evals(remaining - remaining % pop)
            .seed(spec.seed.wrapping_add(runs as u64))
            .build(&f)
            .map_err(|e| Error::Search(format!("CMA-ES options: {e:?}")))?;
        runs += 1;
        loop {
            incumbent.store(best_cost.to_bits(), Ordering::Relaxed);
            let stop = cma.next_parallel();
            if let Some(b) = cma.overall_best_individual() {
                if b.value < best_cost {
                    best_cost = b.value;
                    best_x = b.point.as_slice().to_vec();
                }
            }
            history.push(HistoryPoint {
                evals: done + cma.function_evals(),
                best: best_cost,
            });
            if stop.is_some() {
                break;
            }
        }
        if let Some(e) = failure.lock().unwrap_or_else(|p| p.into_inner()).take() {
            return Err(Error::Evaluation(Box::new(e)));
        }
        // The next run starts from a uniform point of the box (a global restart).
        mean = dims
            .iter()
            .map(|d| {
                let (lo, hi) = d.bounds();
                lo + (hi - lo) * rng.next_f64()
            })
            .collect();
    }
    let best = gains_of(&best_x);
    let best_case = with_gains(&case, &best, &spec.ties, String::new());
    let (best_score, _) = score(&spec.objective, v, &best_case)?;
    let robust = match (robust, start_robust) {
        (Some(r), Some(start)) => Some(RobustOutcome {
            best: r.score_with(&spec.objective, &best_case, f64::INFINITY, runner)?,
            start,
            sims: sims.load(Ordering::Relaxed),
            abandoned: abandoned.load(Ordering::Relaxed),
            output_dt: r.base.config.output_dt,
            max_steps: r.base.config.integrator.max_steps,
        }),
        _ => None,
    };
    Ok(TuneResult {
        dims,
        best,
        best_score,
        start_score,
        evals: evals.load(Ordering::Relaxed),
        runs,
        history,
        robust,
    })
}

/// A robust tune's check on a fresh Monte Carlo: each of `cases` (the robust winner, the
/// nominal winner, the baseline) on `runs` plants of `seed` drawn as the search drew, on the
/// Monte Carlo's grid, each plant classified by the catch test and each run scored by the
/// search's objective. `done` is called after each run.
pub fn fresh_check(
    v: &Prepared,
    cases: &[Case],
    spec: &TuneSpec,
    runs: usize,
    seed: u64,
    done: &(dyn Fn() + Sync),
) -> Result<Vec<crate::montecarlo::McResult>> {
    use crate::montecarlo::{self, McSpec};
    let r = spec
        .robust
        .as_ref()
        .ok_or_else(|| Error::Search("a fresh check needs a robust search".into()))?;
    let mut cv = v.clone();
    cv.scenario.cases = crate::replay::renumbered(cases);
    (1..=cases.len() as u32)
        .map(|i| {
            let mc = McSpec {
                keep: r.keep.clone(),
                output_dt: Some(montecarlo::default_output_dt(v)),
                catchable: true,
                objective: Some(spec.objective.clone()),
                ..McSpec::new(i, r.spread, runs, seed)
            };
            montecarlo::montecarlo(&cv, &mc, done)
        })
        .collect()
}
