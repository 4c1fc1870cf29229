//! `idapbc tune`: a CMA-ES search over some gains of a scenario's case
//! (`idapbc_experiment::tune`), and its outputs: `tuned.toml` (case 1 tuned, case 2 the
//! baseline, then the cases compared against), `tune.svg` (the responses), `history.svg`
//! (best cost against evaluations) and `tune.md` (the objective, the search, the table).

use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::{anyhow, bail, Context, Result};
use indicatif::{ProgressBar, ProgressStyle};
use rayon::prelude::*;

use idapbc_experiment::scenario::ActuatorSpec;
use idapbc_experiment::summary::{fmt, fmt_num};
use idapbc_experiment::tune::{self, Criterion, Objective, Score, TuneResult, TuneSpec};
use idapbc_experiment::{load_scenario, run_variant_case, Case, CaseSummary, Scenario, Variant};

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
pub fn spec(args: &Args, v: &Variant) -> Result<TuneSpec> {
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
    Ok(spec)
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

fn table(rows: &[Row], v: &Variant, tuned: &[String]) -> String {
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
fn tuned_scenario(v: &Variant, actuator: Option<&str>, rows: &[Row], notes: String) -> Scenario {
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

/// Writes every output into `out`; returns `tune.md`'s path.
#[allow(clippy::too_many_arguments)]
fn write_outputs(
    out: &Path,
    args: &Args,
    v: &Variant,
    spec: &TuneSpec,
    res: &TuneResult,
    rows: &[Row],
    seconds: f64,
) -> Result<PathBuf> {
    std::fs::create_dir_all(out).with_context(|| format!("cannot create {}", out.display()))?;
    let tuned: Vec<String> = res.dims.iter().map(|d| d.name.clone()).collect();
    let command = format!(
        "idapbc tune {} --case {} --gains {} --budget {} --seed {} --criterion {}{}{}{}",
        args.scenario,
        spec.case,
        tuned.join(","),
        spec.budget,
        spec.seed,
        args.criterion.join(","),
        [
            Some(match spec.objective.v_limit {
                Some(l) => format!(" --v-limit {l}"),
                None => " --no-v-limit".to_string(),
            }),
            (!args.overshoot.is_empty())
                .then(|| format!(" --overshoot {}", args.overshoot.join(","))),
            (spec.objective.settling > 0.0)
                .then(|| format!(" --settling {}", spec.objective.settling)),
        ]
        .into_iter()
        .flatten()
        .collect::<String>(),
        if args.start.is_empty() {
            String::new()
        } else {
            format!(" --start {}", args.start.join(","))
        },
        [
            ("--tie", &args.tie),
            ("--bounds", &args.bounds),
            ("--weights", &args.weights)
        ]
        .iter()
        .filter(|(_, v)| !v.is_empty())
        .map(|(k, v)| format!(" {k} {}", v.join(",")))
        .collect::<String>(),
    );
    let objective = spec.objective.describe(v);
    // tuned.toml
    let notes = format!(
        "Case 1: gains tuned by `{command}` ({} evaluations, objective {} → {}). Case 2: the baseline (case {} of {}){}. Objective: {objective}",
        res.evals,
        fmt(res.start_score.cost),
        fmt(res.best_score.cost),
        spec.case,
        v.scenario.name,
        if rows.len() > 2 { "; then the compared cases" } else { "" },
    );
    let sc = tuned_scenario(v, args.actuator.as_deref(), rows, notes);
    let text = toml::to_string(&sc).context("cannot serialise the tuned scenario")?;
    let text = format!("# Written by `{command}`. Case 1 is tuned, case 2 the baseline.\n{text}");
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
            "{}: best objective against evaluations (seed {})",
            v.name, spec.seed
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
    let _ = writeln!(md, "{}", table(rows, v, &tuned));
    let _ = writeln!(md, "t_s: settling time into the band of {} of the largest deviation from the predicted final value (q*, or the shifted equilibrium of plain IDA-PBC under a constant disturbance), counted over the whole run; overshoot: the swing past that final value, away from the start.\n", v.scenario.metrics.settling_band);
    let _ = writeln!(md, "![responses](tune.svg)\n\n![history](history.svg)\n");
    let _ = writeln!(md, "Replay: `idapbc simulate {}`", toml_path.display());
    let md_path = out.join("tune.md");
    std::fs::write(&md_path, md).with_context(|| format!("cannot write {}", md_path.display()))?;
    Ok(md_path)
}

/// The `idapbc tune` command.
pub fn run(args: &Args) -> Result<()> {
    let sc = load_scenario(&args.scenario)?;
    let name = sc.name.clone();
    let v = Variant::new(&name, sc, args.actuator.as_deref())?;
    let spec = spec(args, &v)?;
    for n in &args.compare {
        v.case(*n)?;
    }
    let bar = if args.quiet {
        ProgressBar::hidden()
    } else {
        ProgressBar::new(spec.budget as u64)
    };
    bar.set_style(
        ProgressStyle::with_template(
            "{elapsed_precise} [{bar:40}] {pos}/{len} evaluations, best {msg}",
        )
        .unwrap_or_else(|_| ProgressStyle::default_bar())
        .progress_chars("=> "),
    );
    let t0 = Instant::now();
    let res = tune::tune(&v, &spec, &|best| {
        bar.set_message(fmt(best));
        bar.inc(1);
    })?;
    let seconds = t0.elapsed().as_secs_f64();
    bar.finish_and_clear();
    let base = v.case(spec.case)?.clone();
    let tuned_case = tune::with_gains(
        &base,
        &res.best,
        &spec.ties,
        format!(
            "tuned: {}",
            res.best
                .iter()
                .map(|(n, v)| format!("{n}={}", fmt(*v)))
                .collect::<Vec<_>>()
                .join(", ")
        ),
    );
    let start_case = tune::with_gains(
        &base,
        &res.dims
            .iter()
            .map(|d| (d.name.clone(), d.start))
            .collect::<Vec<_>>(),
        &spec.ties,
        format!("baseline: case {} ({})", base.number, base.label),
    );
    let mut jobs = vec![
        ("tuned".to_string(), tuned_case),
        ("baseline".to_string(), start_case),
    ];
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
    let md = write_outputs(&args.out, args, &v, &spec, &res, &rows, seconds)?;
    let mut text = String::new();
    let _ = writeln!(
        text,
        "idapbc tune: {} case {}: {} evaluations in {:.1} s; objective {} → {}",
        v.name,
        spec.case,
        res.evals,
        seconds,
        fmt(res.start_score.cost),
        fmt(res.best_score.cost)
    );
    let _ = writeln!(text, "tuned: {}", pairs_text(&res.best));
    let tuned: Vec<String> = res.dims.iter().map(|d| d.name.clone()).collect();
    text.push_str(&table(&rows, &v, &tuned));
    let _ = writeln!(
        text,
        "wrote {}, tuned.toml, tune.svg, history.svg",
        md.display()
    );
    print_out(&text)
}
