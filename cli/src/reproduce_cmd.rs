//! `idapbc reproduce`: every shipped case study of every system, with CSVs, SVG figures,
//! `report.md`, and each system's certificate (`certificates/<system>.json`).
//!
//! The plan is the shipped scenarios whose `[reproduce]` table includes them, each also run
//! with the actuators it lists (EXP with an ideal one, where the predictions hold). Every
//! (variant, case) is an independent job; jobs run in parallel (rayon) and results are put
//! back in their order, so the output is the same whatever the scheduling.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::{Context, Result};
use idapbc_experiment::summary::{summary, Summary};
use idapbc_experiment::{
    load_scenario, run_variant_case, shipped_names, Case, Prepared, Trajectory,
};
use idapbc_verify::certify::{Certificate, Damping, Options, Status};
use indicatif::{ProgressBar, ProgressStyle};
use rayon::prelude::*;

use crate::figures::{self, Line};
use crate::output::{print_out, write_csv};
use crate::report;

/// The residuals' bound of the certificates that `reproduce` runs, in boxes per residual (the
/// closed-loop checks run in full). `idapbc verify --certify` bounds them further by default.
pub const CERTIFY_RESIDUAL_BOXES: u64 = 1000;

/// The certificate of every system of the plan, in its order: as the model is, and where its
/// friction refutes the dissipation, also with `--damping none`.
pub fn certificates(plan: &[Prepared]) -> Result<Vec<Certificate>> {
    let mut systems: Vec<&'static idapbc_experiment::System> = Vec::new();
    for v in plan {
        if !systems.iter().any(|s| std::ptr::eq(*s, v.system)) {
            systems.push(v.system);
        }
    }
    let opts = |damping| Options {
        residual_boxes: CERTIFY_RESIDUAL_BOXES,
        damping,
        ..Options::default()
    };
    let per_system: Vec<Result<Vec<Certificate>>> = systems
        .par_iter()
        .map(|s| {
            let m = s.model();
            let given = idapbc_verify::certify(m, &m.default_params(), &opts(Damping::Model))
                .with_context(|| format!("certificate of {}", s.name))?;
            let refuted = given
                .check("dissipation")
                .is_some_and(|k| k.status == Status::Refuted);
            let mut v = vec![given];
            if refuted {
                v.push(
                    idapbc_verify::certify(m, &m.default_params(), &opts(Damping::None))
                        .with_context(|| format!("certificate of {} (damping none)", s.name))?,
                );
            }
            Ok(v)
        })
        .collect();
    let mut out = Vec::new();
    for r in per_system {
        out.extend(r?);
    }
    Ok(out)
}

/// The CSV row step of `reproduce` by default: every 10th output step (10 ms for the shipped
/// 1 ms grids). The numbers of the report are computed on the full grid either way.
pub const DEFAULT_CSV_EVERY: usize = 10;

/// `idapbc reproduce`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// Output directory.
    #[arg(long, default_value = "out")]
    pub out: PathBuf,
    /// Write every output step to the CSVs (about 150 MB) instead of every 10th.
    #[arg(long)]
    pub full_rate: bool,
}

/// The default plan: every shipped scenario that `[reproduce]` includes, and its variants.
pub fn default_plan() -> Result<Vec<Prepared>> {
    let mut plan: Vec<Prepared> = Vec::new();
    for name in shipped_names() {
        let sc = load_scenario(name)?;
        if sc.reproduce.include {
            plan.extend(Prepared::all_of(&sc)?);
        }
    }
    for v in &plan {
        if let Some(other) = &v.scenario.reproduce.side_by_side {
            let partner = plan.iter().find(|w| &w.name == other).ok_or_else(|| {
                anyhow::anyhow!(
                    "scenario {}: [reproduce] side_by_side = {other:?} is not a reproduced scenario",
                    v.name
                )
            })?;
            if !std::ptr::eq(partner.system, v.system) {
                anyhow::bail!(
                    "scenario {}: [reproduce] side_by_side = {other:?} is another system's",
                    v.name
                );
            }
        }
    }
    Ok(plan)
}

/// What a finished reproduce produced.
#[derive(Debug)]
pub struct Output {
    pub report: PathBuf,
    pub figures: Vec<PathBuf>,
    pub csvs: Vec<PathBuf>,
    pub summaries: Vec<Summary>,
    pub certificates: Vec<Certificate>,
}

/// The colours and dash of the lines of a scenario: a case and the `compare_to` partner it is
/// measured against share a colour, the partner dashed.
pub fn lines<'a>(v: &Prepared, trajs: &'a BTreeMap<u32, Trajectory>) -> Vec<Line<'a>> {
    let mut color_of: BTreeMap<u32, usize> = BTreeMap::new();
    let mut next = 0;
    for c in &v.scenario.cases {
        if color_of.contains_key(&c.number) {
            continue;
        }
        color_of.insert(c.number, next);
        if let Some(p) = c.compare_to {
            color_of.entry(p).or_insert(next);
        }
        next += 1;
    }
    let partners: Vec<u32> = v
        .scenario
        .cases
        .iter()
        .filter_map(|c| c.compare_to)
        .collect();
    v.scenario
        .cases
        .iter()
        .filter_map(|c| {
            let traj = trajs.get(&c.number)?;
            Some(Line {
                label: format!("{}: {}", c.number, c.label),
                traj,
                color: color_of.get(&c.number).copied().unwrap_or(0),
                dashed: partners.contains(&c.number),
            })
        })
        .collect()
}

