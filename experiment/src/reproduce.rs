//! What `idapbc reproduce` runs: every (scenario, case) of a plan, each system's certificates
//! over the whole domain, and the swing-up section's runs, regions and measured basins. The
//! report crate formats and writes what these return.
//!
//! Every (prepared scenario, case) is an independent job; jobs run in parallel (rayon) and
//! results are put back in their order, so the output is the same whatever the scheduling.

use std::collections::BTreeMap;
use std::sync::Arc;

use idapbc_verify::certify::{Certificate, Damping, Law, Options, Status};
use idapbc_verify::RealLoop;
use rayon::prelude::*;

use crate::region::{measure_basin, Basin};
use crate::swingup::{self, CaseRun};
use crate::{
    run_variant_case, Case, ControllerParams, Error, Prepared, Result, System, Trajectory, SYSTEMS,
};

/// The residuals' bound of the certificates that `reproduce` runs, in boxes per residual (the
/// closed-loop checks run in full). `idapbc verify --certify` bounds them further by default.
pub const CERTIFY_RESIDUAL_BOXES: u64 = 1000;

/// The bisection steps and the run length of each swing-up region's measured basin.
const BASIN_STEPS: u32 = 14;
const BASIN_SECONDS: f64 = 30.0;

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

/// Every case of every scenario of the plan: `[variant]` → case number → trajectory. `done`
/// is called after each run with its name (from rayon's threads; for a progress bar).
pub fn run_plan(
    plan: &[Prepared],
    done: &(dyn Fn(&str) + Sync),
) -> Result<Vec<BTreeMap<u32, Trajectory>>> {
    let jobs: Vec<(usize, &Case)> = plan
        .iter()
        .enumerate()
        .flat_map(|(vi, v)| v.scenario.cases.iter().map(move |c| (vi, c)))
        .collect();
    let results: Vec<Result<Trajectory>> = jobs
        .par_iter()
        .map(|&(vi, case)| {
            let v = &plan[vi];
            let r = run_variant_case(v, case);
            done(&format!("{} case {}", v.name, case.number));
            r
        })
        .collect();
    let mut trajs: Vec<BTreeMap<u32, Trajectory>> = plan.iter().map(|_| BTreeMap::new()).collect();
    for (&(vi, case), r) in jobs.iter().zip(results) {
        trajs[vi].insert(case.number, r?);
    }
    Ok(trajs)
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
        let m = s.graphs();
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

/// One region of the swing-up section: the real loop's certificate of a system at the
/// parameters a run used (or its model's defaults), and the basin the simulation measures.
#[derive(Debug)]
pub struct Region {
    pub system: &'static System,
    pub cert: Arc<RealLoop>,
    /// `None` where the certificate proved nothing to measure against.
    pub basin: Option<Basin>,
}

/// The swing-up section's runs: each shipped swing-up scenario with its cases' runs, and the
/// regions, in the order the section lists them.
#[derive(Debug)]
pub struct SwingUps {
    pub plan: Vec<Prepared>,
    /// `runs[i]`: every case of `plan[i]`, in its order.
    pub runs: Vec<Vec<CaseRun>>,
    pub regions: Vec<Region>,
}

/// Runs the swing-up section: the real loop's certificates first, in parallel (minutes each
/// where they end unknown at their time limit; the runs find them in [`swingup::real_loop`]'s
/// cache), then every case from hanging, then each region's measured basin.
pub fn swingups() -> Result<SwingUps> {
    let plan: Vec<Prepared> = swingup::shipped()?;
    // Each (system, parameters) once: every case's parameters, in the plan's order, then the
    // defaults of a system without a swing-up scenario.
    let mut wanted: Vec<ControllerParams> = Vec::new();
    for v in &plan {
        for c in &v.scenario.cases {
            if let Ok(p) = v.params(c) {
                if !wanted.contains(&p) {
                    wanted.push(p);
                }
            }
        }
    }
    for s in SYSTEMS.iter() {
        if !wanted.iter().any(|w| std::ptr::eq(w.system(), s)) {
            // A system with no swing-up scenario is certified at its model's defaults.
            wanted.push(s.default_params()?);
        }
    }
    let certs: Vec<Arc<RealLoop>> = wanted
        .par_iter()
        .map(swingup::real_loop)
        .collect::<Result<_>>()?;
    let runs: Vec<Vec<CaseRun>> = plan.iter().map(swingup::run_all).collect();
    let mut regions = Vec::with_capacity(wanted.len());
    for (params, cert) in wanted.into_iter().zip(certs) {
        let system = params.system();
        let basin = measure_basin(system, &cert, BASIN_STEPS, BASIN_SECONDS)?;
        regions.push(Region {
            system,
            cert,
            basin,
        });
    }
    Ok(SwingUps {
        plan,
        runs,
        regions,
    })
}

/// Everything a reproduce runs, for `idapbc_report::reproduce::write`.
#[derive(Debug)]
pub struct Reproduced {
    /// `trajs[i]`: every case of the plan's `i`-th scenario, by number.
    pub trajs: Vec<BTreeMap<u32, Trajectory>>,
    /// [`certificates`] of the plan's systems.
    pub certificates: Vec<Certificate>,
    /// The swing-up section, when asked for.
    pub swingups: Option<SwingUps>,
}

/// Runs a plan ([`run_plan`], `done` after each run), its systems' [`certificates`] and, with
/// `with_swingup`, the swing-up section ([`swingups`]).
pub fn reproduce(
    plan: &[Prepared],
    with_swingup: bool,
    done: &(dyn Fn(&str) + Sync),
) -> Result<Reproduced> {
    let trajs = run_plan(plan, done)?;
    let certificates = certificates(plan)?;
    let swingups = if with_swingup {
        Some(swingups()?)
    } else {
        None
    };
    Ok(Reproduced {
        trajs,
        certificates,
        swingups,
    })
}
