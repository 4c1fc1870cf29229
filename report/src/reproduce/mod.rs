//! `idapbc reproduce`'s output: what `idapbc_experiment::reproduce` ran, written as CSVs, SVG
//! figures, `summary.json`, each system's certificate (`certificates/<system>.json`) and
//! `report.md` ([`report::render`]).

pub mod report;
pub mod swingup;

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use idapbc_experiment::reproduce::Reproduced;
use idapbc_experiment::summary::{summary, Summary};
use idapbc_experiment::{Prepared, Trajectory};
use idapbc_verify::certify::{Certificate, Damping, Law};
use rayon::prelude::*;

use crate::figures::{self, Line};
use crate::{create_dir, write_csv, write_file, Error, Result};

pub use idapbc_experiment::reproduce::CERTIFY_RESIDUAL_BOXES;

/// The CSV row step of `reproduce` by default: every 10th output step (10 ms for the shipped
/// 1 ms grids). The numbers of the report are computed on the full grid either way.
pub const DEFAULT_CSV_EVERY: usize = 10;

/// A certificate's file name without `.json`: `<system>[-iida][-damping-none]`.
pub fn certificate_stem(c: &Certificate) -> String {
    format!(
        "{}{}{}",
        c.model,
        match c.law {
            Law::Ida => "",
            Law::Iida => "-iida",
        },
        match c.damping {
            Damping::Model => "",
            Damping::None => "-damping-none",
        }
    )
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

/// The number of runs of a plan (for a progress bar).
pub fn runs(plan: &[Prepared]) -> usize {
    plan.iter().map(|v| v.scenario.cases.len()).sum()
}

/// Writes what a reproduce ran ([`idapbc_experiment::reproduce::reproduce`] of `plan`) into
/// `out`: CSVs (every `csv_every`-th row), `figures/<name>.svg`, `summary.json`,
/// `certificates/<system>[-iida][-damping-none].json`, `report.md`; with the swing-up section
/// if it ran ([`swingup::write`]).
pub fn write(plan: &[Prepared], ran: Reproduced, out: &Path, csv_every: usize) -> Result<Output> {
    let Reproduced {
        trajs,
        certificates: certs,
        swingups,
    } = ran;
    create_dir(&out.join("figures"))?;
    // The CSVs, in parallel.
    let jobs: Vec<(usize, u32, &Trajectory)> = (trajs.iter().enumerate())
        .flat_map(|(vi, m)| m.iter().map(move |(&n, t)| (vi, n, t)))
        .collect();
    let written: Vec<Result<(String, PathBuf)>> = jobs
        .par_iter()
        .map(|&(vi, n, t)| {
            let name = plan[vi].csv_name(n);
            let path = write_csv(out, &name, t, csv_every)?;
            Ok((name, path))
        })
        .collect();
    let mut names: Vec<BTreeMap<u32, String>> = plan.iter().map(|_| BTreeMap::new()).collect();
    let mut csvs = Vec::new();
    for (&(vi, n, _), r) in jobs.iter().zip(written) {
        let (name, path) = r?;
        names[vi].insert(n, name);
        csvs.push(path);
    }
    csvs.sort();

    let figs: Vec<PathBuf> = plan
        .par_iter()
        .enumerate()
        .map(|(i, v)| {
            let fig = out.join("figures").join(format!("{}.svg", v.name));
            let title = crate::text::titled(&v.name, &v.description);
            figures::scenario_figure(
                &fig,
                &title,
                &figures::panels(v.system),
                &lines(v, &trajs[i]),
            )
            .map_err(|source| Error::Figure {
                what: v.name.clone(),
                source,
            })?;
            Ok(fig)
        })
        .collect::<Result<_>>()?;
    let mut summaries = Vec::new();
    for (i, v) in plan.iter().enumerate() {
        let cases: Vec<u32> = v.scenario.cases.iter().map(|c| c.number).collect();
        summaries.push(summary(v, &cases, &trajs[i], &|n| {
            names[i].get(&n).cloned()
        })?);
    }
    let json = serde_json::to_string_pretty(&summaries).map_err(|source| Error::Json {
        what: "the summaries",
        source,
    })?;
    write_file(&out.join("summary.json"), &json)?;
    let dir = out.join("certificates");
    create_dir(&dir)?;
    for c in &certs {
        let name = format!("{}.json", certificate_stem(c));
        write_file(&dir.join(&name), &crate::verify::json(c)?)?;
    }
    let mut md = report::render(plan, &summaries, &certs, CERTIFY_RESIDUAL_BOXES);
    let mut figs = figs;
    if let Some(ran) = &swingups {
        let sw = swingup::write(out, csv_every, ran)?;
        md.push('\n');
        md.push_str(&sw.markdown);
        figs.extend(sw.figures);
        csvs.extend(sw.csvs);
    }
    let report = out.join("report.md");
    write_file(&report, &md)?;
    Ok(Output {
        report,
        figures: figs,
        csvs,
        summaries,
        certificates: certs,
    })
}
