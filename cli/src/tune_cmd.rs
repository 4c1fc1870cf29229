//! `idapbc tune`: a CMA-ES search over some gains of a scenario's case
//! (`idapbc_experiment::tune`), and its outputs (`idapbc_report::tune`): `tuned.toml` (case 1 tuned, case 2 the
//! baseline, then the cases compared against), `tune.svg` (the responses), `history.svg`
//! (best cost against evaluations) and `tune.md` (the objective, the search, the table).
//! With `--robust`, each candidate is scored on drawn plants (`idapbc_experiment::robust`);
//! the command also runs the nominal search of the same arguments, and checks the robust
//! winner, the nominal winner and the baseline on a fresh Monte Carlo.

use std::collections::BTreeMap;
use std::path::PathBuf;
use std::sync::Mutex;

use anyhow::{anyhow, bail, Context, Result};
use indicatif::{ProgressBar, ProgressStyle};

use idapbc_experiment::robust::{Risk, RobustSpec};
use idapbc_experiment::tune::session::{session, Event, Stage};
use idapbc_experiment::tune::{Criterion, Objective, TuneResult, TuneSpec};
use idapbc_experiment::{load_scenario, replay, Case, Prepared};
use idapbc_report::tune::{progress_text, RobustReport, TuneReport};

use crate::output::print_out;

/// `idapbc tune`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// A shipped scenario's name (`cs1`, …) or a TOML file path.
    pub scenario: String,
    /// The case to tune: its other gains are kept, its tuned gains start the search.
    #[arg(long, default_value_t = 1, allow_negative_numbers = true)]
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
    #[arg(long, default_value_t = 2000, allow_negative_numbers = true)]
    pub budget: usize,
    /// Seed of the search (its restart points; with `--robust`, also the drawn plants).
    #[arg(long, default_value_t = 1, allow_negative_numbers = true)]
    pub seed: u64,
    /// CMA-ES population of the first run (doubled at each restart).
    #[arg(long, allow_negative_numbers = true)]
    pub population: Option<usize>,
    /// The criteria, each with an optional weight: `itae` (default), `iae`, `ise`,
    /// `amplitude` (over the scenario's oscillation window), e.g. `amplitude,itae=0.5`.
    #[arg(long, value_delimiter = ',', default_value = "itae")]
    pub criterion: Vec<String>,
    /// Integrator steps per evaluation, at most (default: 10 per output row and sample).
    #[arg(long, allow_negative_numbers = true)]
    pub max_steps: Option<u64>,
    /// Weights of the configuration coordinates, e.g. `x=1,theta=2` (default 1 each).
    #[arg(long, value_delimiter = ',')]
    pub weights: Vec<String>,
    /// Penalise max |v| above this (V). Default: the actuator's saturation, if it has one.
    #[arg(long, conflicts_with = "no_v_limit", allow_negative_numbers = true)]
    pub v_limit: Option<f64>,
    /// No voltage penalty (the actuator still saturates in the simulation).
    #[arg(long)]
    pub no_v_limit: bool,
    /// Add a weight times a coordinate's overshoot fraction, e.g. `x=0.05`.
    #[arg(long, value_delimiter = ',')]
    pub overshoot: Vec<String>,
    /// Add this weight times the largest settling time over T.
    #[arg(long, default_value_t = 0.0, allow_negative_numbers = true)]
    pub settling: f64,
    /// Other cases of the scenario to score and show beside the baseline, e.g. `4`.
    #[arg(long, value_delimiter = ',')]
    pub compare: Vec<u32>,
    /// Replace the scenario's actuator by a preset of its system.
    #[arg(long)]
    pub actuator: Option<String>,
    /// Robust tuning: score each candidate on `--draws` plants, every physical parameter drawn
    /// within ±SPREAD of nominal (as `idapbc montecarlo --spread`), e.g. `0.2`.
    #[arg(long, value_name = "SPREAD", allow_negative_numbers = true)]
    pub robust: Option<f64>,
    /// The number of drawn plants of a robust score (fixed by the seed, common to every
    /// candidate).
    #[arg(
        long,
        default_value_t = 16,
        requires = "robust",
        allow_negative_numbers = true
    )]
    pub draws: usize,
    /// How a robust score aggregates the draws: `mean`, `worst` or `cvar:Q` (the mean of the
    /// worst fraction 1 − Q).
    #[arg(long, default_value = "mean", requires = "robust")]
    pub risk: String,
    /// Physical parameters kept nominal in the draws, e.g. `g`.
    #[arg(long, value_delimiter = ',', requires = "robust")]
    pub keep: Vec<String>,
    /// Only with `--robust`: the plants of the fresh Monte Carlo the report checks the winners
    /// on.
    #[arg(
        long,
        default_value_t = 1000,
        requires = "robust",
        allow_negative_numbers = true
    )]
    pub check_runs: usize,
    /// Only with `--robust`: the seed of that Monte Carlo (default: the search's seed + 1,
    /// which the search never used).
    #[arg(long, requires = "robust", allow_negative_numbers = true)]
    pub check_seed: Option<u64>,
    /// Output directory: `tuned.toml`, `tune.svg`, `history.svg` and `tune.md`.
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
        let crit = Criterion::parse(name)?;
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

