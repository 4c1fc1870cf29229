//! The outputs of `idapbc tune`: `tune.md` (the objective, the search, the before/after table,
//! and for a robust tune the fresh Monte Carlo's table), the notes of `tuned.toml`, and
//! `tune.svg` and `history.svg`.

use std::fmt::Write as _;
use std::path::Path;

use idapbc_experiment::cost::FAIL_COST;
use idapbc_experiment::montecarlo::{McResult, McRun};
use idapbc_experiment::robust::BATCH;
use idapbc_experiment::summary::{fmt, fmt_metric};
use idapbc_experiment::tune::{Progress, TuneResult, TuneSpec};
use idapbc_experiment::{Case, Prepared};

use crate::figures::{self, FigureError, Line};
use crate::text::symbol;

/// One row of the before/after table (scored by `idapbc_experiment::tune::session`).
pub use idapbc_experiment::tune::session::Row;

/// `k = 1.000, P = 5.000`.
pub fn pairs_text(values: &[(String, f64)]) -> String {
    values
        .iter()
        .map(|(n, v)| format!("{n} = {}", fmt(*v)))
        .collect::<Vec<_>>()
        .join(", ")
}

fn gains_text(case: &Case, names: &[String]) -> String {
    names
        .iter()
        .map(|n| {
            format!(
                "{n} = {}",
                case.gains.get(n).map(|v| fmt(*v)).unwrap_or_default()
            )
        })
        .collect::<Vec<_>>()
        .join(", ")
}

/// The before/after table: one line per row, the objective, settling, overshoot, NMAE/NRMSE.
pub fn table(rows: &[Row], v: &Prepared, tuned: &[String]) -> String {
    let q = &v.system.state[..2];
    let unit = |n: &str| v.system.unit(n).to_string();
    let mut head = vec![
        "run".to_string(),
        "gains".into(),
        "objective J".into(),
        "criterion".into(),
    ];
    for n in q {
        head.push(format!("t_s {} [s]", symbol(n)));
    }
    for n in q {
        head.push(format!("overshoot {} [{}]", symbol(n), unit(n)));
    }
    head.push("max abs v [V]".into());
    for n in q {
        head.push(format!("NMAE {}", symbol(n)));
        head.push(format!("NRMSE {}", symbol(n)));
    }
    let mut o = String::new();
    let _ = writeln!(o, "| {} |", head.join(" | "));
    let _ = writeln!(o, "|{}", "---|".repeat(head.len()));
    for r in rows {
        let mut cells = vec![
            r.name.clone(),
            gains_text(&r.case, tuned),
            fmt(r.score.cost),
            fmt(r.score.criterion),
        ];
        match &r.summary {
            Some(s) => {
                for ts in &r.score.settling {
                    cells.push(ts.map(fmt).unwrap_or_else(|| "not settled".into()));
                }
                for os in &r.score.overshoot {
                    cells.push(fmt(*os));
                }
                cells.push(fmt(s.max_abs_v));
                for n in q {
                    let m = s.metrics.iter().find(|m| m.signal == *n);
                    cells.push(m.map(|m| fmt_metric(&m.nmae)).unwrap_or_default());
                    cells.push(m.map(|m| fmt_metric(&m.nrmse)).unwrap_or_default());
                }
            }
            None => {
                let why = r.score.failure.clone().unwrap_or_default();
                cells.push(format!("failed: {why}"));
                cells.resize(head.len(), "—".into());
            }
        }
        let _ = writeln!(o, "| {} |", cells.join(" | "));
    }
    o
}

/// What a robust tune adds to the outputs: the nominal search of the same arguments and the
/// fresh Monte Carlo of the winners.
pub struct RobustReport {
    pub nominal: TuneResult,
    pub nominal_seconds: f64,
    /// The nominal search's command.
    pub nominal_command: String,
    /// One Monte Carlo per row checked (the first three rows), in row order.
    pub checks: Vec<McResult>,
    pub check_runs: usize,
    pub check_seed: u64,
    pub check_seconds: f64,
}

