//! The tuner's objective: a response scored against the design's equilibrium q*, in units of
//! each coordinate's initial error, plus the penalties of [`crate::cost`].

use std::collections::BTreeMap;

use crate::cost::{self, Targets, FAIL_COST, SETTLE_PENALTY, VOLTAGE_PENALTY};
use crate::error::{Error, Result};
use crate::metrics;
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

    /// The criterion of this name (`itae`, `iae`, `ise`, `amplitude`).
    pub fn parse(name: &str) -> Result<Criterion> {
        let name = name.trim();
        Self::ALL
            .iter()
            .find(|(n, _)| *n == name)
            .map(|(_, c)| *c)
            .ok_or_else(|| {
                Error::Objective(format!(
                    "criterion {name:?}: known criteria are {}",
                    Self::ALL.map(|(n, _)| n).join(", ")
                ))
            })
    }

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

    pub(crate) fn weight(&self, name: &str) -> f64 {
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
    scored_run(obj, v, case).map(|(s, summary, _)| (s, summary))
}

/// [`score`], and the run's trajectory (`None` for a failed run), for a figure of it.
pub fn scored_run(
    obj: &Objective,
    v: &Prepared,
    case: &Case,
) -> Result<(Score, Option<CaseSummary>, Option<crate::Trajectory>)> {
    let run = run_variant_case(v, case);
    let summary = match &run {
        Ok(traj) => Some(summary::summarize(v, case, traj, None, None)?),
        Err(_) => None,
    };
    let s = score_run(obj, v, &Targets::of(v, case)?, &run)?;
    Ok((s, summary, run.ok()))
}
