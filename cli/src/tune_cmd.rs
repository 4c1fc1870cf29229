//! `idapbc tune`: a CMA-ES search over some gains of a scenario's case
//! (`idapbc_experiment::tune`), and its outputs: `tuned.toml` (case 1 tuned, case 2 the
//! baseline, then the cases compared against), `tune.svg` (the responses), `history.svg`
//! (best cost against evaluations) and `tune.md` (the objective, the search, the table).
//! With `--robust`, each candidate is scored on drawn plants (`idapbc_experiment::robust`);
//! the command also runs the nominal search of the same arguments, and checks the robust
//! winner, the nominal winner and the baseline on a fresh Monte Carlo.

use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::{anyhow, bail, Context, Result};
use indicatif::{ProgressBar, ProgressStyle};
use rayon::prelude::*;

use idapbc_experiment::cost::FAIL_COST;
use idapbc_experiment::montecarlo::{self, McResult, McRun, McSpec};
use idapbc_experiment::robust::{Risk, RobustSpec, BATCH};
use idapbc_experiment::scenario::ActuatorSpec;
use idapbc_experiment::summary::{fmt, fmt_num};
use idapbc_experiment::tune::{self, Criterion, Objective, Progress, Score, TuneResult, TuneSpec};
use idapbc_experiment::{load_scenario, run_variant_case, Case, CaseSummary, Prepared, Scenario};

use crate::figures::{self, Line};
use crate::output::{print_out, symbol};

/// `idapbc tune`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// A shipped scenario's name (`cs1`, …) or a TOML file path.
    pub scenario: String,
    /// The case to tune: its other gains are kept, its tuned gains start the search.
    #[arg(long, default_value_t = 1)]
    pub case: u32,
    /// The gains to tune, e.g. `k,P,K_v`. Default: for plain IDA-PBC the non-integral gains
    /// the voltage depends on, for iIDA-PBC the integral gains.
    #[arg(long, value_delimiter = ',')]
    pub gains: Vec<String>,
    /// Start values replacing the case's, e.g. `k=1,P=1`.
    #[arg(long, value_delimiter = ',')]
    pub start: Vec<String>,
    /// Search intervals, e.g. `k=0.1:100` (default start/100 to start·100).
    #[arg(long, value_delimiter = ',')]
    pub bounds: Vec<String>,
    /// Keep a gain equal to a tuned one, e.g. `K_v_hat=K_v`.
    #[arg(long, value_delimiter = ',')]
    pub tie: Vec<String>,
    /// The number of simulations, at most.
    #[arg(long, default_value_t = 2000)]
    pub budget: usize,
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// CMA-ES population of the first run (doubled at each restart).
    #[arg(long)]
    pub population: Option<usize>,
    /// The criteria, each with an optional weight: `itae` (default), `iae`, `ise`,
    /// `amplitude` (over the scenario's oscillation window), e.g. `amplitude,itae=0.5`.
    #[arg(long, value_delimiter = ',', default_value = "itae")]
    pub criterion: Vec<String>,
    /// Integrator steps per evaluation, at most (default: 10 per output row and sample).
    #[arg(long)]
    pub max_steps: Option<u64>,
    /// Weights of the configuration coordinates, e.g. `x=1,theta=2` (default 1 each).
    #[arg(long, value_delimiter = ',')]
    pub weights: Vec<String>,
    /// Penalise max |v| above this (V). Default: the actuator's saturation, if it has one.
    #[arg(long, conflicts_with = "no_v_limit")]
    pub v_limit: Option<f64>,
    /// No voltage penalty (the actuator still saturates in the simulation).
    #[arg(long)]
    pub no_v_limit: bool,
    /// Add a weight times a coordinate's overshoot fraction, e.g. `x=0.05`.
    #[arg(long, value_delimiter = ',')]
    pub overshoot: Vec<String>,
    /// Add this weight times the largest settling time over T.
    #[arg(long, default_value_t = 0.0)]
    pub settling: f64,
    /// Other cases of the scenario to score and show beside the baseline, e.g. `4`.
    #[arg(long, value_delimiter = ',')]
    pub compare: Vec<u32>,
    /// Replace the scenario's actuator by a preset of its system.
    #[arg(long)]
    pub actuator: Option<String>,
    /// Robust tuning: score each candidate on `--draws` plants, every physical parameter drawn
    /// within ±SPREAD of nominal (as `idapbc montecarlo --spread`), e.g. `0.2`.
    #[arg(long, value_name = "SPREAD")]
    pub robust: Option<f64>,
    /// The number of drawn plants of a robust score (fixed by the seed, common to every
    /// candidate).
    #[arg(long, default_value_t = 16, requires = "robust")]
    pub draws: usize,
    /// How a robust score aggregates the draws: `mean`, `worst` or `cvar:Q` (the mean of the
    /// worst fraction 1 − Q).
    #[arg(long, default_value = "mean", requires = "robust")]
    pub risk: String,
    /// Physical parameters kept nominal in the draws, e.g. `g`.
    #[arg(long, value_delimiter = ',', requires = "robust")]
    pub keep: Vec<String>,
    /// Plants of the fresh Monte Carlo the report checks the winners on.
    #[arg(long, default_value_t = 1000, requires = "robust")]
    pub check_runs: usize,
    /// Its seed (default: the search's seed + 1, which the search never used).
    #[arg(long, requires = "robust")]
    pub check_seed: Option<u64>,
    #[arg(long, default_value = "out/tune")]
    pub out: PathBuf,
    /// No progress bar.
    #[arg(long)]
    pub quiet: bool,
}

