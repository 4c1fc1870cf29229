//! Finding scenarios (shipped ones are embedded in the binary), and running their cases:
//! the generated controller on the independent plant, continuous or sampled, in parallel.

use std::collections::BTreeMap;
use std::path::Path;

use rayon::prelude::*;

use crate::error::{Error, Result};
use crate::params::ControllerParams;
use crate::scenario::{Case, Scenario};
use crate::sim::{simulate_continuous, simulate_sampled, ControlMode, SimConfig};
use crate::system::System;
use crate::trajectory::Trajectory;

/// The shipped scenario files, `(path under scenarios/, contents)`, sorted by path; embedded
/// at build time by `build.rs`, so an installed `idapbc` needs no source tree.
pub static SHIPPED: &[(&str, &str)] = include!(concat!(env!("OUT_DIR"), "/shipped.rs"));

/// The name of a shipped scenario: its file stem.
fn stem(path: &str) -> &str {
    let file = path.rsplit('/').next().unwrap_or(path);
    file.strip_suffix(".toml").unwrap_or(file)
}

/// The shipped scenario names, in registry order of their systems, then by name.
pub fn shipped_names() -> Vec<&'static str> {
    let mut v: Vec<(usize, &str)> = SHIPPED
        .iter()
        .map(|(p, _)| {
            let system = p.split('/').next().unwrap_or("");
            let order = crate::system::SYSTEMS
                .iter()
                .position(|s| s.name == system)
                .unwrap_or(usize::MAX);
            (order, stem(p))
        })
        .collect();
    v.sort();
    v.into_iter().map(|(_, n)| n).collect()
}

/// What to say about the `.toml` files directly in `dir`: `: give one of its .toml files (…)`,
/// or that it holds none.
fn tomls_in(dir: &Path) -> String {
    let mut names: Vec<String> = std::fs::read_dir(dir)
        .map(|entries| {
            entries
                .filter_map(|e| e.ok())
                .map(|e| e.file_name().to_string_lossy().into_owned())
                .filter(|n| n.ends_with(".toml"))
                .collect()
        })
        .unwrap_or_default();
    names.sort();
    if names.is_empty() {
        ", and it holds no .toml file".to_string()
    } else {
        format!(": give one of its .toml files ({})", names.join(", "))
    }
}

/// A scenario argument: an existing file, or anything with a `/` or `.toml`, is a path;
/// a directory is refused as one (unless its name is a shipped scenario's and it has no `/`);
/// otherwise the name of a shipped scenario.
pub fn load_scenario(arg: &str) -> Result<Scenario> {
    if arg.trim().is_empty() {
        return Err(Error::EmptyScenarioName);
    }
    let as_path = Path::new(arg);
    let looks_like_path = arg.contains('/') || arg.contains('\\') || arg.ends_with(".toml");
    let shipped = SHIPPED.iter().find(|(p, _)| stem(p) == arg);
    if as_path.is_dir() && (looks_like_path || shipped.is_none()) {
        return Err(Error::ScenarioIsDirectory {
            path: arg.to_string(),
            hint: tomls_in(as_path),
        });
    }
    let sc = if as_path.is_file() || looks_like_path {
        if !as_path.is_file() {
            return Err(Error::NoScenarioFile(arg.to_string()));
        }
        Scenario::load(as_path).map_err(|cause| Error::ScenarioFile {
            what: format!("scenario {arg}"),
            cause: Box::new(cause),
        })?
    } else {
        let (path, text) = shipped.ok_or_else(|| Error::UnknownScenario {
            name: arg.to_string(),
            shipped: shipped_names().join(", "),
        })?;
        Scenario::from_shipped(path, text).map_err(|cause| Error::ScenarioFile {
            what: format!("shipped scenario scenarios/{path}"),
            cause: Box::new(cause),
        })?
    };
    check_name(&sc.name)?;
    Ok(sc)
}

/// Scenario names become file names: letters, digits, `-`, `_`, `.` only.
pub fn check_name(name: &str) -> Result<()> {
    let ok = !name.is_empty()
        && !name.starts_with('.')
        && name
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || matches!(c, '-' | '_' | '.'));
    if ok {
        Ok(())
    } else {
        Err(Error::BadName(name.to_string()))
    }
}

