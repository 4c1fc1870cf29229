//! Gain tuning: a derivative-free global search (CMA-ES with increasing-population restarts,
//! the `cmaes` crate) over some of a case's gains, each evaluation a closed-loop simulation of
//! the scenario. Deterministic for a given seed: the search samples with its own seeded RNG
//! and every evaluation is a deterministic simulation, whatever order rayon runs them in.
//!
//! The objective ([`Objective`]) scores the response against the design's equilibrium q*, in
//! units of each coordinate's initial error, plus penalties that dominate any feasible score:
//! leaving the domain (or any failed run), not settling, exceeding the voltage limit. The
//! paper's NMAE/NRMSE are not optimised: they divide by the response's own range, so a worse
//! response can score better; they are reported beside it.

use std::collections::BTreeMap;
use std::sync::atomic::{AtomicU64, AtomicUsize, Ordering};
use std::sync::Mutex;

use cmaes::{CMAESOptions, DVector};
use idapbc_codegen::ir::{Constraint, ParamKind};

use crate::cost::{self, Targets, FAIL_COST, SETTLE_PENALTY, VOLTAGE_PENALTY};
use crate::error::{Error, Result};
use crate::metrics;
use crate::robust::{RobustEval, RobustScore, RobustSpec};
use crate::run::{run_variant_case, Prepared};
use crate::scenario::Case;
use crate::summary::{self, CaseSummary};
use crate::trajectory::Trajectory;

/// The integral of the error the objective takes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Criterion {
    /// (2/T²) ∫ t |e| dt: 1 for an error that stays at its initial value.
    #[default]
    Itae,
    /// (1/T) ∫ |e| dt.
    Iae,
    /// (1/T) ∫ e² dt.
    Ise,
    /// Oscillation amplitude (max − min)/2 over the scenario's `oscillation_window`.
    Amplitude,
}

impl Criterion {
    pub const ALL: [(&'static str, Criterion); 4] = [
        ("itae", Criterion::Itae),
        ("iae", Criterion::Iae),
        ("ise", Criterion::Ise),
        ("amplitude", Criterion::Amplitude),
    ];

    pub fn name(self) -> &'static str {
        Self::ALL
            .iter()
            .find(|(_, c)| *c == self)
            .map(|(n, _)| *n)
            .unwrap_or("itae")
    }

    fn formula(self) -> &'static str {
        match self {
            Criterion::Itae => "(2/T²) ∫₀ᵀ t |e_i(t)| dt",
            Criterion::Iae => "(1/T) ∫₀ᵀ |e_i(t)| dt",
            Criterion::Ise => "(1/T) ∫₀ᵀ e_i(t)² dt",
            Criterion::Amplitude => "(max − min)/2 of e_i over the oscillation window",
        }
    }
}

/// What the tuner minimises.
#[derive(Debug, Clone, PartialEq)]
pub struct Objective {
    /// The criteria and their weights (summed); default ITAE alone.
    pub criteria: Vec<(Criterion, f64)>,
    /// Weight per configuration coordinate, by name (default 1 each).
    pub weights: BTreeMap<String, f64>,
    /// Penalise max |v| above this (V); `None`: no limit.
    pub v_limit: Option<f64>,
    /// Weight of each configuration coordinate's overshoot fraction, by name (default none).
    pub overshoot: BTreeMap<String, f64>,
    /// Weight of the largest settling time over T (default 0).
    pub settling: f64,
}

impl Default for Objective {
    fn default() -> Self {
        Self {
            criteria: vec![(Criterion::Itae, 1.0)],
            weights: BTreeMap::new(),
            v_limit: None,
            overshoot: BTreeMap::new(),
            settling: 0.0,
        }
    }
}

