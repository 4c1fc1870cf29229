//! Robustness under parameter spread: every physical parameter of the simulated plant drawn
//! uniformly within ±spread of its nominal value ([`crate::draws`]), the controller kept on the
//! nominal values (its model is the design's, the plant is not). Each run is the scenario's
//! case with that plant; runs go in parallel, and each run's draw depends only on the seed and
//! its index, so the result is the same whatever order rayon runs them in. Optionally each
//! plant is also classified by the gain-free catch test ([`crate::catch`]), and each run scored
//! by a tuner's objective.

use rayon::prelude::*;

use crate::catch::{Catch, CatchTest};
use crate::cost::{self, Targets};
use crate::draws::DrawSpec;
use crate::error::{Error, Result};
use crate::run::{run_case, Prepared};
use crate::summary;
use crate::trajectory::Trajectory;
use crate::tune::objective::{score_run, Objective};

/// What to draw and run.
#[derive(Debug, Clone, PartialEq)]
pub struct McSpec {
    pub case: u32,
    /// Each parameter is `nominal · (1 + spread · u)`, `u` uniform in [−1, 1].
    pub spread: f64,
    pub runs: usize,
    pub seed: u64,
    /// Parameters kept at their nominal values (e.g. `g`); the rest are drawn.
    pub keep: Vec<String>,
    /// The output grid of each run (coarser is faster; the settling test uses it); `None`:
    /// the scenario's.
    pub output_dt: Option<f64>,
    /// Classify each plant by the catch test (the physical bound).
    pub catchable: bool,
    /// Score each run by this objective too (the tuner's, [`score_run`]).
    pub objective: Option<Objective>,
}

impl McSpec {
    /// `runs` runs of `case`, every parameter drawn within ±`spread`, on the scenario's grid,
    /// nothing kept, no catch test, no objective.
    pub fn new(case: u32, spread: f64, runs: usize, seed: u64) -> Self {
        Self {
            case,
            spread,
            runs,
            seed,
            keep: Vec::new(),
            output_dt: None,
            catchable: false,
            objective: None,
        }
    }

    /// The plants' draws.
    pub fn draws(&self) -> DrawSpec {
        DrawSpec {
            spread: self.spread,
            seed: self.seed,
            keep: self.keep.clone(),
        }
    }
}

/// The Monte Carlo's default output grid: the scenario's, or 10 ms if that is finer (the
/// settling test needs no finer grid, and the runs are several times faster).
pub fn default_output_dt(v: &Prepared) -> f64 {
    v.config.output_dt.max(0.01)
}

/// How a run ended.
#[derive(Debug, Clone, PartialEq)]
pub enum Ending {
    /// The run completed: whether each configuration coordinate settled (into the band of the
    /// scenario's `settling_band` of its largest deviation from its final value, before the
    /// last `steady_state_window`).
    Completed { settled: [bool; 2] },
    /// The controller refused a state outside its certified domain.
    LeftDomain { t: f64, what: String },
    /// Any other failure (non-finite state, integrator failure, a plant that cannot be built).
    Failed { t: Option<f64>, what: String },
}

/// One run.
#[derive(Debug, Clone)]
pub struct McRun {
    pub index: usize,
    /// The simulated plant's parameters, by name, and each one's draw `u` in [−1, 1].
    pub params: Vec<(String, f64, f64)>,
    pub ending: Ending,
    /// `(q, q̇)` and ζ at T (NaN for a run that did not complete).
    pub finals: [f64; 4],
    pub zeta: f64,
    pub max_abs_v: f64,
    /// Oscillation amplitude of each configuration coordinate over the scenario's
    /// `oscillation_window` (its `steady_state_window` if it has none).
    pub amplitude: [f64; 2],
    /// The tuner's ITAE objective about q* plus its penalties: how bad the run is (the worst
    /// run is the one that maximises it).
    pub badness: f64,
    /// The catch test's outcome for the plant ([`McSpec::catchable`]), gain-free.
    pub catch: Option<Catch>,
    /// The run's score by [`McSpec::objective`].
    pub cost: Option<f64>,
}

impl McRun {
    /// Completed in the domain and settled in both coordinates.
    pub fn stable(&self) -> bool {
        matches!(
            self.ending,
            Ending::Completed {
                settled: [true, true]
            }
        )
    }
    pub fn in_domain(&self) -> bool {
        matches!(self.ending, Ending::Completed { .. })
    }
    /// Whether the plant passed the catch test (`None`: not tested).
    pub fn catchable(&self) -> Option<bool> {
        self.catch.map(|c| c.catchable())
    }
}