/// A scenario prepared to run: as written, or a variant of it with another actuator (EXP and
/// `exp-ideal`); its name in file names and tables, its system, and the simulation settings
/// every case shares.
#[derive(Clone, Debug)]
pub struct Prepared {
    /// `exp`, or `exp-ideal` for EXP with the actuator replaced.
    pub name: String,
    pub scenario: Scenario,
    pub system: &'static System,
    /// The scenario's description, and the actuator when it was replaced.
    pub description: String,
    pub config: SimConfig,
    /// The actuator, as a word: a preset name, or `custom (...)`.
    pub actuator: String,
    /// Each of the scenario's cases, with its controller parameters: resolved once, when
    /// the scenario is. Kept with the case it resolves, so that a variant whose cases are
    /// replaced (tune's fresh check) never reads another case's.
    resolved: Vec<(Case, ControllerParams)>,
}

impl Prepared {
    /// The scenario as written, or with its actuator replaced by the named preset.
    pub fn new(name: &str, scenario: Scenario, actuator: Option<&str>) -> Result<Self> {
        check_name(name)?;
        let system = scenario.system()?;
        let config =
            scenario
                .sim_config_with(None, actuator)
                .map_err(|cause| Error::ScenarioFile {
                    what: format!("scenario {}", scenario.name),
                    cause: Box::new(cause),
                })?;
        let own = scenario.actuator(None)?;
        let word = match actuator {
            Some(a) => a.to_string(),
            None => system
                .plant
                .actuator_names()
                .into_iter()
                .find(|n| system.plant.actuator(n) == Some(own))
                .map(str::to_string)
                .unwrap_or_else(|| {
                    let volts = |v: Option<f64>| v.map_or("none".to_string(), |v| format!("{v} V"));
                    format!(
                        "custom (v_max {}, v_dz {})",
                        volts(own.v_max),
                        volts(own.v_dz)
                    )
                }),
        };
        let mut description = scenario.description.clone();
        if config.actuator != own {
            description = format!("{description} [run with the {word} actuator instead]");
        }
        let nominal = scenario.nominal_params(&*config.plant)?;
        let resolved = scenario
            .cases
            .iter()
            .map(|c| {
                system
                    .controller_params(&nominal, &c.gains)
                    .map(|p| (c.clone(), p))
                    .map_err(|source| crate::ScenarioError::Gain {
                        name: scenario.name.clone(),
                        case: c.number,
                        source,
                    })
            })
            .collect::<std::result::Result<Vec<_>, _>>()?;
        Ok(Prepared {
            name: name.to_owned(),
            scenario,
            system,
            description,
            config,
            actuator: word,
            resolved,
        })
    }

    /// The scenario's own variant, then one per `[reproduce] actuators` entry.
    pub fn all_of(scenario: &Scenario) -> Result<Vec<Prepared>> {
        let mut v = vec![Prepared::new(
            &scenario.name.clone(),
            scenario.clone(),
            None,
        )?];
        for a in &scenario.reproduce.actuators {
            v.push(Prepared::new(
                &format!("{}-{a}", scenario.name),
                scenario.clone(),
                Some(a),
            )?);
        }
        Ok(v)
    }

    /// `<name>-case<N>.csv`.
    pub fn csv_name(&self, case: u32) -> String {
        format!("{}-case{case}.csv", self.name)
    }

    /// The case of that number, or an error listing the cases.
    pub fn case(&self, n: u32) -> Result<&Case> {
        self.scenario.case(n).ok_or_else(|| {
            let known: Vec<String> = self
                .scenario
                .cases
                .iter()
                .map(|c| c.number.to_string())
                .collect();
            Error::NoCase {
                scenario: self.scenario.name.clone(),
                case: n,
                known: known.join(", "),
            }
        })
    }

    /// The controller's parameters of a case: the case's gains, and the physical parameters
    /// of the controller's model (`[controller] model`, else the simulated plant). One of the
    /// scenario's own cases was resolved with the scenario; another (a tune candidate, with
    /// its own gains) is resolved now.
    pub fn params(&self, case: &Case) -> Result<ControllerParams> {
        if let Some((_, p)) = self.resolved.iter().find(|(c, _)| c == case) {
            return Ok(p.clone());
        }
        let nominal = self.scenario.nominal_params(&*self.config.plant)?;
        Ok(self.system.controller_params(&nominal, &case.gains)?)
    }
}

