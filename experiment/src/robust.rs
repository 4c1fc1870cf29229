//! The robust objective: a candidate's gains scored on N plants drawn around the nominal (the
//! Monte Carlo's draws of the tune's seed, [`crate::draws`], fixed before the search and common
//! to every candidate), the controller keeping the nominal model; the score is a risk measure
//! ([`Risk`]) of the stated objective over the draws, a failed draw counted by the objective's
//! failure cost.
//!
//! Draws run in parallel, in batches of [`BATCH`] in index order. After each batch the
//! candidate is abandoned when the risk cannot fall below the incumbent's any more, with every
//! draw not run yet counted at its least possible cost, 0 (a failed draw, such as a stiff one
//! over its step budget, does this at once when the incumbent has no failure). Its score is
//! then the risk over the draws it ran, which is above the incumbent too. The incumbent is the
//! best score before the candidate's generation, so what is run, and every score, depends on
//! the seed only, never on the order the threads finish in.

use std::ops::Range;

use rayon::prelude::*;

use crate::cost::Targets;
use crate::draws::{DrawSpec, Drawn};
use crate::error::{Error, Result};
use crate::montecarlo;
use crate::params::ControllerParams;
use crate::run::{run_case, Prepared};
use crate::scenario::Case;
use crate::tune::{self, Objective};

/// Draws run at once before the abandon test.
pub const BATCH: usize = 4;

/// How the costs of the draws make one score.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Risk {
    /// Their mean.
    Mean,
    /// The largest.
    Worst,
    /// The conditional value at risk at level Q in [0, 1): the mean of the worst fraction
    /// 1 − Q of the draws (the empirical distribution's, the boundary draw weighted by the
    /// fraction of it inside the tail); Q = 0 is the mean, Q → 1 the worst.
    Cvar(f64),
}

impl Risk {
    /// `mean`, `worst` or `cvar:Q`.
    pub fn parse(s: &str) -> Result<Self> {
        let s = s.trim();
        match s {
            "mean" => Ok(Risk::Mean),
            "worst" => Ok(Risk::Worst),
            _ => match s.strip_prefix("cvar:") {
                Some(q) => {
                    let q: f64 = q.trim().parse().map_err(|_| {
                        Error::Draws(format!("risk {s:?}: Q in cvar:Q is not a number"))
                    })?;
                    let r = Risk::Cvar(q);
                    r.validate()?;
                    Ok(r)
                }
                None => Err(Error::Draws(format!(
                    "risk {s:?}: expected mean, worst or cvar:Q (0 <= Q < 1)"
                ))),
            },
        }
    }

    pub fn validate(&self) -> Result<()> {
        if let Risk::Cvar(q) = *self {
            if !(q.is_finite() && (0.0..1.0).contains(&q)) {
                return Err(Error::Draws(format!("risk cvar:{q}: Q must be in [0, 1)")));
            }
        }
        Ok(())
    }

    /// As the command line writes it.
    pub fn name(&self) -> String {
        match self {
            Risk::Mean => "mean".into(),
            Risk::Worst => "worst".into(),
            Risk::Cvar(q) => format!("cvar:{q}"),
        }
    }

    /// In words.
    pub fn describe(&self) -> String {
        match self {
            Risk::Mean => "the mean of J over the draws".into(),
            Risk::Worst => "the largest J over the draws".into(),
            Risk::Cvar(q) => format!(
                "CVaR at {q}: the mean of J over the worst {} % of the draws",
                crate::summary::fmt(100.0 * (1.0 - q))
            ),
        }
    }

    /// The risk of these costs (each ≥ 0; at least one).
    pub fn of(&self, costs: &[f64]) -> f64 {
        let n = costs.len();
        if n == 0 {
            return f64::INFINITY;
        }
        match *self {
            Risk::Mean => costs.iter().sum::<f64>() / n as f64,
            Risk::Worst => costs.iter().copied().fold(f64::NEG_INFINITY, f64::max),
            Risk::Cvar(q) => {
                let mut c = costs.to_vec();
                c.sort_by(|a, b| b.total_cmp(a));
                let mass = (1.0 - q) * n as f64;
                if mass <= 1.0 {
                    return c[0];
                }
                let whole = mass.floor() as usize;
                let mut sum: f64 = c[..whole.min(n)].iter().sum();
                if whole < n {
                    sum += (mass - whole as f64) * c[whole];
                }
                sum / mass
            }
        }
    }

    /// The least risk `n` costs can have when these are some of them and the others ≥ 0:
    /// the risk with the others at 0 (each measure is increasing in every cost).
    pub fn lower_bound(&self, some: &[f64], n: usize) -> f64 {
        let mut c = some.to_vec();
        c.resize(n.max(some.len()), 0.0);
        self.of(&c)
    }
}

