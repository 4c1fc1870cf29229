//! `idapbc reproduce`: every shipped case study of every system, or the scenarios given (a
//! model file's among them), with CSVs, SVG figures, `report.md`, and each system's
//! certificate (`certificates/<system>.json`). The plan is `idapbc_experiment::reproduce_plan`
//! (or `reproduce_plan_of`), the runs `idapbc_experiment::reproduce`, the outputs
//! `idapbc_report::reproduce`.

use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::Result;
use idapbc_experiment::Prepared;
use idapbc_report::reproduce::{self as lib, Output};
use indicatif::{ProgressBar, ProgressStyle};

use crate::output::print_out;

pub use idapbc_report::reproduce::{CERTIFY_RESIDUAL_BOXES, DEFAULT_CSV_EVERY};

/// `idapbc reproduce`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// The scenarios to reproduce: shipped names or TOML paths (a model file's scenario, with
    /// `model =`, among them). None: every shipped case study, and the swing-up section.
    pub scenarios: Vec<String>,
    /// Output directory.
    #[arg(long, default_value = "out")]
    pub out: PathBuf,
    /// Write every output step to the CSVs (for every shipped case study, about 317 MB)
    /// instead of every 10th.
    #[arg(long)]
    pub full_rate: bool,
}

/// The default plan: every shipped scenario that `[reproduce]` includes, and its variants.
pub fn default_plan() -> Result<Vec<Prepared>> {
    Ok(idapbc_experiment::reproduce_plan()?)
}

/// Runs a plan (`idapbc_experiment::reproduce::reproduce`) with a progress bar, and writes it
/// into `out` (`idapbc_report::reproduce::write`); with
/// `with_swingup`, also the swing-up section (the shipped swing-up scenarios and the real
/// loop's certificates).
pub fn reproduce(
    plan: &[Prepared],
    out: &Path,
    csv_every: usize,
    progress: bool,
    with_swingup: bool,
) -> Result<Output> {
    let bar = if progress {
        ProgressBar::new(lib::runs(plan) as u64)
    } else {
        ProgressBar::hidden()
    };
    bar.set_style(
        ProgressStyle::with_template("{elapsed_precise} [{bar:40}] {pos}/{len} {msg}")
            .unwrap_or_else(|_| ProgressStyle::default_bar())
            .progress_chars("=> "),
    );
    let ran = idapbc_experiment::reproduce::reproduce(plan, with_swingup, &|what| {
        bar.set_message(what.to_string());
        bar.inc(1);
    });
    bar.finish_and_clear();
    Ok(lib::write(plan, ran?, out, csv_every)?)
}

/// The `idapbc reproduce` command.
pub fn run(args: &Args) -> Result<()> {
    let shipped = args.scenarios.is_empty();
    let plan = if shipped {
        default_plan()?
    } else {
        idapbc_experiment::reproduce_plan_of(&args.scenarios)?
    };
    let t0 = Instant::now();
    let every = if args.full_rate { 1 } else { DEFAULT_CSV_EVERY };
    let o = reproduce(&plan, &args.out, every, true, shipped)?;
    print_out(&format!(
        "idapbc reproduce: {} scenario variants, {} runs in {:.2} s: {} CSVs ({}), {} figures, {} certificates, {}\n",
        plan.len(),
        o.csvs.len(),
        t0.elapsed().as_secs_f64(),
        o.csvs.len(),
        if every == 1 {
            "every output step".to_string()
        } else {
            format!("every {every}th output step; --full-rate for all")
        },
        o.figures.len(),
        o.certificates.len(),
        o.report.display()
    ))
}