impl Objective {
    /// The objective in words, for the output.
    pub fn describe(&self, v: &Prepared) -> String {
        let q = &v.system.state[..2];
        let w: Vec<String> = q
            .iter()
            .map(|n| format!("{n}: {}", self.weight(n)))
            .collect();
        let limit = match self.v_limit {
            Some(l) => format!("+ {VOLTAGE_PENALTY} + (max|v| − {l})/{l} if max|v| > {l} V"),
            None => "no voltage limit".into(),
        };
        let mut extra = String::new();
        for (n, w) in &self.overshoot {
            extra.push_str(&format!(" + {w} × overshoot of {n} / |{n}_final − {n}(0)|"));
        }
        if self.settling > 0.0 {
            extra.push_str(&format!(" + {} × max_i t_s,i / T", self.settling));
        }
        let crit: Vec<String> = self
            .criteria
            .iter()
            .map(|(c, k)| {
                let f = format!("Σ_i w_i {} / Σ_i w_i", c.formula());
                if *k == 1.0 {
                    f
                } else {
                    format!("{k} × {f}")
                }
            })
            .collect();
        format!(
            "J = {}{extra}, with e_i = (q_i − q*_i)/|q_i(0) − q*_i| (or /1 if that is 0), weights {{{}}}; {}; + {SETTLE_PENALTY} × (coordinates not settled, by the end, into the band of {} of their largest deviation from the predicted final value)/2; a failed run (out of the domain, non-finite) scores {FAIL_COST} + the fraction of T it did not complete",
            crit.join(" + "),
            w.join(", "),
            limit,
            v.scenario.metrics.settling_band,
        )
    }

    fn weight(&self, name: &str) -> f64 {
        self.weights.get(name).copied().unwrap_or(1.0)
    }

    pub fn validate(&self, v: &Prepared) -> Result<()> {
        let q = &v.system.state[..2];
        for (n, &w) in &self.weights {
            if !q.contains(&n.as_str()) {
                return Err(Error::Objective(format!(
                    "weight of {n:?}: not a configuration coordinate of {} ({})",
                    v.system.name,
                    q.join(", ")
                )));
            }
            if !(w.is_finite() && w >= 0.0) {
                return Err(Error::Objective(format!(
                    "weight of {n} = {w} must be finite and >= 0"
                )));
            }
        }
        if q.iter().map(|n| self.weight(n)).sum::<f64>() <= 0.0 {
            return Err(Error::Objective(
                "the weights sum to 0: nothing to minimise".into(),
            ));
        }
        if let Some(l) = self.v_limit {
            if !(l.is_finite() && l > 0.0) {
                return Err(Error::Objective(format!(
                    "voltage limit {l} must be finite and > 0"
                )));
            }
        }
        for (n, &w) in &self.overshoot {
            if !q.contains(&n.as_str()) {
                return Err(Error::Objective(format!(
                    "overshoot weight of {n:?}: not a configuration coordinate of {} ({})",
                    v.system.name,
                    q.join(", ")
                )));
            }
            if !(w.is_finite() && w >= 0.0) {
                return Err(Error::Objective(format!(
                    "overshoot weight of {n} = {w} must be finite and >= 0"
                )));
            }
        }
        if !(self.settling.is_finite() && self.settling >= 0.0) {
            return Err(Error::Objective(format!(
                "settling weight {} must be finite and >= 0",
                self.settling
            )));
        }
        if self.criteria.is_empty() {
            return Err(Error::Objective("no criterion to minimise".into()));
        }
        for (c, k) in &self.criteria {
            if !(k.is_finite() && *k >= 0.0) {
                return Err(Error::Objective(format!(
                    "weight {k} of criterion {} must be finite and >= 0",
                    c.name()
                )));
            }
        }
        if self
            .criteria
            .iter()
            .any(|(c, _)| *c == Criterion::Amplitude)
            && v.scenario.metrics.oscillation_window.is_none()
        {
            return Err(Error::Objective(format!(
                "criterion amplitude needs [metrics] oscillation_window in scenario {}",
                v.scenario.name
            )));
        }
        Ok(())
    }
}

/// One evaluated response.
#[derive(Debug, Clone)]
pub struct Score {
    /// The objective J.
    pub cost: f64,
    /// Its criterion part.
    pub criterion: f64,
    /// Per configuration coordinate: the settling time into the band around the predicted
    /// final value ([`crate::cost::final_values`]); `None` if it does not settle there.
    pub settling: Vec<Option<f64>>,
    /// Per configuration coordinate: the swing past the predicted final value, away from the
    /// start (the signal's unit).
    pub overshoot: Vec<f64>,
    pub max_abs_v: f64,
    /// Why the run failed, if it did.
    pub failure: Option<String>,
}

