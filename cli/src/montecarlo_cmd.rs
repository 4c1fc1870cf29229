//! `idapbc montecarlo`: a case on plants drawn around the nominal, the controller nominal
//! (`idapbc_experiment::montecarlo`), and its outputs (`idapbc_report::montecarlo`):
//! `montecarlo.md`, `runs.csv`, `histograms.svg`, and `worst.toml`, the worst run as a
//! scenario that `simulate` replays (`idapbc_experiment::replay`).

use std::path::PathBuf;
use std::time::Instant;

use anyhow::{Context, Result};
use indicatif::{ProgressBar, ProgressStyle};

use idapbc_experiment::montecarlo::{self, McSpec};
use idapbc_experiment::{load_scenario, replay, Prepared};
use idapbc_report::montecarlo::{runs_csv, McReport};

use crate::output::print_out;

/// `idapbc montecarlo`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// A shipped scenario's name (`cs2`, …) or a TOML file path.
    pub scenario: String,
    /// The case to run (its gains, initial state, disturbance and duration).
    #[arg(long, default_value_t = 1, allow_negative_numbers = true)]
    pub case: u32,
    /// Each physical parameter of the plant is drawn uniformly within ±spread of nominal, a
    /// fraction in [0, 1) (`0.2`: ±20 %).
    #[arg(long, default_value_t = 0.2, allow_negative_numbers = true)]
    pub spread: f64,
    /// The number of drawn plants, each one simulation.
    #[arg(long, default_value_t = 1000, allow_negative_numbers = true)]
    pub runs: usize,
    /// Seed of the draws (the same seed draws the same plants).
    #[arg(long, default_value_t = 1, allow_negative_numbers = true)]
    pub seed: u64,
    /// Physical parameters kept at their nominal values, e.g. `g`.
    #[arg(long, value_delimiter = ',')]
    pub keep: Vec<String>,
    /// Output grid of each run (s). Default: 10 ms, or the scenario's if that is coarser.
    #[arg(long, allow_negative_numbers = true)]
    pub output_dt: Option<f64>,
    /// Replace the scenario's actuator by a preset of its system.
    #[arg(long)]
    pub actuator: Option<String>,
    /// Also classify each plant as catchable or not, whatever the gains: can the supply's full
    /// voltage, held in one direction from the start, bring the unactuated coordinate to its
    /// equilibrium before it leaves its domain (the physical bound, docs/tuning.md)?
    #[arg(long)]
    pub catchable: bool,
    /// Output directory: `montecarlo.md`, `runs.csv`, `histograms.svg` and `worst.toml`.
    #[arg(long, default_value = "out/montecarlo")]
    pub out: PathBuf,
    /// No progress bar.
    #[arg(long)]
    pub quiet: bool,
}

/// The `idapbc montecarlo` command.
pub fn run(args: &Args) -> Result<()> {
    let sc = load_scenario(&args.scenario)?;
    let name = sc.name.clone();
    let v = Prepared::new(&name, sc, args.actuator.as_deref())?;
    let case = v.case(args.case)?.clone();
    let output_dt = args
        .output_dt
        .unwrap_or_else(|| montecarlo::default_output_dt(&v));
    let spec = McSpec {
        case: args.case,
        spread: args.spread,
        runs: args.runs,
        seed: args.seed,
        keep: args.keep.iter().map(|k| k.trim().to_string()).collect(),
        output_dt: Some(output_dt),
        catchable: args.catchable,
        objective: None,
    };
    let bar = if args.quiet {
        ProgressBar::hidden()
    } else {
        ProgressBar::new(args.runs as u64)
    };
    bar.set_style(
        ProgressStyle::with_template("{elapsed_precise} [{bar:40}] {pos}/{len} runs")
            .unwrap_or_else(|_| ProgressStyle::default_bar())
            .progress_chars("=> "),
    );
    let t0 = Instant::now();
    let res = montecarlo::montecarlo(&v, &spec, &|| bar.inc(1))?;
    let seconds = t0.elapsed().as_secs_f64();
    bar.finish_and_clear();

    let out = &args.out;
    idapbc_report::create_dir(out)?;
    let report = McReport {
        v: &v,
        case: &case,
        spec: &spec,
        res: &res,
        scenario: &args.scenario,
        seconds,
    };
    idapbc_report::write_file(&out.join("runs.csv"), &runs_csv(&res, &v))?;
    report.histograms(&out.join("histograms.svg"))?;
    // The worst run, as a scenario.
    let worst = res.worst().context("no runs")?;
    let sc = replay::replay_scenario(&v, &case, worst, report.worst_notes(worst));
    let worst_path = out.join("worst.toml");
    let text = replay::to_toml(&sc, &report.worst_header(), "the worst-run scenario")?;
    idapbc_report::write_file(&worst_path, &text)?;
    let md_path = out.join("montecarlo.md");
    idapbc_report::write_file(&md_path, &report.markdown(&worst_path))?;
    print_out(&report.summary_line(&md_path))
}
