//! `idapbc reproduce`: every (scenario, case) of a plan run, with its CSVs, SVG figures,
//! `summary.json`, each system's certificate (`certificates/<system>.json`) and `report.md`
//! ([`report::render`]).
//!
//! Every (prepared scenario, case) is an independent job; jobs run in parallel (rayon) and
//! results are put back in their order, so the output is the same whatever the scheduling.

pub mod report;
pub mod swingup;

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use idapbc_experiment::summary::{summary, Summary};
use idapbc_experiment::{run_variant_case, Case, Prepared, System, Trajectory};
use idapbc_verify::certify::{Certificate, Damping, Law, Options, Status};
use rayon::prelude::*;

use crate::figures::{self, Line};
use crate::{create_dir, write_csv, write_file, Error, Result};

/// The residuals' bound of the certificates that `reproduce` runs, in boxes per residual (the
/// closed-loop checks run in full). `idapbc verify --certify` bounds them further by default.
pub const CERTIFY_RESIDUAL_BOXES: u64 = 1000;

/// The CSV row step of `reproduce` by default: every 10th output step (10 ms for the shipped
/// 1 ms grids). The numbers of the report are computed on the full grid either way.
pub const DEFAULT_CSV_EVERY: usize = 10;

/// The systems of a plan, in its order.
fn systems(plan: &[Prepared]) -> Vec<&'static System> {
    let mut systems: Vec<&'static System> = Vec::new();
    for v in plan {
        if !systems.iter().any(|s| std::ptr::eq(*s, v.system)) {
            systems.push(v.system);
        }
    }
    systems
}

/// The certificates of every system of the plan, in its order: for plain IDA-PBC and for the
/// integral law at the model's default gains (Proposition 2), each as the model is and, where
/// its friction refutes the energy's decrease, also with `--damping none`.
pub fn certificates(plan: &[Prepared]) -> Result<Vec<Certificate>> {
    let opts = |damping, law| Options {
        residual_boxes: CERTIFY_RESIDUAL_BOXES,
        damping,
        law,
        ..Options::default()
    };
    let certify = |s: &System, damping, law| {
        let m = s.model();
        idapbc_verify::certify(m, &m.default_params(), &opts(damping, law)).map_err(|source| {
            Error::Certificate {
                what: format!(
                    "{}{}{}",
                    s.name,
                    match law {
                        Law::Ida => "",
                        Law::Iida => " (iIDA-PBC)",
                    },
                    match damping {
                        Damping::Model => "",
                        Damping::None => " (damping none)",
                    }
                ),
                source,
            }
        })
    };
    let per_system: Vec<Result<Vec<Certificate>>> = systems(plan)
        .par_iter()
        .map(|s| {
            let mut v = Vec::new();
            for (law, rate) in [(Law::Ida, "dissipation"), (Law::Iida, "iida_condition")] {
                let given = certify(s, Damping::Model, law)?;
                let refuted = given
                    .check(rate)
                    .is_some_and(|k| k.status == Status::Refuted);
                v.push(given);
                if refuted {
                    v.push(certify(s, Damping::None, law)?);
                }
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

/// Runs a plan into `out`: CSVs (every `csv_every`-th row), `figures/<name>.svg`,
/// `summary.json`, `certificates/<system>[-iida][-damping-none].json`, `report.md`; with
/// `with_swingup` also the swing-up section ([`swingup::run`]: the shipped swing-up scenarios
/// and the real loop's certificates). `done` is called after each run with its name (from
/// rayon's threads; for a progress bar).
pub fn reproduce(
    plan: &[Prepared],
    out: &Path,
    csv_every: usize,
    with_swingup: bool,
    done: &(dyn Fn(&str) + Sync),
) -> Result<Output> {
    create_dir(&out.join("figures"))?;
    let jobs: Vec<(usize, &Case)> = plan
        .iter()
        .enumerate()
        .flat_map(|(vi, v)| v.scenario.cases.iter().map(move |c| (vi, c)))
        .collect();
    // Each job simulates and writes its CSV, so that the writing overlaps the other runs.
    let results: Vec<Result<(Trajectory, String, PathBuf)>> = jobs
        .par_iter()
        .map(|&(vi, case)| {
            let v = &plan[vi];
            let r = run_variant_case(v, case)
                .map_err(Error::from)
                .and_then(|t| {
                    let name = v.csv_name(case.number);
                    let path = write_csv(out, &name, &t, csv_every)?;
                    Ok((t, name, path))
                });
            done(&format!("{} case {}", v.name, case.number));
            r
        })
        .collect();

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
    let certs = certificates(plan)?;
    let dir = out.join("certificates");
    create_dir(&dir)?;
    for c in &certs {
        let name = format!("{}.json", certificate_stem(c));
        write_file(&dir.join(&name), &crate::verify::json(c)?)?;
    }
    let mut md = report::render(plan, &summaries, &certs, CERTIFY_RESIDUAL_BOXES);
    let mut figs = figs;
    let mut csvs = csvs;
    if with_swingup {
        let sw = swingup::run(out, csv_every)?;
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