/// The `q`-quantile of sorted values, nearest rank.
fn quantile(sorted: &[f64], q: f64) -> f64 {
    if sorted.is_empty() {
        return f64::NAN;
    }
    let k = ((q * sorted.len() as f64).ceil() as usize).clamp(1, sorted.len());
    sorted[k - 1]
}

/// The fresh Monte Carlo's table: one line per checked row.
pub fn check_table(rows: &[Row], checks: &[McResult]) -> String {
    let mut o = String::from(
        "| run | stable | catchable | stable / catchable | stable, not catchable | median J | 95th percentile J |\n|---|---|---|---|---|---|---|\n",
    );
    for (r, mc) in rows.iter().zip(checks) {
        let stable = mc.fraction(McRun::stable);
        let catchable = mc.fraction(|r| r.catchable() == Some(true));
        let violations = mc
            .runs
            .iter()
            .filter(|r| r.stable() && r.catchable() == Some(false))
            .count();
        let mut j: Vec<f64> = mc.runs.iter().filter_map(|r| r.cost).collect();
        j.sort_by(f64::total_cmp);
        let _ = writeln!(
            o,
            "| {} | {} | {} | {} | {} | {} | {} |",
            r.name,
            fmt(stable),
            fmt(catchable),
            if catchable > 0.0 {
                fmt(stable / catchable)
            } else {
                "—".into()
            },
            violations,
            fmt(quantile(&j, 0.5)),
            fmt(quantile(&j, 0.95)),
        );
    }
    o
}

/// The objective at the start and at the best gains: robust scores for a robust search.
pub fn costs(res: &TuneResult) -> (f64, f64) {
    match &res.robust {
        Some(r) => (r.start.cost, r.best.cost),
        None => (res.start_score.cost, res.best_score.cost),
    }
}

/// The best score so far, for a progress bar.
pub fn progress_text(p: &Progress) -> String {
    match p.stable {
        Some(s) => format!("{} (stable on {} of the draws)", fmt(p.best), fmt(s)),
        None => fmt(p.best),
    }
}

/// A finished tune and what it was run with, for its outputs.
pub struct TuneReport<'a> {
    pub v: &'a Prepared,
    pub spec: &'a TuneSpec,
    pub res: &'a TuneResult,
    pub rows: &'a [Row],
    /// The command that reproduces the search.
    pub command: String,
    /// Wall time of the search.
    pub seconds: f64,
    pub robust: Option<&'a RobustReport>,
}

