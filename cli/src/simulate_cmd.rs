//! `idapbc simulate`: one scenario (all its cases, or one), the generated controller on the
//! independent plant, a CSV per case and a summary. The work is `idapbc-experiment`'s, the
//! table and the JSON `idapbc_report::simulate`'s; this prints them and writes the CSVs.

use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::PathBuf;

use anyhow::Result;
use idapbc_experiment::{load_scenario, run_variant, Prepared};

use crate::output::{print_out, write_csv};
use crate::InputError;

/// `--format`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, clap::ValueEnum)]
pub enum Format {
    /// A table, then the JSON summary.
    #[default]
    Text,
    /// The JSON summary only.
    Json,
}

/// `idapbc simulate`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// A shipped scenario's name (`cs2`, `iwp-cs2`, …) or a TOML file path.
    pub scenario: String,
    /// Only this case (its `compare_to` partner is run too, for the metrics).
    #[arg(long, allow_negative_numbers = true)]
    pub case: Option<u32>,
    /// Where to write `<scenario>-case<N>.csv`.
    #[arg(long, default_value = "out")]
    pub out: PathBuf,
    /// Replace the scenario's actuator by a preset of its system (`ideal`, or e.g. the
    /// cart-pole's `rig`).
    #[arg(long)]
    pub actuator: Option<String>,
    /// `text` (a table, then the JSON summary) or `json` (the JSON only).
    #[arg(long, value_enum, default_value = "text")]
    pub format: Format,
    /// Write every N-th row of the trajectories (1: every output step; at least 1).
    #[arg(long, default_value_t = 1, allow_negative_numbers = true)]
    pub csv_every: usize,
}

/// The `idapbc simulate` command.
pub fn run(args: &Args) -> Result<()> {
    if args.csv_every == 0 {
        return Err(InputError::CsvEveryZero.into());
    }
    let sc = load_scenario(&args.scenario)?;
    let name = sc.name.clone();
    let variant = Prepared::new(&name, sc, args.actuator.as_deref())?;
    let cases: Vec<u32> = match args.case {
        Some(n) => vec![variant.case(n)?.number],
        None => variant.scenario.cases.iter().map(|c| c.number).collect(),
    };
    let trajs = run_variant(&variant, &cases, &|| {})?;
    let mut written = BTreeMap::new();
    for n in &cases {
        let path = write_csv(&args.out, &variant.csv_name(*n), &trajs[n], args.csv_every)?;
        written.insert(*n, path.display().to_string());
    }
    let s = idapbc_experiment::summary::summary(&variant, &cases, &trajs, &|n| {
        written.get(&n).cloned()
    })?;
    let json = idapbc_report::simulate::json(&s)?;
    let mut text = String::new();
    if args.format == Format::Text {
        text.push_str(&idapbc_report::simulate::table(&s, &variant));
        for p in written.values() {
            let _ = writeln!(text, "wrote {p}");
        }
        text.push('\n');
    }
    text.push_str(&json);
    text.push('\n');
    print_out(&text)
}