fn pairs(items: &[String], what: &str) -> Result<Vec<(String, String)>> {
    items
        .iter()
        .map(|s| {
            let (a, b) = s
                .split_once('=')
                .ok_or_else(|| anyhow!("{what} {s:?}: expected name=value"))?;
            if a.trim().is_empty() {
                bail!("{what} {s:?}: empty name");
            }
            Ok((a.trim().to_string(), b.trim().to_string()))
        })
        .collect()
}

fn number(s: &str, what: &str) -> Result<f64> {
    let v: f64 = s
        .parse()
        .map_err(|_| anyhow!("{what}: {s:?} is not a number"))?;
    if !v.is_finite() {
        bail!("{what}: {s} is not finite");
    }
    Ok(v)
}

/// The search and objective of the arguments.
pub fn spec(args: &Args, v: &Prepared) -> Result<TuneSpec> {
    let mut spec = TuneSpec::new(args.case);
    spec.gains = args.gains.iter().map(|g| g.trim().to_string()).collect();
    for (n, val) in pairs(&args.start, "--start")? {
        spec.start
            .insert(n.clone(), number(&val, &format!("--start {n}"))?);
    }
    for (n, val) in pairs(&args.bounds, "--bounds")? {
        let (lo, hi) = val
            .split_once(':')
            .ok_or_else(|| anyhow!("--bounds {n}={val}: expected lo:hi"))?;
        let what = format!("--bounds {n}");
        spec.bounds
            .insert(n, (number(lo, &what)?, number(hi, &what)?));
    }
    spec.ties = pairs(&args.tie, "--tie")?;
    spec.budget = args.budget;
    spec.seed = args.seed;
    spec.population = args.population;
    spec.max_steps = args.max_steps;
    let mut weights = BTreeMap::new();
    for (n, val) in pairs(&args.weights, "--weights")? {
        let w = number(&val, &format!("--weights {n}"))?;
        weights.insert(n, w);
    }
    let v_limit = if args.no_v_limit {
        None
    } else {
        args.v_limit
            .or(v.config.actuator.v_max.filter(|m| m.is_finite()))
    };
    let mut criteria = Vec::new();
    for c in &args.criterion {
        let (name, w) = match c.split_once('=') {
            Some((n, w)) => (n.trim(), number(w, &format!("--criterion {n}"))?),
            None => (c.trim(), 1.0),
        };
        let crit = Criterion::ALL
            .iter()
            .find(|(n, _)| *n == name)
            .map(|(_, c)| *c)
            .ok_or_else(|| {
                anyhow!(
                    "--criterion {name:?}: known criteria are {}",
                    Criterion::ALL.map(|(n, _)| n).join(", ")
                )
            })?;
        criteria.push((crit, w));
    }
    let mut overshoot = BTreeMap::new();
    for (n, val) in pairs(&args.overshoot, "--overshoot")? {
        let w = number(&val, &format!("--overshoot {n}"))?;
        overshoot.insert(n, w);
    }
    spec.objective = Objective {
        criteria,
        weights,
        v_limit,
        overshoot,
        settling: args.settling,
    };
    if let Some(spread) = args.robust {
        spec.robust = Some(RobustSpec {
            spread,
            draws: args.draws,
            risk: Risk::parse(&args.risk).context("--risk")?,
            keep: args.keep.iter().map(|k| k.trim().to_string()).collect(),
        });
    }
    Ok(spec)
}