/// One case with the generated controller on `cfg`'s plant; the controller's parameters are
/// `params` (usually the nominal plant's and the case's gains). Continuous (the law inside
/// the ODE right-hand side) or sampled (the controller's own firmware step, forward-Euler ζ,
/// zero-order hold).
pub fn run_case(
    system: &System,
    cfg: &SimConfig,
    params: &ControllerParams,
    config: controller::Config<f64>,
) -> Result<Trajectory> {
    let mut law = system.law(params, config)?;
    let traj = match cfg.mode {
        ControlMode::Continuous => simulate_continuous(cfg, &mut law),
        ControlMode::Sampled { .. } => simulate_sampled(cfg, &mut law),
    };
    Ok(traj?)
}

/// One case of a variant, with its own parameters and the scenario's `[controller]` settings.
pub fn run_variant_case(v: &Prepared, case: &Case) -> Result<Trajectory> {
    let params = v.params(case)?;
    let run = match &v.scenario.swingup {
        Some(spec) => crate::swingup::run_case(v, &params, spec.clone()).map(|(t, _)| t),
        None => run_case(v.system, &v.config, &params, v.scenario.controller.config()),
    };
    run.map_err(|e| Error::Run {
        variant: v.name.clone(),
        case: case.number,
        label: case.label.clone(),
        cause: Box::new(e),
    })
}

/// Runs the given cases of a variant, and the `compare_to` partners they need, in parallel
/// (rayon). Returns the trajectories by case number; `done` is called after each run.
pub fn run_variant(
    v: &Prepared,
    cases: &[u32],
    done: &(dyn Fn() + Sync),
) -> Result<BTreeMap<u32, Trajectory>> {
    let mut needed: Vec<u32> = cases.to_vec();
    for n in cases {
        if let Some(t) = v.case(*n)?.compare_to {
            if !needed.contains(&t) {
                needed.push(t);
            }
        }
    }
    let jobs: Vec<&Case> = needed.iter().map(|n| v.case(*n)).collect::<Result<_>>()?;
    let results: Vec<Result<Trajectory>> = jobs
        .par_iter()
        .map(|c| {
            let r = run_variant_case(v, c);
            done();
            r
        })
        .collect();
    let mut out = BTreeMap::new();
    for (n, r) in needed.iter().zip(results) {
        out.insert(*n, r?);
    }
    Ok(out)
}

/// The plan of `idapbc reproduce`: every shipped scenario whose `[reproduce]` table includes
/// it, each also with the actuators it lists ([`Prepared::all_of`]), checked as a set.
pub fn reproduce_plan() -> Result<Vec<Prepared>> {
    let mut plan: Vec<Prepared> = Vec::new();
    for name in shipped_names() {
        let sc = load_scenario(name)?;
        if sc.reproduce.include {
            plan.extend(Prepared::all_of(&sc)?);
        }
    }
    check_plan(&plan)?;
    Ok(plan)
}

/// The plan of `idapbc reproduce SCENARIO…`: each scenario (a shipped name or a TOML path, a
/// model file's scenario included) with its `[reproduce] actuators` variants, in the order
/// given. Refused if two have one name.
pub fn reproduce_plan_of(scenarios: &[String]) -> Result<Vec<Prepared>> {
    let mut plan: Vec<Prepared> = Vec::new();
    for arg in scenarios {
        let sc = load_scenario(arg)?;
        if plan.iter().any(|v| v.scenario.name == sc.name) {
            return Err(Error::PlanDuplicate { name: sc.name });
        }
        plan.extend(Prepared::all_of(&sc)?);
    }
    check_plan(&plan)?;
    Ok(plan)
}

/// The scenarios of a plan refer to each other rightly: each `[reproduce] side_by_side`
/// names a scenario of the plan, of the same system.
pub fn check_plan(plan: &[Prepared]) -> Result<()> {
    for v in plan {
        if let Some(other) = &v.scenario.reproduce.side_by_side {
            let err = |why| Error::SideBySide {
                scenario: v.name.clone(),
                partner: other.clone(),
                why,
            };
            let partner = plan
                .iter()
                .find(|w| &w.name == other)
                .ok_or_else(|| err("not a reproduced scenario"))?;
            if !std::ptr::eq(partner.system, v.system) {
                return Err(err("another system's"));
            }
        }
    }
    Ok(())
}