/// Runs a plan into `out`: CSVs (every `csv_every`-th row), `figures/<variant>.svg`,
/// `summary.json`, `certificates/<system>[-damping-none].json`, `report.md`.
pub fn reproduce(
    plan: &[Prepared],
    out: &Path,
    csv_every: usize,
    progress: bool,
) -> Result<Output> {
    std::fs::create_dir_all(out.join("figures"))
        .with_context(|| format!("cannot create {}", out.join("figures").display()))?;
    let jobs: Vec<(usize, &Case)> = plan
        .iter()
        .enumerate()
        .flat_map(|(vi, v)| v.scenario.cases.iter().map(move |c| (vi, c)))
        .collect();
    let bar = if progress {
        ProgressBar::new(jobs.len() as u64)
    } else {
        ProgressBar::hidden()
    };
    bar.set_style(
        ProgressStyle::with_template("{elapsed_precise} [{bar:40}] {pos}/{len} {msg}")
            .unwrap_or_else(|_| ProgressStyle::default_bar())
            .progress_chars("=> "),
    );
    // Each job simulates and writes its CSV, so that the writing overlaps the other runs.
    let results: Vec<Result<(Trajectory, String, PathBuf)>> = jobs
        .par_iter()
        .map(|&(vi, case)| {
            let v = &plan[vi];
            let r = run_variant_case(v, case)
                .map_err(anyhow::Error::from)
                .and_then(|t| {
                    let name = v.csv_name(case.number);
                    let path = write_csv(out, &name, &t, csv_every)?;
                    Ok((t, name, path))
                });
            bar.set_message(format!("{} case {}", v.name, case.number));
            bar.inc(1);
            r
        })
        .collect();
    bar.finish_and_clear();

    let mut trajs: Vec<BTreeMap<u32, Trajectory>> = plan.iter().map(|_| BTreeMap::new()).collect();
    let mut names: Vec<BTreeMap<u32, String>> = plan.iter().map(|_| BTreeMap::new()).collect();
    let mut csvs = Vec::new();
    for (&(vi, case), r) in jobs.iter().zip(results) {
        let (t, name, path) = r?;
        trajs[vi].insert(case.number, t);
        names[vi].insert(case.number, name);
        csvs.push(path);
    }
    csvs.sort();

    let figs: Vec<PathBuf> = plan
        .par_iter()
        .enumerate()
        .map(|(i, v)| {
            let fig = out.join("figures").join(format!("{}.svg", v.name));
            let title = format!("{}: {}", v.name, v.description);
            figures::scenario_figure(
                &fig,
                &title,
                &figures::panels(v.system),
                &lines(v, &trajs[i]),
            )
            .with_context(|| format!("figure of {}", v.name))?;
            Ok::<_, anyhow::Error>(fig)
        })
        .collect::<Result<_>>()?;
    let mut summaries = Vec::new();
    for (i, v) in plan.iter().enumerate() {
        let cases: Vec<u32> = v.scenario.cases.iter().map(|c| c.number).collect();
        summaries.push(summary(v, &cases, &trajs[i], &|n| {
            names[i].get(&n).cloned()
        })?);
    }
    let json =
        serde_json::to_string_pretty(&summaries).context("cannot serialise the summaries")?;
    let json_path = out.join("summary.json");
    std::fs::write(&json_path, json)
        .with_context(|| format!("cannot write {}", json_path.display()))?;
    let certs = certificates(plan)?;
    let dir = out.join("certificates");
    std::fs::create_dir_all(&dir).with_context(|| format!("cannot create {}", dir.display()))?;
    for c in &certs {
        let name = match c.damping {
            Damping::Model => format!("{}.json", c.model),
            Damping::None => format!("{}-damping-none.json", c.model),
        };
        let text =
            serde_json::to_string_pretty(c).context("cannot serialise a certificate")? + "\n";
        std::fs::write(dir.join(&name), text)
            .with_context(|| format!("cannot write {}", dir.join(&name).display()))?;
    }
    let md = report::render(plan, &summaries, &certs, CERTIFY_RESIDUAL_BOXES);
    let report = out.join("report.md");
    std::fs::write(&report, md).with_context(|| format!("cannot write {}", report.display()))?;
    Ok(Output {
        report,
        figures: figs,
        csvs,
        summaries,
        certificates: certs,
    })
}

/// The `idapbc reproduce` command.
pub fn run(args: &Args) -> Result<()> {
    let plan = default_plan()?;
    let t0 = Instant::now();
    let every = if args.full_rate { 1 } else { DEFAULT_CSV_EVERY };
    let o = reproduce(&plan, &args.out, every, true)?;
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