/// The seed of the report's fresh Monte Carlo: never the search's.
fn check_seed(args: &Args) -> Result<u64> {
    let s = args.check_seed.unwrap_or(args.seed.wrapping_add(1));
    if s == args.seed {
        bail!(
            "--check-seed {s} is the search's seed: the check must use plants the search never saw"
        );
    }
    Ok(s)
}

/// One row of the before/after table.
struct Row {
    name: String,
    case: Case,
    score: Score,
    summary: Option<CaseSummary>,
}

/// `k = 1.000, P = 5.000`.
fn pairs_text(values: &[(String, f64)]) -> String {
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

fn table(rows: &[Row], v: &Prepared, tuned: &[String]) -> String {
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
                    cells.push(m.map(|m| fmt_num(&m.nmae)).unwrap_or_default());
                    cells.push(m.map(|m| fmt_num(&m.nrmse)).unwrap_or_default());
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

/// The tuned scenario: case 1 the tuned gains, case 2 the baseline, then the compared cases.
fn tuned_scenario(v: &Prepared, actuator: Option<&str>, rows: &[Row], notes: String) -> Scenario {
    let mut sc = v.scenario.clone();
    sc.name = format!("{}-tuned", v.scenario.name);
    sc.description = format!("{}, tuned by idapbc tune", v.scenario.description);
    sc.notes = notes;
    if let Some(a) = actuator {
        sc.actuator = ActuatorSpec {
            preset: Some(a.to_string()),
            v_max: None,
            v_dz: None,
        };
    }
    sc.reproduce.actuators.clear();
    sc.cases = rows
        .iter()
        .enumerate()
        .map(|(i, r)| {
            let mut c = r.case.clone();
            c.number = i as u32 + 1;
            c.compare_to = None;
            c
        })
        .collect();
    sc
}

/// The command that reproduces the search (`robust`: with its robust arguments).
fn command(args: &Args, spec: &TuneSpec, tuned: &[String], robust: bool) -> String {
    let mut c = format!(
        "idapbc tune {} --case {} --gains {} --budget {} --seed {} --criterion {}",
        args.scenario,
        spec.case,
        tuned.join(","),
        spec.budget,
        spec.seed,
        args.criterion.join(","),
    );
    match spec.objective.v_limit {
        Some(l) => c.push_str(&format!(" --v-limit {l}")),
        None => c.push_str(" --no-v-limit"),
    }
    if !args.overshoot.is_empty() {
        c.push_str(&format!(" --overshoot {}", args.overshoot.join(",")));
    }
    if spec.objective.settling > 0.0 {
        c.push_str(&format!(" --settling {}", spec.objective.settling));
    }
    if !args.start.is_empty() {
        c.push_str(&format!(" --start {}", args.start.join(",")));
    }
    for (k, v) in [
        ("--tie", &args.tie),
        ("--bounds", &args.bounds),
        ("--weights", &args.weights),
    ] {
        if !v.is_empty() {
            c.push_str(&format!(" {k} {}", v.join(",")));
        }
    }
    if let Some(p) = spec.population {
        c.push_str(&format!(" --population {p}"));
    }
    if let Some(m) = spec.max_steps {
        c.push_str(&format!(" --max-steps {m}"));
    }
    if let Some(a) = &args.actuator {
        c.push_str(&format!(" --actuator {a}"));
    }
    if let (true, Some(r)) = (robust, &spec.robust) {
        c.push_str(&format!(
            " --robust {} --draws {} --risk {}",
            r.spread,
            r.draws,
            r.risk.name()
        ));
        if !r.keep.is_empty() {
            c.push_str(&format!(" --keep {}", r.keep.join(",")));
        }
    }
    c
}

/// What a robust tune adds to the outputs: the nominal search of the same arguments and the
/// fresh Monte Carlo of the winners.
struct RobustReport {
    nominal: TuneResult,
    nominal_seconds: f64,
    /// One Monte Carlo per row checked (the first three rows), in row order.
    checks: Vec<McResult>,
    check_seed: u64,
    check_seconds: f64,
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
fn check_table(rows: &[Row], checks: &[McResult]) -> String {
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

/// Writes every output into `out`; returns `tune.md`'s path.
#[allow(clippy::too_many_arguments)]
fn write_outputs(
    out: &Path,
    args: &Args,
    v: &Prepared,
    spec: &TuneSpec,
    res: &TuneResult,
    rows: &[Row],
    seconds: f64,
    robust: Option<&RobustReport>,
) -> Result<PathBuf> {
    std::fs::create_dir_all(out).with_context(|| format!("cannot create {}", out.display()))?;
    let tuned: Vec<String> = res.dims.iter().map(|d| d.name.clone()).collect();
    let command = command(args, spec, &tuned, true);
    let objective = spec.objective.describe(v);
    let layout = if robust.is_some() {
        "Case 1 is the robust winner, case 2 the nominal winner, case 3 the baseline"
    } else {
        "Case 1 is tuned, case 2 the baseline"
    };
    // tuned.toml
    let robust_note = match (&spec.robust, robust) {
        (Some(r), Some(rr)) => format!(
            " Robust: every physical parameter within ±{} % of nominal{}, {} draws of seed {}, risk {}; case 2 is the winner of the nominal search `{}`",
            fmt(100.0 * r.spread),
            if r.keep.is_empty() { String::new() } else { format!(" (kept: {})", r.keep.join(", ")) },
            r.draws,
            spec.seed,
            r.risk.name(),
            command_nominal(args, spec, &rr.nominal),
        ),
        _ => String::new(),
    };
    let (first, last) = costs(res);
    let notes = match robust {
        None => format!(
            "Case 1: gains tuned by `{command}` ({} evaluations, objective {} → {}). Case 2: the baseline (case {} of {}){}. Objective: {objective}",
            res.evals,
            fmt(first),
            fmt(last),
            spec.case,
            v.scenario.name,
            if rows.len() > 2 { "; then the compared cases" } else { "" },
        ),
        Some(_) => format!(
            "{layout}: gains tuned by `{command}` ({} evaluations, robust objective {} → {}).{robust_note} Baseline: case {} of {}{}. Objective: {objective}",
            res.evals,
            fmt(first),
            fmt(last),
            spec.case,
            v.scenario.name,
            if rows.len() > 3 { "; then the compared cases" } else { "" },
        ),
    };
    let sc = tuned_scenario(v, args.actuator.as_deref(), rows, notes);
    let text = toml::to_string(&sc).context("cannot serialise the tuned scenario")?;
    let text = format!("# Written by `{command}`. {layout}.\n{text}");
    Scenario::from_toml_str(&text).context("internal: the tuned scenario does not parse back")?;
    let toml_path = out.join("tuned.toml");
    std::fs::write(&toml_path, &text)
        .with_context(|| format!("cannot write {}", toml_path.display()))?;
    // Figures.
    let trajs: Vec<_> = rows
        .par_iter()
        .map(|r| run_variant_case(v, &r.case))
        .collect();
    let mut lines = Vec::new();
    for (i, (r, t)) in rows.iter().zip(&trajs).enumerate() {
        if let Ok(t) = t {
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
            if robust.is_some() { "robust " } else { "" },
            spec.seed
        ),
        &hist,
    )?;
    // tune.md
    let mut md = String::new();
    let _ = writeln!(md, "# Tuning {} case {}\n", v.name, spec.case);
    let _ = writeln!(md, "Command: `{command}`\n");
    let _ = writeln!(md, "**Objective.** {objective}\n");
    let _ = writeln!(
        md,
        "The paper's NMAE and NRMSE are reported, not optimised: they divide by the response's own range, so a worse response can score better.\n"
    );
    if let (Some(r), Some(rr), Some(ro)) = (&spec.robust, robust, &res.robust) {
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
            command_nominal(args, spec, &rr.nominal),
            rr.nominal.evals,
            rr.nominal_seconds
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
        res.evals, spec.budget, res.runs, spec.seed, seconds
    );
    let _ = writeln!(md, "**Tuned gains:** {}\n", pairs_text(&res.best));
    if robust.is_some() {
        let _ = writeln!(md, "**On the nominal plant:**\n");
    }
    let _ = writeln!(md, "{}", table(rows, v, &tuned));
    let _ = writeln!(md, "t_s: settling time into the band of {} of the largest deviation from the predicted final value (q*, or the shifted equilibrium of plain IDA-PBC under a constant disturbance), counted over the whole run; overshoot: the swing past that final value, away from the start.\n", v.scenario.metrics.settling_band);
    if let (Some(r), Some(rr)) = (&spec.robust, robust) {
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
            args.check_runs,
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
    let md_path = out.join("tune.md");
    std::fs::write(&md_path, md).with_context(|| format!("cannot write {}", md_path.display()))?;
    Ok(md_path)
}

/// The objective at the start and at the best gains: robust scores for a robust search.
fn costs(res: &TuneResult) -> (f64, f64) {
    match &res.robust {
        Some(r) => (r.start.cost, r.best.cost),
        None => (res.start_score.cost, res.best_score.cost),
    }
}

/// The plain (nominal) search of the same arguments.
fn command_nominal(args: &Args, spec: &TuneSpec, nominal: &TuneResult) -> String {
    let tuned: Vec<String> = nominal.dims.iter().map(|d| d.name.clone()).collect();
    command(args, spec, &tuned, false)
}

fn progress_bar(args: &Args, len: usize, what: &str) -> ProgressBar {
    let bar = if args.quiet {
        ProgressBar::hidden()
    } else {
        ProgressBar::new(len as u64)
    };
    bar.set_style(
        ProgressStyle::with_template(&format!(
            "{{elapsed_precise}} [{{bar:40}}] {{pos}}/{{len}} {what}, best {{msg}}"
        ))
        .unwrap_or_else(|_| ProgressStyle::default_bar())
        .progress_chars("=> "),
    );
    bar
}

fn progress_text(p: &Progress) -> String {
    match p.stable {
        Some(s) => format!("{} (stable on {} of the draws)", fmt(p.best), fmt(s)),
        None => fmt(p.best),
    }
}

/// The case with the tuned gains, labelled.
fn tuned_case(base: &Case, spec: &TuneSpec, res: &TuneResult, what: &str) -> Case {
    tune::with_gains(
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

/// The `idapbc tune` command.
pub fn run(args: &Args) -> Result<()> {
    let sc = load_scenario(&args.scenario)?;
    let name = sc.name.clone();
    let v = Prepared::new(&name, sc, args.actuator.as_deref())?;
    let spec = spec(args, &v)?;
    for n in &args.compare {
        v.case(*n)?;
    }
    let check_seed = check_seed(args)?;
    if spec.robust.is_some() && args.check_runs == 0 {
        bail!("--check-runs must be at least 1");
    }
    let what = if spec.robust.is_some() {
        "robust evaluations"
    } else {
        "evaluations"
    };
    let bar = progress_bar(args, spec.budget, what);
    let t0 = Instant::now();
    let res = tune::tune(&v, &spec, &|p| {
        bar.set_message(progress_text(p));
        bar.inc(1);
    })?;
    let seconds = t0.elapsed().as_secs_f64();
    bar.finish_and_clear();
    let base = v.case(spec.case)?.clone();
    let start_case = tune::with_gains(
        &base,
        &res.dims
            .iter()
            .map(|d| (d.name.clone(), d.start))
            .collect::<Vec<_>>(),
        &spec.ties,
        format!("baseline: case {} ({})", base.number, base.label),
    );
    // A robust tune: the nominal search of the same arguments.
    let nominal = match &spec.robust {
        Some(_) => {
            let mut plain = spec.clone();
            plain.robust = None;
            let bar = progress_bar(args, plain.budget, "nominal evaluations");
            let t1 = Instant::now();
            let r = tune::tune(&v, &plain, &|p| {
                bar.set_message(progress_text(p));
                bar.inc(1);
            })?;
            bar.finish_and_clear();
            Some((r, t1.elapsed().as_secs_f64()))
        }
        None => None,
    };
    let mut jobs = match &nominal {
        Some((nr, _)) => vec![
            (
                "robust".to_string(),
                tuned_case(&base, &spec, &res, "robust-tuned"),
            ),
            (
                "nominal winner".to_string(),
                tuned_case(&base, &spec, nr, "nominal-tuned"),
            ),
            ("baseline".to_string(), start_case),
        ],
        None => vec![
            ("tuned".to_string(), tuned_case(&base, &spec, &res, "tuned")),
            ("baseline".to_string(), start_case),
        ],
    };
    for n in &args.compare {
        let c = v.case(*n)?.clone();
        jobs.push((format!("case {n}"), c));
    }
    let rows: Vec<Row> = jobs
        .into_par_iter()
        .map(|(name, case)| {
            let (score, summary) = tune::score(&spec.objective, &v, &case)?;
            Ok(Row {
                name,
                case,
                score,
                summary,
            })
        })
        .collect::<Result<_>>()?;
    // The fresh Monte Carlo of the robust winner, the nominal winner and the baseline.
    let report = match (nominal, &spec.robust) {
        (Some((nominal, nominal_seconds)), Some(r)) => {
            let mut cv = v.clone();
            cv.scenario.cases = rows[..3]
                .iter()
                .enumerate()
                .map(|(i, row)| {
                    let mut c = row.case.clone();
                    c.number = i as u32 + 1;
                    c.compare_to = None;
                    c
                })
                .collect();
            let bar = progress_bar(args, 3 * args.check_runs, "check runs");
            let t2 = Instant::now();
            let mut checks = Vec::new();
            for i in 1..=3 {
                let mc = McSpec {
                    keep: r.keep.clone(),
                    output_dt: Some(montecarlo::default_output_dt(&v)),
                    catchable: true,
                    objective: Some(spec.objective.clone()),
                    ..McSpec::new(i, r.spread, args.check_runs, check_seed)
                };
                checks.push(montecarlo::montecarlo(&cv, &mc, &|| bar.inc(1))?);
            }
            bar.finish_and_clear();
            Some(RobustReport {
                nominal,
                nominal_seconds,
                checks,
                check_seed,
                check_seconds: t2.elapsed().as_secs_f64(),
            })
        }
        _ => None,
    };
    let md = write_outputs(
        &args.out,
        args,
        &v,
        &spec,
        &res,
        &rows,
        seconds,
        report.as_ref(),
    )?;
    let mut text = String::new();
    let (first, last) = costs(&res);
    let _ = writeln!(
        text,
        "idapbc tune: {} case {}: {} {what} in {:.1} s; objective {} → {}",
        v.name,
        spec.case,
        res.evals,
        seconds,
        fmt(first),
        fmt(last)
    );
    let _ = writeln!(text, "tuned: {}", pairs_text(&res.best));
    if let Some(rr) = &report {
        let _ = writeln!(
            text,
            "nominal search: {} evaluations in {:.1} s; its winner: {}",
            rr.nominal.evals,
            rr.nominal_seconds,
            pairs_text(&rr.nominal.best)
        );
    }
    let tuned: Vec<String> = res.dims.iter().map(|d| d.name.clone()).collect();
    text.push_str(&table(&rows, &v, &tuned));
    if let Some(rr) = &report {
        let _ = writeln!(
            text,
            "fresh Monte Carlo ({} plants, seed {}, {:.1} s):",
            args.check_runs, rr.check_seed, rr.check_seconds
        );
        text.push_str(&check_table(&rows, &rr.checks));
    }
    let _ = writeln!(
        text,
        "wrote {}, tuned.toml, tune.svg, history.svg",
        md.display()
    );
    print_out(&text)
}