/// The `idapbc tune` command: its arguments into a [`TuneSpec`], the session
/// (`idapbc_experiment::tune::session`), its outputs (`idapbc_report::tune`).
pub fn run(args: &Args) -> Result<()> {
    let sc = load_scenario(&args.scenario)?;
    let name = sc.name.clone();
    let v = Prepared::new(&name, sc, args.actuator.as_deref())?;
    let spec = spec(args, &v)?;
    let check_seed = check_seed(args)?;
    if spec.robust.is_some() && args.check_runs == 0 {
        bail!("--check-runs must be at least 1");
    }
    let robust = spec.robust.is_some();
    let bar: Mutex<ProgressBar> = Mutex::new(ProgressBar::hidden());
    let on = |e: Event| {
        let mut b = bar.lock().unwrap_or_else(|p| p.into_inner());
        match e {
            Event::Start(stage, len) => {
                let what = match stage {
                    Stage::Search if robust => "robust evaluations",
                    Stage::Search => "evaluations",
                    Stage::Nominal => "nominal evaluations",
                    Stage::Check => "check runs",
                };
                *b = progress_bar(args, len, what);
            }
            Event::Eval(_, p) => {
                b.set_message(progress_text(&p));
                b.inc(1);
            }
            Event::CheckRun => b.inc(1),
            Event::Done(_) => b.finish_and_clear(),
        }
    };
    let s = session(&v, &spec, &args.compare, args.check_runs, check_seed, &on)?;
    let robust = s.robust.map(|c| RobustReport {
        nominal_command: command_nominal(args, &spec, &c.nominal),
        nominal: c.nominal,
        nominal_seconds: c.nominal_seconds,
        checks: c.checks,
        check_runs: c.check_runs,
        check_seed: c.check_seed,
        check_seconds: c.check_seconds,
    });
    let (res, rows) = (&s.res, &s.rows);
    let report = TuneReport {
        v: &v,
        spec: &spec,
        res,
        rows,
        command: command(args, &spec, &tuned_names(res), true),
        seconds: s.seconds,
        robust: robust.as_ref(),
    };
    let out = &args.out;
    idapbc_report::create_dir(out)?;
    let cases: Vec<Case> = rows.iter().map(|r| r.case.clone()).collect();
    let sc = replay::tuned_scenario(&v, args.actuator.as_deref(), &cases, report.notes());
    let toml_path = out.join("tuned.toml");
    let text = replay::to_toml(&sc, &report.toml_header(), "the tuned scenario")?;
    idapbc_report::write_file(&toml_path, &text)?;
    report.figures(out)?;
    let md_path = out.join("tune.md");
    idapbc_report::write_file(&md_path, &report.markdown(&toml_path))?;
    print_out(&report.text(&md_path))
}

fn tuned_names(res: &TuneResult) -> Vec<String> {
    res.dims.iter().map(|d| d.name.clone()).collect()
}
