//! What a run costs, written once for the tuner ([`crate::tune`]) and the Monte Carlo
//! ([`crate::montecarlo`]): the penalties that dominate any feasible score, the score of a
//! failed run, and what a response is scored against (q* and the predicted final values).

use crate::error::{Error, Result};
use crate::run::Prepared;
use crate::scenario::Case;
use crate::sim::SimError;
use crate::{metrics, summary};

/// The score of a failed run (out of the domain, non-finite, integrator failure), plus the
/// fraction of the run it did not complete: above any run that completes.
pub const FAIL_COST: f64 = 100.0;
/// Added per unsettled configuration coordinate (as a fraction of the coordinates), so an
/// unsettled response scores above every settled one whose criterion is below 1.
pub const SETTLE_PENALTY: f64 = 10.0;
/// Added when max |v| exceeds the voltage limit, plus the relative excess.
pub const VOLTAGE_PENALTY: f64 = 10.0;

/// The fraction of T a failed run completed: the time its simulation error names, 0 when it
/// names none (a plant that cannot be built, a refused law).
pub fn completed_fraction(e: &Error, duration: f64) -> f64 {
    e.sim()
        .and_then(SimError::time)
        .map(|t| t / duration)
        .unwrap_or(0.0)
}

/// The cost of a run that failed after the fraction `done` of T.
pub fn failed(done: f64) -> f64 {
    FAIL_COST + (1.0 - done).clamp(0.0, 1.0)
}

/// The penalty of `n` of the two configuration coordinates not settling.
pub fn unsettled(n: usize) -> f64 {
    SETTLE_PENALTY * n as f64 / 2.0
}

/// Settling into the band around `target` (as the metrics: `band` of the largest deviation
/// from it); `None` if outside at the end, or only inside within the last `window`.
pub fn settling_to(t: &[f64], y: &[f64], target: f64, band: f64, window: f64) -> Option<f64> {
    let end = *t.last()?;
    metrics::settling_time(t, y, target, band)
        .ok()
        .filter(|&ts| ts <= end - window)
}

/// Where each configuration coordinate should end: the predicted equilibrium under the
/// scenario's constant disturbance (a shifted one for plain IDA-PBC, q* for iIDA-PBC), q*
/// without one (or with a sine).
pub fn final_values(v: &Prepared, case: &Case) -> Result<[f64; 2]> {
    match summary::constant_d(v) {
        Some(d) => {
            let p = summary::predictions_of(v, case, d)?;
            Ok([p.q.0[0].1, p.q.0[1].1])
        }
        None => summary::q_star(v, case),
    }
}

/// What a case's response is scored against: q* (the criterion's zero) and the predicted final
/// values (settling, overshoot). Both are the nominal design's, so they depend on the case and
/// the controller's model only, never on the simulated plant.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Targets {
    pub q_star: [f64; 2],
    pub finals: [f64; 2],
}

impl Targets {
    pub fn of(v: &Prepared, case: &Case) -> Result<Self> {
        Ok(Self {
            q_star: summary::q_star(v, case)?,
            finals: final_values(v, case)?,
        })
    }
}