impl Score {
    /// The number of configuration coordinates that do not settle.
    pub fn unsettled(&self) -> usize {
        self.settling.iter().filter(|s| s.is_none()).count()
    }
}

impl Objective {
    /// The weighted, normalised criterion of a completed run about `q_star`.
    pub fn criterion(&self, v: &Prepared, traj: &Trajectory, q_star: [f64; 2]) -> Result<f64> {
        let obj = self;
        let t = &traj.t;
        let big_t = v.config.duration;
        let mut num = 0.0;
        let mut den = 0.0;
        for (i, name) in traj.q_names().iter().enumerate() {
            let w = obj.weight(name);
            if w == 0.0 {
                continue;
            }
            let y = traj
                .column(name)
                .ok_or_else(|| Error::Internal(format!("no column {name}")))?;
            let s0 = (y[0] - q_star[i]).abs();
            let scale = if s0 > 0.0 { s0 } else { 1.0 };
            let e: Vec<f64> = y.iter().map(|&yi| (yi - q_star[i]) / scale).collect();
            let integral = |f: &dyn Fn(f64, f64) -> f64| -> f64 {
                t.windows(2)
                    .zip(e.windows(2))
                    .map(|(tw, ew)| 0.5 * (tw[1] - tw[0]) * (f(tw[0], ew[0]) + f(tw[1], ew[1])))
                    .sum()
            };
            let mut c = 0.0;
            for (crit, k) in &obj.criteria {
                c += k * match crit {
                    Criterion::Itae => 2.0 / (big_t * big_t) * integral(&|t, e| t * e.abs()),
                    Criterion::Iae => integral(&|_, e| e.abs()) / big_t,
                    Criterion::Ise => integral(&|_, e| e * e) / big_t,
                    Criterion::Amplitude => {
                        let w = v.scenario.metrics.oscillation_window.unwrap_or(big_t);
                        metrics::oscillation_amplitude(t, &e, w)?
                    }
                };
            }
            num += w * c;
            den += w;
        }
        Ok(num / den)
    }
}

/// The score of a run that failed at the fraction `done` of T, with its cause.
fn failed_score(done: f64, why: String) -> Score {
    Score {
        cost: cost::failed(done),
        criterion: f64::INFINITY,
        settling: vec![None; 2],
        overshoot: vec![f64::INFINITY; 2],
        max_abs_v: f64::INFINITY,
        failure: Some(why),
    }
}

/// Scores a run of a case: a failed simulation is a failed score; an error is an internal
/// problem (a missing column, a bad metric window).
pub fn score_run(
    obj: &Objective,
    v: &Prepared,
    targets: &Targets,
    run: &Result<Trajectory>,
) -> Result<Score> {
    let traj = match run {
        Ok(t) => t,
        Err(e) => {
            let done = cost::completed_fraction(e, v.config.duration);
            return Ok(failed_score(done, e.chain()));
        }
    };
    let c = obj.criterion(v, traj, targets.q_star)?;
    let m = &v.scenario.metrics;
    let q = traj.q_names();
    let mut settling = Vec::new();
    let mut overshoot = Vec::new();
    let mut cost = c;
    for (i, n) in q.iter().enumerate() {
        let y = traj
            .column(n)
            .ok_or_else(|| Error::Internal(format!("no column {n}")))?;
        let target = targets.finals[i];
        settling.push(cost::settling_to(
            &traj.t,
            y,
            target,
            m.settling_band,
            m.steady_state_window,
        ));
        let os = metrics::overshoot(y, target).ok();
        overshoot.push(os.map(|o| o.absolute).unwrap_or(0.0));
        if let Some(w) = obj.overshoot.get(*n) {
            cost += w * os.map(|o| o.fraction).unwrap_or(0.0);
        }
    }
    let unsettled = settling.iter().filter(|s| s.is_none()).count();
    cost += cost::unsettled(unsettled);
    if obj.settling > 0.0 {
        let big_t = v.config.duration;
        let ts = settling
            .iter()
            .map(|s| s.unwrap_or(big_t))
            .fold(0.0, f64::max);
        cost += obj.settling * ts / big_t;
    }
    let max_abs_v = traj
        .column("v")
        .ok_or_else(|| Error::Internal("no column v".into()))?
        .iter()
        .fold(0.0f64, |m, x| m.max(x.abs()));
    if let Some(l) = obj.v_limit {
        if max_abs_v > l {
            cost += VOLTAGE_PENALTY + (max_abs_v - l) / l;
        }
    }
    Ok(Score {
        cost,
        criterion: c,
        settling,
        overshoot,
        max_abs_v,
        failure: None,
    })
}

