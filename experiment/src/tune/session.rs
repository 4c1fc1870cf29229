//! What `idapbc tune` runs, as one call: the search; for a robust one also the nominal search
//! of the same settings; the tuned case, the baseline and the compared cases scored on the
//! scenario's plant; and a robust search's fresh Monte Carlo check of the robust winner, the
//! nominal winner and the baseline. The command parses its arguments into a [`TuneSpec`],
//! calls [`session`], and formats what it returns (`idapbc_report::tune`).

use std::time::Instant;

use rayon::prelude::*;

use super::objective::{scored_run, Score};
use super::search::{fresh_check, tune, Progress, TuneResult, TuneSpec};
use super::space::with_gains;
use crate::error::{Error, Result};
use crate::montecarlo::McResult;
use crate::run::Prepared;
use crate::scenario::Case;
use crate::summary::{fmt, CaseSummary};

/// One scored case of the report's table.
#[derive(Debug, Clone)]
pub struct Row {
    /// `tuned`, `baseline`, `robust`, `nominal winner`, `case N`.
    pub name: String,
    pub case: Case,
    pub score: Score,
    pub summary: Option<CaseSummary>,
    /// The run the score is of (`None` if it failed), for `tune.svg`.
    pub trajectory: Option<crate::Trajectory>,
}

/// The stages of a session, for a progress display.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Stage {
    /// The search of the spec (robust when the spec is).
    Search,
    /// A robust session's nominal search of the same settings.
    Nominal,
    /// A robust session's fresh Monte Carlo check (its runs, all three cases).
    Check,
}

/// What a session reports as it goes (called from rayon's threads).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Event {
    /// A stage starts, with the number of steps it has at most.
    Start(Stage, usize),
    /// A candidate of a search was scored.
    Eval(Stage, Progress),
    /// A run of the fresh check finished.
    CheckRun,
    /// A stage ended.
    Done(Stage),
}

/// A robust session's nominal search and fresh check.
#[derive(Debug, Clone)]
pub struct RobustCheck {
    /// The nominal search of the same settings, and its wall time.
    pub nominal: TuneResult,
    pub nominal_seconds: f64,
    /// One Monte Carlo per checked row (the first three: robust, nominal winner, baseline).
    pub checks: Vec<McResult>,
    pub check_runs: usize,
    pub check_seed: u64,
    pub check_seconds: f64,
}

/// What [`session`] returns.
#[derive(Debug, Clone)]
pub struct Session {
    /// The search's result and its wall time.
    pub res: TuneResult,
    pub seconds: f64,
    /// The table's rows, in order: the winner(s), the baseline, the compared cases.
    pub rows: Vec<Row>,
    /// A robust session's nominal search and fresh check.
    pub robust: Option<RobustCheck>,
}

/// The case with the tuned gains, labelled `what: k=…, P=…`.
fn tuned_case(base: &Case, spec: &TuneSpec, res: &TuneResult, what: &str) -> Case {
    with_gains(
        base,
        &res.best,
        &spec.ties,
        format!(
            "{what}: {}",
            res.best
                .iter()
                .map(|(n, v)| format!("{n}={}", fmt(*v)))
                .collect::<Vec<_>>()
                .join(", ")
        ),
    )
}

/// Runs `idapbc tune`'s work: the search of `spec`, then (robust) the nominal search of the
/// same settings, the table's cases scored (`compare`: more case numbers), and (robust) the
/// fresh check of `check_runs` runs of `check_seed` on each of the first three rows.
pub fn session(
    v: &Prepared,
    spec: &TuneSpec,
    compare: &[u32],
    check_runs: usize,
    check_seed: u64,
    on: &(dyn Fn(Event) + Sync),
) -> Result<Session> {
    for n in compare {
        v.case(*n)?;
    }
    if spec.robust.is_some() && check_runs == 0 {
        return Err(Error::Search("the fresh check needs at least 1 run".into()));
    }
    on(Event::Start(Stage::Search, spec.budget));
    let t0 = Instant::now();
    let res = tune(v, spec, &|p| on(Event::Eval(Stage::Search, *p)))?;
    let seconds = t0.elapsed().as_secs_f64();
    on(Event::Done(Stage::Search));
    let base = v.case(spec.case)?.clone();
    let start: Vec<(String, f64)> = res.dims.iter().map(|d| (d.name.clone(), d.start)).collect();
    let start_case = with_gains(
        &base,
        &start,
        &spec.ties,
        format!("baseline: case {} ({})", base.number, base.label),
    );
    let nominal = match &spec.robust {
        Some(_) => {
            let mut plain = spec.clone();
            plain.robust = None;
            on(Event::Start(Stage::Nominal, plain.budget));
            let t1 = Instant::now();
            let r = tune(v, &plain, &|p| on(Event::Eval(Stage::Nominal, *p)))?;
            on(Event::Done(Stage::Nominal));
            Some((r, t1.elapsed().as_secs_f64()))
        }
        None => None,
    };
    let mut jobs = match &nominal {
        Some((nr, _)) => vec![
            (
                "robust".to_string(),
                tuned_case(&base, spec, &res, "robust-tuned"),
            ),
            (
                "nominal winner".to_string(),
                tuned_case(&base, spec, nr, "nominal-tuned"),
            ),
            ("baseline".to_string(), start_case),
        ],
        None => vec![
            ("tuned".to_string(), tuned_case(&base, spec, &res, "tuned")),
            ("baseline".to_string(), start_case),
        ],
    };
    for n in compare {
        jobs.push((format!("case {n}"), v.case(*n)?.clone()));
    }
    let rows: Vec<Row> = jobs
        .into_par_iter()
        .map(|(name, case)| {
            let (score, summary, trajectory) = scored_run(&spec.objective, v, &case)?;
            Ok(Row {
                name,
                case,
                score,
                summary,
                trajectory,
            })
        })
        .collect::<Result<_>>()?;
    let robust = match nominal {
        Some((nominal, nominal_seconds)) => {
            on(Event::Start(Stage::Check, 3 * check_runs));
            let t2 = Instant::now();
            let cases: Vec<Case> = rows[..3].iter().map(|r| r.case.clone()).collect();
            let checks = fresh_check(v, &cases, spec, check_runs, check_seed, &|| {
                on(Event::CheckRun)
            })?;
            on(Event::Done(Stage::Check));
            Some(RobustCheck {
                nominal,
                nominal_seconds,
                checks,
                check_runs,
                check_seed,
                check_seconds: t2.elapsed().as_secs_f64(),
            })
        }
        None => None,
    };
    Ok(Session {
        res,
        seconds,
        rows,
        robust,
    })
}