/// The plants a robust score is taken over.
#[derive(Debug, Clone, PartialEq)]
pub struct RobustSpec {
    /// Each physical parameter within ±spread of nominal (as `montecarlo --spread`).
    pub spread: f64,
    /// N, the number of plants.
    pub draws: usize,
    pub risk: Risk,
    /// Parameters kept nominal (as `montecarlo --keep`).
    pub keep: Vec<String>,
}

/// One draw's outcome.
#[derive(Debug, Clone, PartialEq)]
pub struct DrawScore {
    pub index: usize,
    /// The objective J on that plant.
    pub cost: f64,
    /// In the domain for the whole run and settled (the Monte Carlo's `stable`).
    pub stable: bool,
    /// Why the run failed, if it did.
    pub failure: Option<String>,
}

/// A candidate's robust score.
#[derive(Debug, Clone, PartialEq)]
pub struct RobustScore {
    /// The risk over the draws run.
    pub cost: f64,
    /// The draws run, in index order (all N unless abandoned).
    pub draws: Vec<DrawScore>,
    /// Abandoned after a batch: it could not beat the incumbent.
    pub abandoned: bool,
}

impl RobustScore {
    /// The fraction of the draws run that are stable.
    pub fn stable_fraction(&self) -> f64 {
        self.draws.iter().filter(|d| d.stable).count() as f64 / self.draws.len().max(1) as f64
    }

    /// The draws run that failed.
    pub fn failures(&self) -> usize {
        self.draws.iter().filter(|d| d.failure.is_some()).count()
    }
}

/// Runs batches of a candidate's draws somewhere else: the Python package's executor
/// (`idapbc.tune(…, executor=…)`). It returns, in index order, what [`RobustEval::run_draws`]
/// returns for the same case and range. A draw is a function of the seed, its index and the
/// case alone, so the search is the same wherever its draws run.
pub trait DrawRunner: Send + Sync {
    /// The scores of `case`'s draws `draws`.
    fn run(&self, case: &Case, draws: Range<usize>) -> Result<Vec<DrawScore>>;
}

/// The drawn plants and the settings of every candidate's runs.
#[derive(Debug, Clone)]
pub struct RobustEval {
    /// The scenario on the Monte Carlo's grid ([`montecarlo::default_output_dt`]), with the
    /// step budget of each run.
    pub base: Prepared,
    pub spec: RobustSpec,
    pub seed: u64,
    plants: Vec<Drawn>,
}

impl RobustEval {
    /// Draws the plants of `seed`; each run may take `max_steps` integrator steps (default:
    /// [`tune::default_max_steps`] on the Monte Carlo's grid); a run that needs more fails.
    pub fn new(v: &Prepared, spec: &RobustSpec, seed: u64, max_steps: Option<u64>) -> Result<Self> {
        spec.risk.validate()?;
        if spec.draws == 0 {
            return Err(Error::Draws("draws must be at least 1".into()));
        }
        let draws = DrawSpec {
            spread: spec.spread,
            seed,
            keep: spec.keep.clone(),
        };
        let mut base = v.clone();
        base.config.output_dt = montecarlo::default_output_dt(v);
        base.config.validate()?;
        let cap = max_steps.unwrap_or_else(|| tune::default_max_steps(&base));
        if cap == 0 {
            return Err(Error::Search("max_steps must be > 0".into()));
        }
        base.config.integrator.max_steps = base.config.integrator.max_steps.min(cap);
        let nominal = draws.nominal(&base)?;
        let plants = (0..spec.draws)
            .map(|i| draws.plant(&base, &nominal, i))
            .collect();
        Ok(Self {
            base,
            spec: spec.clone(),
            seed,
            plants,
        })
    }

    /// The drawn plants.
    pub fn plants(&self) -> &[Drawn] {
        &self.plants
    }

    fn run_draw(
        &self,
        obj: &Objective,
        targets: &Targets,
        params: &ControllerParams,
        d: &Drawn,
    ) -> Result<DrawScore> {
        let base = &self.base;
        let run = match &d.plant {
            Ok(p) => {
                let mut cfg = base.config.clone();
                cfg.plant = p.clone();
                run_case(base.system, &cfg, params, base.scenario.controller.config())
            }
            Err(e) => Err(Error::Plant(e.clone())),
        };
        let s = tune::score_run(obj, base, targets, &run)?;
        let stable = match &run {
            Ok(traj) => montecarlo::settled(base, traj)? == [true, true],
            Err(_) => false,
        };
        Ok(DrawScore {
            index: d.index,
            cost: s.cost,
            stable,
            failure: s.failure,
        })
    }