/// Scores one case of a variant (a full simulation). Never fails for a bad response: a failed
/// run is a score; an error is an internal problem (a missing column, a bad metric window).
pub fn score(obj: &Objective, v: &Prepared, case: &Case) -> Result<(Score, Option<CaseSummary>)> {
    let run = run_variant_case(v, case);
    let summary = match &run {
        Ok(traj) => Some(summary::summarize(v, case, traj, None, None)?),
        Err(_) => None,
    };
    let s = score_run(obj, v, &Targets::of(v, case)?, &run)?;
    Ok((s, summary))
}

/// One tuned gain: its search interval and how it is searched.
#[derive(Debug, Clone, PartialEq)]
pub struct Dimension {
    pub name: String,
    pub start: f64,
    pub lo: f64,
    pub hi: f64,
    /// Searched as ln(gain) (gains that must be > 0 or ≥ 0), or linearly.
    pub log: bool,
}

impl Dimension {
    fn to_search(&self, g: f64) -> f64 {
        if self.log {
            g.ln()
        } else {
            g
        }
    }
    fn gain_of(&self, x: f64) -> f64 {
        if self.log {
            x.exp()
        } else {
            x
        }
    }
    fn bounds(&self) -> (f64, f64) {
        (self.to_search(self.lo), self.to_search(self.hi))
    }
}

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

/// The gains tuned when none are named: for a plain IDA-PBC case, the non-integral gains the
/// law's voltage depends on (read from the model: each is perturbed at a few states); for an
/// iIDA-PBC case, the integral gains.
pub fn default_gains(v: &Prepared, case: &Case) -> Result<Vec<String>> {
    let system = v.system;
    let integral = system.integral_gains();
    if !case.is_plain_ida_pbc(system) {
        return Ok(integral.iter().map(|s| s.to_string()).collect());
    }
    let base = v.params(case)?;
    let states: Vec<Vec<f64>> = (1..=3)
        .map(|k| {
            let f = 0.1 * f64::from(k);
            let mut s: Vec<f64> = system
                .guard
                .iter()
                .map(|[lo, hi]| {
                    if lo.is_finite() && hi.is_finite() {
                        f * (hi - lo) / 2.0
                    } else {
                        f
                    }
                })
                .collect();
            s.push(0.0); // ζ
            s
        })
        .collect();
    let v_of = |params: &[(String, f64)]| -> Result<Vec<f64>> {
        let mut out = Vec::new();
        for s in &states {
            let r = system.eval(idapbc_codegen::interface::STEP, s, params)?;
            out.push(
                r.first()
                    .and_then(|o| o.first())
                    .copied()
                    .unwrap_or(f64::NAN),
            );
        }
        Ok(out)
    };
    let v0 = v_of(&base)?;
    let mut used = Vec::new();
    for g in system.gains() {
        if integral.contains(&g) {
            continue;
        }
        let mut p = base.clone();
        for (n, val) in &mut p {
            if n == g {
                *val = if *val == 0.0 { 1.0 } else { 1.5 * *val };
            }
        }
        if v_of(&p)? != v0 {
            used.push(g.to_string());
        }
    }
    Ok(used)
}

