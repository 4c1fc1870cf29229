//! `idapbc reproduce`: every case study of the paper (spec section 5), with CSVs, SVG figures
//! and `report.md`.
//!
//! EXP runs twice, with the rig actuator of its scenario file and with an ideal one (the
//! predictions of (21) and Remark 6 hold only for the latter). Every (scenario, case) is an
//! independent job; jobs run on up to two threads and results are put back in their order, so
//! the output is the same whatever the scheduling.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::{Context, Result};
use indicatif::{ProgressBar, ProgressStyle};
use plant::{Case, SimConfig, Trajectory};

use crate::figures::{self, Line};
use crate::report;
use crate::simulate_cmd::{self, ActuatorChoice, Summary, Variant};

/// The paper's scenarios, in the report's order.
pub const SCENARIOS: [&str; 5] = ["cs1", "cs2", "cs3", "cs4", "exp"];

/// The default plan: `scenarios/cs1..cs4.toml` and `exp.toml`, EXP with both actuators.
pub fn default_plan() -> Result<Vec<Variant>> {
    let mut plan = Vec::new();
    for name in SCENARIOS {
        let sc = simulate_cmd::load_scenario(name)?;
        let own = sc.actuator.actuator();
        let base = Variant::new(&sc.name.clone(), sc.clone(), None)?;
        plan.push(base);
        if name == "exp" {
            // The other actuator(s): the paper's rig, and the ideal one of the predictions.
            for choice in [ActuatorChoice::Rig, ActuatorChoice::Ideal] {
                if own != choice.actuator() && !(choice == ActuatorChoice::Ideal && own.is_ideal())
                {
                    let vname = format!("{}-{}", sc.name, choice.name());
                    plan.push(Variant::new(&vname, sc.clone(), Some(choice))?);
                }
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
}

/// One run of a plan's case: which variant, which case.
struct Job<'a> {
    variant: usize,
    config: &'a SimConfig,
    case: &'a Case,
}

/// The colours and dash of the lines of a scenario: a case and the `compare_to` partner it is
/// measured against share a colour, the partner dashed.
pub fn lines<'a>(v: &Variant, trajs: &'a BTreeMap<u32, Trajectory>) -> Vec<Line<'a>> {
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

/// Runs a plan into `out`: CSVs, `figures/<variant>.svg`, `summary.json`, `report.md`.
pub fn reproduce(plan: &[Variant], out: &Path, progress: bool) -> Result<Output> {
    std::fs::create_dir_all(out.join("figures"))
        .with_context(|| format!("cannot create {}", out.join("figures").display()))?;
    let mut jobs: Vec<Job> = Vec::new();
    for (vi, v) in plan.iter().enumerate() {
        for case in &v.scenario.cases {
            jobs.push(Job {
                variant: vi,
                config: &v.config,
                case,
            });
        }
    }
    // Longest runs first, for a better split over the threads (the results keep their order).
    let mut order: Vec<usize> = (0..jobs.len()).collect();
    order.sort_by(|&a, &b| jobs[b].config.duration.total_cmp(&jobs[a].config.duration));

    let bar = if progress {
        ProgressBar::new(order.len() as u64)
    } else {
        ProgressBar::hidden()
    };
    bar.set_style(
        ProgressStyle::with_template("{elapsed_precise} [{bar:40}] {pos}/{len} {msg}")
            .unwrap_or_else(|_| ProgressStyle::default_bar())
            .progress_chars("=> "),
    );
    let threads = simulate_cmd::default_threads();
    // Each job simulates and writes its CSV, so that the writing overlaps the other runs.
    let results = simulate_cmd::parallel_map(order.len(), threads, &|k| {
        let job = &jobs[order[k]];
        let v = &plan[job.variant];
        let r = simulate_cmd::run_case(job.config, job.case)
            .and_then(|t| {
                let name = v.csv_name(job.case.number);
                let path = simulate_cmd::write_csv(out, &name, &t)?;
                Ok((t, name, path))
            })
            .with_context(|| format!("scenario {}", v.name));
        bar.set_message(format!("{} case {}", v.name, job.case.number));
        bar.inc(1);
        r
    });
    bar.finish_and_clear();

    let mut trajs: Vec<BTreeMap<u32, Trajectory>> = plan.iter().map(|_| BTreeMap::new()).collect();
    let mut names: Vec<BTreeMap<u32, String>> = plan.iter().map(|_| BTreeMap::new()).collect();
    let mut csvs = Vec::new();
    for (k, r) in order.iter().zip(results) {
        let job = &jobs[*k];
        let (t, name, path) = r?;
        trajs[job.variant].insert(job.case.number, t);
        names[job.variant].insert(job.case.number, name);
        csvs.push(path);
    }
    csvs.sort();

    let figs: Vec<PathBuf> = simulate_cmd::parallel_map(plan.len(), threads, &|i| {
        let v = &plan[i];
        let fig = out.join("figures").join(format!("{}.svg", v.name));
        let title = format!("{}: {}", v.name, v.description);
        figures::scenario_figure(&fig, &title, &lines(v, &trajs[i]))
            .with_context(|| format!("figure of {}", v.name))?;
        Ok::<_, anyhow::Error>(fig)
    })
    .into_iter()
    .collect::<Result<_>>()?;
    let mut summaries = Vec::new();
    for (i, v) in plan.iter().enumerate() {
        let cases: Vec<u32> = v.scenario.cases.iter().map(|c| c.number).collect();
        summaries.push(simulate_cmd::summary(v, &cases, &trajs[i], &|n| {
            names[i].get(&n).cloned()
        })?);
    }
    let json =
        serde_json::to_string_pretty(&summaries).context("cannot serialise the summaries")?;
    let json_path = out.join("summary.json");
    std::fs::write(&json_path, json)
        .with_context(|| format!("cannot write {}", json_path.display()))?;
    let md = report::render(plan, &summaries);
    let report = out.join("report.md");
    std::fs::write(&report, md).with_context(|| format!("cannot write {}", report.display()))?;
    Ok(Output {
        report,
        figures: figs,
        csvs,
        summaries,
    })
}

/// The `idapbc reproduce` command.
pub fn run(out: &Path) -> Result<()> {
    let plan = default_plan()?;
    let t0 = Instant::now();
    let o = reproduce(&plan, out, true)?;
    simulate_cmd::print_out(&format!(
        "idapbc reproduce: {} scenario variants, {} runs in {:.2} s: {} CSVs, {} figures, {}\n",
        plan.len(),
        o.csvs.len(),
        t0.elapsed().as_secs_f64(),
        o.csvs.len(),
        o.figures.len(),
        o.report.display()
    ))
}