    /// The scores of `case`'s draws `draws` (in parallel on this machine's threads): what a
    /// [`DrawRunner`] computes elsewhere.
    pub fn run_draws(
        &self,
        obj: &Objective,
        case: &Case,
        draws: Range<usize>,
    ) -> Result<Vec<DrawScore>> {
        let batch = self.plants.get(draws.clone()).ok_or_else(|| {
            Error::Draws(format!(
                "draws {}..{} are not among the {} drawn plants",
                draws.start,
                draws.end,
                self.plants.len()
            ))
        })?;
        let params = self.base.params(case)?;
        let targets = Targets::of(&self.base, case)?;
        self.run_batch(obj, &targets, &params, batch)
    }

    fn run_batch(
        &self,
        obj: &Objective,
        targets: &Targets,
        params: &ControllerParams,
        batch: &[Drawn],
    ) -> Result<Vec<DrawScore>> {
        batch
            .par_iter()
            .map(|d| self.run_draw(obj, targets, params, d))
            .collect()
    }

    /// The robust score of `case`, abandoned after a batch once its lower bound is above
    /// `incumbent` (`f64::INFINITY`: every draw runs).
    pub fn score(&self, obj: &Objective, case: &Case, incumbent: f64) -> Result<RobustScore> {
        self.score_with(obj, case, incumbent, None)
    }

    /// [`RobustEval::score`] with each batch run by `runner` (on this machine without one).
    pub fn score_with(
        &self,
        obj: &Objective,
        case: &Case,
        incumbent: f64,
        runner: Option<&dyn DrawRunner>,
    ) -> Result<RobustScore> {
        let params = self.base.params(case)?;
        let targets = Targets::of(&self.base, case)?;
        let n = self.plants.len();
        let mut draws: Vec<DrawScore> = Vec::with_capacity(n);
        for (k, batch) in self.plants.chunks(BATCH).enumerate() {
            let done = match runner {
                Some(r) => {
                    let range = k * BATCH..k * BATCH + batch.len();
                    let got = r.run(case, range.clone())?;
                    let indices: Vec<usize> = got.iter().map(|d| d.index).collect();
                    if !indices.iter().copied().eq(range.clone()) {
                        return Err(Error::Draws(format!(
                            "the draw runner returned draws {indices:?} for draws {}..{}",
                            range.start, range.end
                        )));
                    }
                    got
                }
                None => self.run_batch(obj, &targets, &params, batch)?,
            };
            draws.extend(done);
            let costs: Vec<f64> = draws.iter().map(|d| d.cost).collect();
            if draws.len() < n && self.spec.risk.lower_bound(&costs, n) > incumbent {
                return Ok(RobustScore {
                    cost: self.spec.risk.of(&costs),
                    draws,
                    abandoned: true,
                });
            }
        }
        let costs: Vec<f64> = draws.iter().map(|d| d.cost).collect();
        Ok(RobustScore {
            cost: self.spec.risk.of(&costs),
            draws,
            abandoned: false,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn risk_measures_and_their_lower_bounds() {
        let c = [1.0, 4.0, 2.0, 3.0];
        assert_eq!(Risk::Mean.of(&c), 2.5);
        assert_eq!(Risk::Worst.of(&c), 4.0);
        assert_eq!(Risk::Cvar(0.0).of(&c), 2.5);
        // The worst half: (4 + 3)/2; the worst 30 %: (4 + 0.2·3)/1.2.
        assert_eq!(Risk::Cvar(0.5).of(&c), 3.5);
        assert!((Risk::Cvar(0.7).of(&c) - (4.0 + 0.2 * 3.0) / 1.2).abs() < 1e-15);
        assert_eq!(Risk::Cvar(0.9).of(&c), 4.0);
        for r in [Risk::Mean, Risk::Worst, Risk::Cvar(0.5), Risk::Cvar(0.7)] {
            // A bound from some costs is below the risk of all of them, and the risk of those
            // costs alone is above the bound (an abandoned candidate stays above it).
            for k in 1..=c.len() {
                let lb = r.lower_bound(&c[..k], c.len());
                assert!(lb <= r.of(&c) + 1e-15, "{r:?} {k}");
                assert!(r.of(&c[..k]) >= lb - 1e-15, "{r:?} {k}");
            }
        }
        assert_eq!(Risk::parse("cvar:0.9").unwrap(), Risk::Cvar(0.9));
        assert_eq!(Risk::parse("worst").unwrap(), Risk::Worst);
        assert!(format!("{:#}", Risk::parse("cvar:1").unwrap_err()).contains("[0, 1)"));
        assert!(format!("{:#}", Risk::parse("median").unwrap_err()).contains("expected mean"));
    }
}