/// The search space of a spec, checked against the model's gains and constraints.
pub fn dimensions(v: &Prepared, spec: &TuneSpec) -> Result<Vec<Dimension>> {
    let case = v.case(spec.case)?;
    let names = if spec.gains.is_empty() {
        default_gains(v, case)?
    } else {
        spec.gains.clone()
    };
    if names.is_empty() {
        return Err(Error::Space("no gains to tune".into()));
    }
    if case.is_plain_ida_pbc(v.system) {
        if let Some(g) = names
            .iter()
            .find(|n| v.system.integral_gains().contains(&n.as_str()))
        {
            return Err(Error::Space(format!("case {} is plain IDA-PBC (integral gains 0): tuning {g} alone would mix the two designs; tune an iIDA-PBC case", case.number)));
        }
    }
    let model = v.system.model();
    let mut dims: Vec<Dimension> = Vec::new();
    for name in &names {
        let p = model
            .params
            .iter()
            .find(|p| &p.name == name)
            .ok_or_else(|| {
                Error::Space(format!(
                    "{}: unknown gain {name:?}; the model's gains are {}",
                    v.system.name,
                    v.system.gains().join(", ")
                ))
            })?;
        if p.kind != ParamKind::Gain {
            return Err(Error::Space(format!(
                "{name} is a physical parameter of {}, not a gain",
                v.system.name
            )));
        }
        if dims.iter().any(|d| &d.name == name) {
            return Err(Error::Space(format!("gain {name} is named twice")));
        }
        let start = spec
            .start
            .get(name)
            .copied()
            .unwrap_or_else(|| case.gain(v.system, name));
        if !p.constraint.holds(start) {
            return Err(Error::Space(format!(
                "start value {name} = {start} must be {}",
                p.constraint.requirement()
            )));
        }
        let log = p.constraint != Constraint::Any;
        if log && start <= 0.0 {
            return Err(Error::Space(format!("start value {name} = {start}: a gain searched on a log scale must start > 0 (give --start {name}=…)")));
        }
        let (lo, hi) = match spec.bounds.get(name) {
            Some(&b) => b,
            None if log => (start / 100.0, start * 100.0),
            None => {
                return Err(Error::Space(format!(
                    "{name} may be any number: give its bounds (--bounds {name}=lo:hi)"
                )))
            }
        };
        if !(lo.is_finite() && hi.is_finite() && lo < hi) {
            return Err(Error::Space(format!(
                "bounds of {name} [{lo}, {hi}] must be finite with lo < hi"
            )));
        }
        if log && lo <= 0.0 {
            return Err(Error::Space(format!(
                "bounds of {name} [{lo}, {hi}]: the lower bound must be > 0"
            )));
        }
        if !(lo <= start && start <= hi) {
            return Err(Error::Space(format!(
                "start value {name} = {start} is outside its bounds [{lo}, {hi}]"
            )));
        }
        dims.push(Dimension {
            name: name.clone(),
            start,
            lo,
            hi,
            log,
        });
    }
    for n in spec.start.keys().chain(spec.bounds.keys()) {
        if !names.contains(n) {
            return Err(Error::Space(format!(
                "a start or bounds for {n}, which is not tuned (tuned: {})",
                names.join(", ")
            )));
        }
    }
    for (follower, leader) in &spec.ties {
        if !names.contains(leader) {
            return Err(Error::Space(format!(
                "tie {follower}={leader}: {leader} is not tuned"
            )));
        }
        if names.contains(follower) {
            return Err(Error::Space(format!(
                "tie {follower}={leader}: {follower} is tuned itself"
            )));
        }
        if !v.system.gains().contains(&follower.as_str()) {
            return Err(Error::Space(format!(
                "tie {follower}={leader}: {follower} is not a gain of {}",
                v.system.name
            )));
        }
    }
    Ok(dims)
}

/// The case with these gains (and the ties) set; label as given.
pub fn with_gains(
    case: &Case,
    values: &[(String, f64)],
    ties: &[(String, String)],
    label: String,
) -> Case {
    let mut c = case.clone();
    c.label = label;
    for (n, val) in values {
        c.gains.insert(n.clone(), *val);
    }
    for (follower, leader) in ties {
        if let Some((_, val)) = values.iter().find(|(n, _)| n == leader) {
            c.gains.insert(follower.clone(), *val);
        }
    }
    c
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
                let s = r.score(&spec.objective, c, incumbent)?;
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
        .map(|r| r.score(&spec.objective, &start_case, f64::INFINITY))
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
            best: r.score(&spec.objective, &best_case, f64::INFINITY)?,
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
    cv.scenario.cases = cases
        .iter()
        .enumerate()
        .map(|(i, c)| {
            let mut c = c.clone();
            c.number = i as u32 + 1;
            c.compare_to = None;
            c
        })
        .collect();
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