impl TuneReport<'_> {
    fn tuned(&self) -> Vec<String> {
        self.res.dims.iter().map(|d| d.name.clone()).collect()
    }

    /// What the cases of `tuned.toml` are.
    pub fn layout(&self) -> &'static str {
        if self.robust.is_some() {
            "Case 1 is the robust winner, case 2 the nominal winner, case 3 the baseline"
        } else {
            "Case 1 is tuned, case 2 the baseline"
        }
    }

    /// The notes of `tuned.toml`.
    pub fn notes(&self) -> String {
        let (v, spec, res, rows) = (self.v, self.spec, self.res, self.rows);
        let command = &self.command;
        let objective = spec.objective.describe(v);
        let layout = self.layout();
        let (first, last) = costs(res);
        match (&spec.robust, self.robust) {
            (Some(r), Some(rr)) => {
                let robust_note = format!(
                    " Robust: every physical parameter within ±{} % of nominal{}, {} draws of seed {}, risk {}; case 2 is the winner of the nominal search `{}`",
                    fmt(100.0 * r.spread),
                    if r.keep.is_empty() { String::new() } else { format!(" (kept: {})", r.keep.join(", ")) },
                    r.draws,
                    spec.seed,
                    r.risk.name(),
                    rr.nominal_command,
                );
                format!(
                    "{layout}: gains tuned by `{command}` ({} evaluations, robust objective {} → {}).{robust_note} Baseline: case {} of {}{}. Objective: {objective}",
                    res.evals,
                    fmt(first),
                    fmt(last),
                    spec.case,
                    v.scenario.name,
                    if rows.len() > 3 { "; then the compared cases" } else { "" },
                )
            }
            _ => format!(
                "Case 1: gains tuned by `{command}` ({} evaluations, objective {} → {}). Case 2: the baseline (case {} of {}){}. Objective: {objective}",
                res.evals,
                fmt(first),
                fmt(last),
                spec.case,
                v.scenario.name,
                if rows.len() > 2 { "; then the compared cases" } else { "" },
            ),
        }
    }

    /// `tuned.toml`'s first line.
    pub fn toml_header(&self) -> String {
        format!("# Written by `{}`. {}.", self.command, self.layout())
    }

    /// Writes `tune.svg` (the rows' responses) and `history.svg` into `out`.
    pub fn figures(&self, out: &Path) -> Result<(), FigureError> {
        let (v, rows, res) = (self.v, self.rows, self.res);
        let tuned = self.tuned();
        let mut lines = Vec::new();
        for (i, r) in rows.iter().enumerate() {
            if let Some(t) = &r.trajectory {
                lines.push(Line {
                    label: format!("{}: {}", r.name, gains_text(&r.case, &tuned)),
                    traj: t,
                    color: i,
                    dashed: i > 0,
                });
            }
        }
        figures::scenario_figure(
            &out.join("tune.svg"),
            &format!("{}: tuned against baseline", v.name),
            &figures::panels(v.system),
            &lines,
        )?;
        let hist: Vec<(f64, f64)> = res
            .history
            .iter()
            .map(|h| (h.evals as f64, h.best))
            .collect();
        figures::history_figure(
            &out.join("history.svg"),
            &format!(
                "{}: best {}objective against evaluations (seed {})",
                v.name,
                if self.robust.is_some() { "robust " } else { "" },
                self.spec.seed
            ),
            &hist,
        )
    }

    /// `tune.md`; `toml_path` is the tuned scenario's file.
    pub fn markdown(&self, toml_path: &Path) -> String {
        let (v, spec, res, rows) = (self.v, self.spec, self.res, self.rows);
        let tuned = self.tuned();
        let command = &self.command;
        let objective = spec.objective.describe(v);
        let mut md = String::new();
        let _ = writeln!(md, "# Tuning {} case {}\n", v.name, spec.case);
        let _ = writeln!(md, "Command: `{command}`\n");
        let _ = writeln!(md, "**Objective.** {objective}\n");
        let _ = writeln!(
            md,
            "The paper's NMAE and NRMSE are reported, not optimised: they divide by the response's own range, so a worse response can score better.\n"
        );
        if let (Some(r), Some(rr), Some(ro)) = (&spec.robust, self.robust, &res.robust) {
            let _ = writeln!(
                md,
                "**Robust objective.** {}, J on each of {} plants drawn around the nominal (every physical parameter nominal·(1 + {}·u), u uniform in [−1, 1]{}; the draws of `idapbc montecarlo --seed {}`, common to every candidate), the controller keeping the nominal model. Each draw runs on a {} s output grid with at most {} integrator steps; a run that needs more fails, and a failed draw scores {FAIL_COST} + the fraction of T it did not complete. The draws run {BATCH} at a time in index order; after each batch a candidate whose risk can no longer fall below the best score of the previous generations (every draw not yet run counted at 0) is abandoned, scored by the risk over the draws it ran: {} of {} candidates, {} simulations in all.\n",
                r.risk.describe(),
                r.draws,
                r.spread,
                if r.keep.is_empty() { String::new() } else { format!(", kept nominal: {}", r.keep.join(", ")) },
                spec.seed,
                ro.output_dt,
                ro.max_steps,
                ro.abandoned,
                res.evals,
                ro.sims,
            );
            let _ = writeln!(
                md,
                "The nominal winner is the winner of `{}` ({} evaluations, {:.1} s).\n",
                rr.nominal_command, rr.nominal.evals, rr.nominal_seconds
            );
        }
        let _ = writeln!(md, "**Search.** CMA-ES (the `cmaes` crate) on");
        for d in &res.dims {
            let _ = writeln!(
                md,
                "- `{}` from {} in [{}, {}] ({} scale)",
                d.name,
                fmt(d.start),
                fmt(d.lo),
                fmt(d.hi),
                if d.log { "log" } else { "linear" }
            );
        }
        for (f, l) in &spec.ties {
            let _ = writeln!(md, "- `{f}` kept equal to `{l}`");
        }
        let _ = writeln!(
            md,
            "\n{} evaluations of a budget of {}, {} CMA-ES run(s) (restarts from uniform points with a doubled population), seed {}, {:.1} s wall.\n",
            res.evals, spec.budget, res.runs, spec.seed, self.seconds
        );
        let _ = writeln!(md, "**Tuned gains:** {}\n", pairs_text(&res.best));
        if self.robust.is_some() {
            let _ = writeln!(md, "**On the nominal plant:**\n");
        }
        let _ = writeln!(md, "{}", table(rows, v, &tuned));
        let _ = writeln!(md, "t_s: settling time into the band of {} of the largest deviation from the predicted final value (q*, or the shifted equilibrium of plain IDA-PBC under a constant disturbance), counted over the whole run; overshoot: the swing past that final value, away from the start.\n", v.scenario.metrics.settling_band);
        if let (Some(r), Some(rr)) = (&spec.robust, self.robust) {
            let (a, b) = (&rows[0].score, &rows[1].score);
            let _ = writeln!(
                md,
                "Nominal performance lost against the nominal winner: J {} against {} ({:+.1} %), criterion {} against {}.\n",
                fmt(a.cost),
                fmt(b.cost),
                100.0 * (a.cost - b.cost) / b.cost,
                fmt(a.criterion),
                fmt(b.criterion)
            );
            let catch = rr.checks.first().and_then(|m| m.catch.as_ref());
            let _ = writeln!(
                md,
                "**On a fresh Monte Carlo:** {} plants, every physical parameter within ±{} % of nominal, seed {} (the search used seed {}), the controller nominal; {:.1} s wall.\n",
                rr.check_runs,
                fmt(100.0 * r.spread),
                rr.check_seed,
                spec.seed,
                rr.check_seconds
            );
            let _ = writeln!(md, "{}", check_table(rows, &rr.checks));
            let _ = writeln!(
                md,
                "Stable: in the domain for the whole run and each coordinate settled (as `idapbc montecarlo`). {}; it depends on the plant only, the same for every row, and bounds what any controller can do (docs/tuning.md). \"stable, not catchable\" counts runs that beat that bound (0 if it holds). J: the objective above on each plant, nearest-rank percentiles.\n",
                catch.map(|c| c.describe()).unwrap_or_default()
            );
        }
        let _ = writeln!(md, "![responses](tune.svg)\n\n![history](history.svg)\n");
        let _ = writeln!(md, "Replay: `idapbc simulate {}`", toml_path.display());
        md
    }

    /// What the command prints; `md_path` is `tune.md`'s.
    pub fn text(&self, md_path: &Path) -> String {
        let (v, spec, res, rows) = (self.v, self.spec, self.res, self.rows);
        let mut text = String::new();
        let (first, last) = costs(res);
        let what = if spec.robust.is_some() {
            "robust evaluations"
        } else {
            "evaluations"
        };
        let _ = writeln!(
            text,
            "idapbc tune: {} case {}: {} {what} in {:.1} s; objective {} → {}",
            v.name,
            spec.case,
            res.evals,
            self.seconds,
            fmt(first),
            fmt(last)
        );
        let _ = writeln!(text, "tuned: {}", pairs_text(&res.best));
        if let Some(rr) = self.robust {
            let _ = writeln!(
                text,
                "nominal search: {} evaluations in {:.1} s; its winner: {}",
                rr.nominal.evals,
                rr.nominal_seconds,
                pairs_text(&rr.nominal.best)
            );
        }
        text.push_str(&table(rows, v, &self.tuned()));
        if let Some(rr) = self.robust {
            let _ = writeln!(
                text,
                "fresh Monte Carlo ({} plants, seed {}, {:.1} s):",
                rr.check_runs, rr.check_seed, rr.check_seconds
            );
            text.push_str(&check_table(rows, &rr.checks));
        }
        let _ = writeln!(
            text,
            "wrote {}, tuned.toml, tune.svg, history.svg",
            md_path.display()
        );
        text
    }
}