/// Every run, and what the nominal design predicts.
#[derive(Debug, Clone)]
pub struct McResult {
    pub runs: Vec<McRun>,
    /// The nominal ζ* (iIDA-PBC under a constant disturbance), if there is one.
    pub zeta_star: Option<f64>,
    /// The nominal predicted final configuration.
    pub q_final: [f64; 2],
    /// The drawn parameters' names and nominal values.
    pub nominal: Vec<(String, f64)>,
    /// The catch test, if the plants were classified.
    pub catch: Option<CatchTest>,
}

impl McResult {
    pub fn fraction(&self, f: impl Fn(&McRun) -> bool) -> f64 {
        self.runs.iter().filter(|r| f(r)).count() as f64 / self.runs.len().max(1) as f64
    }

    /// The run with the largest badness.
    pub fn worst(&self) -> Option<&McRun> {
        self.runs
            .iter()
            .max_by(|a, b| a.badness.total_cmp(&b.badness))
    }

    /// For each drawn parameter, the correlation of its draw `u` with the outcome `bad`
    /// (point-biserial; 0 when every run or no run is bad), largest magnitude first.
    pub fn sensitivity(&self, bad: impl Fn(&McRun) -> bool) -> Vec<(String, f64)> {
        let n = self.runs.len() as f64;
        let bad: Vec<f64> = self
            .runs
            .iter()
            .map(|r| if bad(r) { 1.0 } else { 0.0 })
            .collect();
        let mb = bad.iter().sum::<f64>() / n;
        let sb = (bad.iter().map(|b| (b - mb).powi(2)).sum::<f64>() / n).sqrt();
        let mut out: Vec<(String, f64)> = self
            .nominal
            .iter()
            .enumerate()
            .map(|(k, (name, _))| {
                let u: Vec<f64> = self.runs.iter().map(|r| r.params[k].2).collect();
                let mu = u.iter().sum::<f64>() / n;
                let su = (u.iter().map(|x| (x - mu).powi(2)).sum::<f64>() / n).sqrt();
                let cov = u
                    .iter()
                    .zip(&bad)
                    .map(|(x, b)| (x - mu) * (b - mb))
                    .sum::<f64>()
                    / n;
                let r = if sb > 0.0 && su > 0.0 {
                    cov / (su * sb)
                } else {
                    0.0
                };
                (name.clone(), r)
            })
            .collect();
        out.sort_by(|a, b| b.1.abs().total_cmp(&a.1.abs()));
        out
    }
}

fn completed(v: &Prepared, traj: &Trajectory, q_star: [f64; 2]) -> Result<McRun> {
    let m = &v.scenario.metrics;
    let t = &traj.t;
    let settled = settled(v, traj)?;
    let mut amplitude = [0.0; 2];
    let window = m.oscillation_window.unwrap_or(m.steady_state_window);
    for (i, n) in traj.q_names().iter().enumerate() {
        let y = traj
            .column(n)
            .ok_or_else(|| Error::Internal(format!("no column {n}")))?;
        amplitude[i] = crate::metrics::oscillation_amplitude(t, y, window)?;
    }
    let last = traj.len() - 1;
    let col = |n: &str| traj.column(n).map(|c| c[last]).unwrap_or(f64::NAN);
    let s = traj.state_names();
    let criterion = Objective::default().criterion(v, traj, q_star)?;
    let unsettled = settled.iter().filter(|s| !**s).count();
    let max_abs_v = traj
        .column("v")
        .map(|c| c.iter().fold(0.0f64, |a, x| a.max(x.abs())))
        .unwrap_or(f64::NAN);
    Ok(McRun {
        index: 0,
        params: Vec::new(),
        ending: Ending::Completed { settled },
        finals: [col(s[0]), col(s[1]), col(s[2]), col(s[3])],
        zeta: col("zeta"),
        max_abs_v,
        amplitude,
        badness: criterion + cost::unsettled(unsettled),
        catch: None,
        cost: None,
    })
}

fn failed(v: &Prepared, e: &Error) -> McRun {
    let sim = e.sim();
    let t = sim.and_then(crate::SimError::time);
    let what = e.chain();
    let ending = match sim {
        Some(crate::SimError::Controller {
            t,
            cause: crate::ControlError::OutOfDomain(w),
            ..
        }) => Ending::LeftDomain {
            t: *t,
            what: w.clone(),
        },
        _ => Ending::Failed { t, what },
    };
    McRun {
        index: 0,
        params: Vec::new(),
        ending,
        finals: [f64::NAN; 4],
        zeta: f64::NAN,
        max_abs_v: f64::NAN,
        amplitude: [f64::NAN; 2],
        badness: cost::failed(cost::completed_fraction(e, v.config.duration)),
        catch: None,
        cost: None,
    }
}

/// Whether each configuration coordinate of a completed run settles: into the band of the
/// scenario's `settling_band` of its largest deviation from its own final value (the mean over
/// the last `steady_state_window`), before that window.
pub fn settled(v: &Prepared, traj: &Trajectory) -> Result<[bool; 2]> {
    let m = &v.scenario.metrics;
    let t = &traj.t;
    let mut settled = [false; 2];
    for (i, n) in traj.q_names().iter().enumerate() {
        let y = traj
            .column(n)
            .ok_or_else(|| Error::Internal(format!("no column {n}")))?;
        let fin = crate::metrics::steady_state(t, y, m.steady_state_window)?;
        settled[i] = cost::settling_to(t, y, fin, m.settling_band, m.steady_state_window).is_some();
    }
    Ok(settled)
}

/// Runs the Monte Carlo; `done()` after each run (from rayon's threads).
pub fn montecarlo(v: &Prepared, spec: &McSpec, done: &(dyn Fn() + Sync)) -> Result<McResult> {
    montecarlo_part(v, spec, 0..spec.runs, done)
}

/// The runs `indices` of the Monte Carlo of `spec` (within `0..spec.runs`): each run as
/// [`montecarlo`] gives it (its draw depends only on the seed and its index), so that parts
/// run anywhere and put together in index order are the whole (the Python package's
/// executors).
pub fn montecarlo_part(
    v: &Prepared,
    spec: &McSpec,
    indices: std::ops::Range<usize>,
    done: &(dyn Fn() + Sync),
) -> Result<McResult> {
    if indices.start > indices.end || indices.end > spec.runs {
        return Err(Error::MonteCarlo(format!(
            "runs {}..{} are not within the Monte Carlo's 0..{}",
            indices.start, indices.end, spec.runs
        )));
    }
    let draws = spec.draws();
    draws.nominal(v)?;
    if spec.runs == 0 {
        return Err(Error::MonteCarlo("runs must be at least 1".into()));
    }
    let case = v.case(spec.case)?.clone();
    let mut base = v.clone();
    if let Some(dt) = spec.output_dt {
        base.config.output_dt = dt;
        base.config.validate().map_err(|cause| Error::Config {
            what: format!("output_dt {dt}"),
            cause,
        })?;
    }
    let nominal = draws.nominal(&base)?;
    // The controller: nominal parameters, the scenario's [controller] settings.
    let params = base.params(&case)?;
    let config = base.scenario.controller.config();
    let q_star = summary::q_star(&base, &case)?;
    let q_final = cost::final_values(&base, &case)?;
    let zeta_star = summary::constant_d(&base)
        .filter(|_| !case.is_plain_ida_pbc(base.system))
        .map(|d| summary::predictions_of(&base, &case, d))
        .transpose()?
        .and_then(|p| p.zeta);
    let catch = spec
        .catchable
        .then(|| CatchTest::new(&base, &case))
        .transpose()?;
    let targets = spec
        .objective
        .as_ref()
        .map(|o| -> Result<_> {
            o.validate(&base)?;
            Targets::of(&base, &case)
        })
        .transpose()?;
    let runs: Vec<McRun> = indices
        .into_par_iter()
        .map(|index| -> Result<McRun> {
            let drawn = draws.plant(&base, &nominal, index);
            let result = drawn.plant.clone().map_err(Error::from).and_then(|p| {
                let mut cfg = base.config.clone();
                cfg.plant = p;
                match &base.scenario.swingup {
                    Some(sw) => {
                        crate::swingup::run_on(&base, &cfg, &params, sw.clone()).map(|(t, _)| t)
                    }
                    None => run_case(base.system, &cfg, &params, config),
                }
            });
            let cost = match (&spec.objective, &targets) {
                (Some(o), Some(t)) => Some(score_run(o, &base, t, &result)?.cost),
                _ => None,
            };
            let mut run = match result.and_then(|traj| completed(&base, &traj, q_star)) {
                Ok(r) => r,
                Err(e) => failed(&base, &e),
            };
            run.index = index;
            run.catch = catch.as_ref().map(|c| match &drawn.plant {
                Ok(p) => c.run(&**p),
                Err(_) => Catch::NotCaught { left: [None; 2] },
            });
            run.cost = cost;
            run.params = drawn.params;
            done();
            Ok(run)
        })
        .collect::<Result<_>>()?;
    Ok(McResult {
        runs,
        zeta_star,
        q_final,
        nominal,
        catch,
    })
}
