//! `idapbc simulate`: one scenario (all its cases, or one), the generated controller on the
//! independent plant, a CSV per case and a summary (spec section 5 and its metrics).
//!
//! Also the shared machinery of `idapbc reproduce`: resolving scenario names, running cases
//! (on up to two threads, results in case order whatever the scheduling), and the metrics.

use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Mutex;

use anyhow::{anyhow, bail, Context, Result};
use plant::metrics::{self, MetricError};
use plant::{Actuator, Case, ControlMode, Disturbance, Scenario, SimConfig, Trajectory};
use serde::Serialize;

use crate::glue::{params_for, GeneratedLaw};

/// `--actuator`: replaces the scenario's actuator preset.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum ActuatorChoice {
    /// No saturation, no dead zone: the predictions of (21) and Remark 6 hold.
    Ideal,
    /// The paper's rig: 12 V supply, 2 V dead zone (spec section 5).
    Rig,
}

impl ActuatorChoice {
    pub fn actuator(self) -> Actuator {
        match self {
            ActuatorChoice::Ideal => Actuator::ideal(),
            ActuatorChoice::Rig => Actuator::rig(),
        }
    }

    pub fn name(self) -> &'static str {
        match self {
            ActuatorChoice::Ideal => "ideal",
            ActuatorChoice::Rig => "rig",
        }
    }
}

/// `--format`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, clap::ValueEnum)]
pub enum Format {
    /// A table, then the JSON summary.
    #[default]
    Text,
    /// The JSON summary only.
    Json,
}

/// The workspace root (where `scenarios/` lives): this crate's parent directory.
pub fn workspace_root() -> PathBuf {
    let manifest = Path::new(env!("CARGO_MANIFEST_DIR"));
    manifest
        .parent()
        .map(Path::to_owned)
        .unwrap_or_else(|| manifest.join(".."))
}

/// Writes `text` to standard output; a closed pipe (`| head`) is not an error.
pub fn print_out(text: &str) -> Result<()> {
    use std::io::Write;
    let mut out = std::io::stdout().lock();
    match out.write_all(text.as_bytes()).and_then(|()| out.flush()) {
        Err(e) if e.kind() == std::io::ErrorKind::BrokenPipe => Ok(()),
        r => r.context("cannot write to standard output"),
    }
}

/// A scenario argument: an existing file or anything with a `/` or `.toml` is a path, used as
/// is; otherwise a name, `scenarios/<name>.toml` of the workspace, else of the current directory.
pub fn resolve_scenario(arg: &str) -> Result<PathBuf> {
    if arg.trim().is_empty() {
        bail!("empty scenario name");
    }
    let as_path = Path::new(arg);
    if as_path.is_file() || arg.contains('/') || arg.contains('\\') || arg.ends_with(".toml") {
        if !as_path.is_file() {
            bail!("scenario file {arg} does not exist");
        }
        return Ok(as_path.to_owned());
    }
    let file = format!("{arg}.toml");
    let candidates = [
        workspace_root().join("scenarios").join(&file),
        PathBuf::from("scenarios").join(&file),
    ];
    if let Some(found) = candidates.iter().find(|p| p.is_file()) {
        return Ok(found.clone());
    }
    let known = known_scenarios();
    bail!(
        "no scenario named `{arg}` (looked for {}); known scenarios: {}",
        candidates
            .iter()
            .map(|p| p.display().to_string())
            .collect::<Vec<_>>()
            .join(" and "),
        if known.is_empty() {
            "none found".to_string()
        } else {
            known.join(", ")
        }
    )
}

/// The names of `scenarios/*.toml` in the workspace, sorted.
pub fn known_scenarios() -> Vec<String> {
    let mut names: Vec<String> = std::fs::read_dir(workspace_root().join("scenarios"))
        .into_iter()
        .flatten()
        .flatten()
        .filter_map(|e| {
            let p = e.path();
            (p.extension()? == "toml")
                .then(|| p.file_stem()?.to_str().map(str::to_owned))
                .flatten()
        })
        .collect();
    names.sort();
    names
}

/// Loads and validates a scenario by name or path.
pub fn load_scenario(arg: &str) -> Result<Scenario> {
    let path = resolve_scenario(arg)?;
    let sc = Scenario::load(&path).with_context(|| format!("scenario {}", path.display()))?;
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
        bail!("scenario name {name:?} cannot be used in a file name (letters, digits, '-', '_', '.' only)")
    }
}

/// A scenario ready to run: its name in file names and tables, and the simulation settings.
#[derive(Clone, Debug)]
pub struct Variant {
    /// `exp`, or `exp-ideal` for EXP with the actuator replaced.
    pub name: String,
    pub scenario: Scenario,
    /// The scenario's description, and the actuator when it was replaced.
    pub description: String,
    pub config: SimConfig,
    /// The actuator, as a word: `ideal`, `rig`, or `custom (...)`.
    pub actuator: String,
}

/// A word for an actuator.
pub fn actuator_name(a: &Actuator) -> String {
    if a.is_ideal() {
        "ideal".into()
    } else if *a == Actuator::rig() {
        "rig".into()
    } else {
        format!("custom (v_max {:?}, v_dz {:?})", a.v_max, a.v_dz)
    }
}

impl Variant {
    /// The scenario as written, or with its actuator replaced.
    pub fn new(name: &str, scenario: Scenario, actuator: Option<ActuatorChoice>) -> Result<Self> {
        check_name(name)?;
        let mut config = scenario
            .sim_config()
            .with_context(|| format!("scenario {}: settings", scenario.name))?;
        if let Some(a) = actuator {
            config.actuator = a.actuator();
            config.validate().with_context(|| {
                format!(
                    "scenario {} with the {} actuator (--actuator {})",
                    scenario.name,
                    a.name(),
                    a.name()
                )
            })?;
        }
        let actuator = actuator_name(&config.actuator);
        let mut description = scenario.description.clone();
        if config.actuator != scenario.actuator.actuator() {
            description = format!("{description} [run with the {actuator} actuator instead]");
        }
        Ok(Variant {
            name: name.to_owned(),
            scenario,
            description,
            config,
            actuator,
        })
    }

    /// `DIR/<name>-case<N>.csv`.
    pub fn csv_name(&self, case: u32) -> String {
        format!("{}-case{case}.csv", self.name)
    }
}

/// One case with the generated controller: continuous (the law inside the ODE right-hand side)
/// or sampled (the controller's own firmware step, forward-Euler ζ, zero-order hold).
pub fn run_case(config: &SimConfig, case: &Case) -> Result<Trajectory> {
    let mut law = GeneratedLaw::new(&config.params, case, controller::Config::default())?;
    let traj = match config.mode {
        ControlMode::Continuous => plant::simulate_continuous(config, &mut law),
        ControlMode::Sampled { .. } => plant::simulate_sampled(config, &mut law),
    };
    traj.with_context(|| format!("case {} ({}): simulation failed", case.number, case.label))
}

/// `f(0), …, f(n − 1)` on up to `threads` threads (at least 1). The results come back in index
/// order, so the output does not depend on the scheduling.
pub fn parallel_map<T: Send>(n: usize, threads: usize, f: &(dyn Fn(usize) -> T + Sync)) -> Vec<T> {
    let next = AtomicUsize::new(0);
    let results: Mutex<Vec<Option<T>>> = Mutex::new((0..n).map(|_| None).collect());
    let threads = threads.clamp(1, n.max(1));
    std::thread::scope(|s| {
        for _ in 0..threads {
            s.spawn(|| loop {
                let i = next.fetch_add(1, Ordering::Relaxed);
                if i >= n {
                    break;
                }
                let r = f(i);
                match results.lock() {
                    Ok(mut v) => v[i] = Some(r),
                    Err(p) => p.into_inner()[i] = Some(r),
                }
            });
        }
    });
    let v = results.into_inner().unwrap_or_else(|p| p.into_inner());
    // Every index below n was taken by exactly one thread, and a panicking `f` propagates out of
    // `scope`, so every slot is filled here.
    v.into_iter().flatten().collect()
}

/// Runs `jobs` with [`run_case`] on up to `threads` threads; results in job order. `done(i)`
/// is called after job `i` (for a progress bar).
pub fn run_jobs(
    jobs: &[(&SimConfig, &Case)],
    threads: usize,
    done: &(dyn Fn(usize) + Sync),
) -> Vec<Result<Trajectory>> {
    parallel_map(jobs.len(), threads, &|i| {
        let (cfg, case) = jobs[i];
        let r = run_case(cfg, case);
        done(i);
        r
    })
}

/// Threads for independent runs: the machine's cores, at most 2 (CI has 2).
pub fn default_threads() -> usize {
    std::thread::available_parallelism()
        .map(|n| n.get())
        .unwrap_or(1)
        .min(2)
}

/// Runs the given cases of a variant, and the `compare_to` partners they need. Returns the
/// trajectories by case number.
pub fn run_variant(
    v: &Variant,
    cases: &[u32],
    threads: usize,
    done: &(dyn Fn(usize) + Sync),
) -> Result<BTreeMap<u32, Trajectory>> {
    let mut needed: Vec<u32> = cases.to_vec();
    for n in cases {
        if let Some(t) = v.scenario.case(*n).and_then(|c| c.compare_to) {
            if !needed.contains(&t) {
                needed.push(t);
            }
        }
    }
    let mut jobs = Vec::new();
    for n in &needed {
        let case = v
            .scenario
            .case(*n)
            .ok_or_else(|| no_such_case(&v.scenario, *n))?;
        jobs.push((&v.config, case));
    }
    let results = run_jobs(&jobs, threads, done);
    let mut out = BTreeMap::new();
    for (n, r) in needed.iter().zip(results) {
        out.insert(*n, r.with_context(|| format!("scenario {}", v.name))?);
    }
    Ok(out)
}

fn no_such_case(sc: &Scenario, n: u32) -> anyhow::Error {
    let known: Vec<String> = sc.cases.iter().map(|c| c.number.to_string()).collect();
    anyhow!(
        "scenario {} has no case {n}; its cases are {}",
        sc.name,
        known.join(", ")
    )
}

/// A metric's value, or why it is undefined (never a NaN). JSON: a number, or
/// `{"undefined": "why"}`.
#[derive(Clone, Debug, PartialEq, Serialize)]
#[serde(untagged)]
pub enum Num {
    Value(f64),
    Undefined { undefined: String },
}

impl Num {
    pub fn of(r: Result<f64, MetricError>) -> Num {
        match r {
            Ok(v) if v.is_finite() => Num::Value(v),
            Ok(v) => Num::Undefined {
                undefined: format!("non-finite result {v}"),
            },
            Err(e) => Num::Undefined {
                undefined: e.to_string(),
            },
        }
    }

    /// The value plus `dt`; an undefined value stays as it is.
    pub fn shifted(self, dt: f64) -> Num {
        match self {
            Num::Value(v) => Num::Value(v + dt),
            u => u,
        }
    }

    pub fn value(&self) -> Option<f64> {
        match self {
            Num::Value(v) => Some(*v),
            Num::Undefined { .. } => None,
        }
    }
}

/// The values at `t = T`.
#[derive(Clone, Debug, Serialize)]
pub struct Finals {
    pub t: f64,
    pub x: f64,
    pub theta: f64,
    pub x_dot: f64,
    pub theta_dot: f64,
    pub zeta: f64,
    pub u1: f64,
    pub v: f64,
    pub d: f64,
}

/// NMAE and NRMSE of one signal against its reference.
#[derive(Clone, Debug, Serialize)]
pub struct SignalMetrics {
    pub signal: String,
    /// `"set point 0"` or `"case N"`.
    pub reference: String,
    pub nmae: Num,
    pub nrmse: Num,
}

/// Overshoot past the final value (see `plant::metrics::overshoot`).
#[derive(Clone, Debug, Serialize)]
pub struct OvershootOut {
    pub absolute: Num,
    pub fraction: Num,
}

/// The predictions of (21) and Remark 6 from the generated `predictions` function.
#[derive(Clone, Debug, Serialize)]
pub struct Predictions {
    /// The constant matched disturbance (a voltage offset v_d is d = −(kt/R) v_d).
    pub d: f64,
    /// x* of (21) for plain IDA-PBC; 0 for iIDA-PBC (Remark 6: x_p → 0).
    pub x: f64,
    pub theta: f64,
    /// ζ* = d/(c1 c3), only when c1 c3 > 0.
    pub zeta: Option<f64>,
    /// u* = g_d(0) d: u1 tends to it in every case.
    pub u1: f64,
}

/// The summary of one case.
#[derive(Clone, Debug, Serialize)]
pub struct CaseSummary {
    pub case: u32,
    pub label: String,
    pub gains: BTreeMap<&'static str, f64>,
    /// The CSV written, if any.
    pub csv: Option<String>,
    pub rows: usize,
    #[serde(rename = "final")]
    pub finals: Finals,
    /// Mean over the last `steady_state_window` seconds.
    pub steady_state: BTreeMap<String, Num>,
    pub steady_state_window: f64,
    pub metrics: Vec<SignalMetrics>,
    /// Of the initial transient (up to the disturbance onset, if any): into the band
    /// `settling_band` × (largest deviation) around the steady state before the onset.
    pub settling_time: BTreeMap<String, Num>,
    /// The same for the response to the disturbance, in seconds after its onset.
    pub settling_after_disturbance: Option<BTreeMap<String, Num>>,
    /// Of the initial transient, past its steady state, away from the initial value.
    pub overshoot: BTreeMap<String, OvershootOut>,
    /// max |v| of the commanded voltage, and of the motor voltage after the actuator.
    pub max_abs_v: f64,
    pub max_abs_v_motor: f64,
    /// (max − min)/2 over the last `oscillation_window` seconds, if the scenario asks.
    pub oscillation_amplitude: Option<BTreeMap<String, Num>>,
    pub predictions: Option<Predictions>,
}

/// The summary of a run of a scenario.
#[derive(Clone, Debug, Serialize)]
pub struct Summary {
    pub scenario: String,
    pub description: String,
    pub actuator: String,
    pub control: String,
    pub duration: f64,
    pub cases: Vec<CaseSummary>,
}

fn col<'a>(t: &'a Trajectory, name: &str) -> Result<&'a [f64]> {
    t.column(name)
        .ok_or_else(|| anyhow!("internal: no trajectory column {name}"))
}

/// The constant matched disturbance of a scenario, if it has one (step or voltage offset).
pub fn constant_d(v: &Variant) -> Result<Option<f64>> {
    Ok(match v.config.disturbance {
        Disturbance::Step { d, .. } => Some(d),
        Disturbance::VoltageOffset { v_d, .. } => Some(v.config.plant()?.voltage_offset_to_d(v_d)),
        Disturbance::None | Disturbance::Sine { .. } => None,
    })
}

/// The predicted equilibrium of a case under a constant `d`, from the generated code.
pub fn predictions(v: &Variant, case: &Case, d: f64) -> Predictions {
    let model = controller::model::f64::Model::new(&params_for(&v.config.params, case));
    let p = model.predictions(d);
    let integral = case.c1 * case.c3 > 0.0;
    Predictions {
        d,
        x: if case.is_plain_ida_pbc() {
            p.x_star
        } else {
            0.0
        },
        theta: 0.0,
        zeta: integral.then_some(p.zeta_star),
        u1: p.u_star,
    }
}

/// A settling time within the last `window` of the segment only means the signal happened to be
/// in the band at the end (an oscillation): not settled.
fn settled(ts: Result<f64, MetricError>, t: &[f64], window: f64) -> Num {
    match (ts, t.last()) {
        (Ok(ts), Some(&end)) if ts > end - window => Num::Undefined {
            undefined: format!(
                "not settled: in the band only from t = {ts} s, within the last {window} s"
            ),
        },
        (r, _) => Num::of(r),
    }
}

fn max_abs(y: &[f64]) -> f64 {
    y.iter().fold(0.0f64, |m, v| m.max(v.abs()))
}

/// The metrics of one case; `reference` is the trajectory of its `compare_to` partner.
pub fn summarize(
    v: &Variant,
    case: &Case,
    traj: &Trajectory,
    reference: Option<&Trajectory>,
    csv: Option<String>,
) -> Result<CaseSummary> {
    let n = traj.len();
    if n == 0 {
        bail!("case {}: empty trajectory", case.number);
    }
    let last = n - 1;
    let finals = Finals {
        t: traj.t[last],
        x: traj.x[last],
        theta: traj.theta[last],
        x_dot: traj.x_dot[last],
        theta_dot: traj.theta_dot[last],
        zeta: traj.zeta[last],
        u1: traj.u1[last],
        v: traj.v[last],
        d: traj.d[last],
    };
    let m = &v.scenario.metrics;
    let t = &traj.t;
    let mut steady_state = BTreeMap::new();
    for s in ["x", "theta", "zeta", "u1", "v"] {
        steady_state.insert(
            s.to_string(),
            Num::of(metrics::steady_state(
                t,
                col(traj, s)?,
                m.steady_state_window,
            )),
        );
    }
    // Against the partner when there is one (CS3); otherwise only x and θ, whose set point is
    // the paper's 0 (ζ and u1 settle at ζ*, u*, not at 0).
    let mut sm = Vec::new();
    let signals: Vec<&str> = match reference {
        Some(_) => m
            .signals
            .iter()
            .map(String::as_str)
            .filter(|s| *s != "t")
            .collect(),
        None => ["x", "theta"].into_iter().collect(),
    };
    for s in signals {
        let y = col(traj, s)?;
        let (reference_name, nmae, nrmse) = match reference {
            Some(r) => {
                let yr = col(r, s)?;
                (
                    format!("case {}", case.compare_to.unwrap_or(0)),
                    metrics::nmae(y, yr),
                    metrics::nrmse(y, yr),
                )
            }
            None => (
                "set point 0".to_string(),
                metrics::nmae_setpoint(y, 0.0),
                metrics::nrmse_setpoint(y, 0.0),
            ),
        };
        sm.push(SignalMetrics {
            signal: s.into(),
            reference: reference_name,
            nmae: Num::of(nmae),
            nrmse: Num::of(nrmse),
        });
    }
    // Settling and overshoot of the initial transient: up to the disturbance onset if there is
    // one inside the run (else the whole run), against the mean over the window before it; and
    // the settling after the onset, counted from the onset.
    let onset = v
        .config
        .disturbance
        .onset()
        .filter(|&t0| t0 > 0.0 && t0 < v.config.duration);
    let split = onset
        .map(|t0| t.partition_point(|&ti| ti < t0))
        .unwrap_or(n);
    let mut settling_time = BTreeMap::new();
    let mut settling_after = BTreeMap::new();
    let mut overshoot = BTreeMap::new();
    for s in ["x", "theta"] {
        let y = col(traj, s)?;
        let (t_a, y_a) = (&t[..split], &y[..split]);
        let ss = metrics::steady_state(t_a, y_a, m.steady_state_window);
        let ts = ss
            .clone()
            .and_then(|f| metrics::settling_time(t_a, y_a, f, m.settling_band));
        settling_time.insert(s.to_string(), settled(ts, t_a, m.steady_state_window));
        let os = ss.and_then(|f| metrics::overshoot(y_a, f));
        overshoot.insert(
            s.to_string(),
            OvershootOut {
                absolute: Num::of(os.clone().map(|o| o.absolute)),
                fraction: Num::of(os.map(|o| o.fraction)),
            },
        );
        if let Some(t0) = onset {
            let (t_b, y_b) = (&t[split..], &y[split..]);
            let ts = metrics::steady_state(t_b, y_b, m.steady_state_window)
                .and_then(|f| metrics::settling_time(t_b, y_b, f, m.settling_band));
            settling_after.insert(
                s.to_string(),
                settled(ts, t_b, m.steady_state_window).shifted(-t0),
            );
        }
    }
    let oscillation_amplitude = match m.oscillation_window {
        Some(w) => {
            let mut a = BTreeMap::new();
            for s in ["x", "theta", "zeta", "u1"] {
                a.insert(
                    s.to_string(),
                    Num::of(metrics::oscillation_amplitude(t, col(traj, s)?, w)),
                );
            }
            Some(a)
        }
        None => None,
    };
    let predictions = constant_d(v)?.map(|d| predictions(v, case, d));
    let gains = BTreeMap::from([
        ("k", case.k),
        ("P", case.P),
        ("K_v", case.K_v),
        ("K_v_hat", case.K_v_hat),
        ("c1", case.c1),
        ("c2", case.c2),
        ("c3", case.c3),
    ]);
    Ok(CaseSummary {
        case: case.number,
        label: case.label.clone(),
        gains,
        csv,
        rows: n,
        finals,
        steady_state,
        steady_state_window: m.steady_state_window,
        metrics: sm,
        settling_time,
        settling_after_disturbance: onset.map(|_| settling_after),
        overshoot,
        max_abs_v: max_abs(&traj.v),
        max_abs_v_motor: max_abs(&traj.v_motor),
        oscillation_amplitude,
        predictions,
    })
}

/// The summary of the given cases of a variant from their trajectories (and partners').
pub fn summary(
    v: &Variant,
    cases: &[u32],
    trajs: &BTreeMap<u32, Trajectory>,
    csv: &dyn Fn(u32) -> Option<String>,
) -> Result<Summary> {
    let mut out = Vec::new();
    for n in cases {
        let case = v
            .scenario
            .case(*n)
            .ok_or_else(|| no_such_case(&v.scenario, *n))?;
        let traj = trajs
            .get(n)
            .ok_or_else(|| anyhow!("internal: case {n} was not run"))?;
        let reference = match case.compare_to {
            Some(r) => Some(
                trajs
                    .get(&r)
                    .ok_or_else(|| anyhow!("internal: partner case {r} was not run"))?,
            ),
            None => None,
        };
        out.push(summarize(v, case, traj, reference, csv(*n))?);
    }
    Ok(Summary {
        scenario: v.name.clone(),
        description: v.description.clone(),
        actuator: v.actuator.clone(),
        control: match v.config.mode {
            ControlMode::Continuous => "continuous".into(),
            ControlMode::Sampled { fs } => format!("sampled at {fs} Hz"),
        },
        duration: v.config.duration,
        cases: out,
    })
}

/// A number for a table: 4 significant digits, scientific when very small or large.
pub fn fmt(v: f64) -> String {
    let a = v.abs();
    if v == 0.0 {
        "0".into()
    } else if !(1e-3..1e5).contains(&a) {
        format!("{v:.3e}")
    } else {
        let digits = (3 - a.log10().floor() as i32).clamp(0, 6) as usize;
        let s = format!("{v:.digits$}");
        // 9.99996 rounds up to 10.000: one digit fewer then.
        match s.trim_start_matches('-').split('.').next() {
            Some(int) if int.len() + digits > 4 && digits > 0 && int != "0" => {
                let d = digits - 1;
                format!("{v:.d$}")
            }
            _ => s,
        }
    }
}

/// A metric for a table: the number, or `—` when undefined.
pub fn fmt_num(n: &Num) -> String {
    n.value().map(fmt).unwrap_or_else(|| "—".into())
}

/// The human-readable table of a summary.
pub fn table(s: &Summary) -> String {
    let mut o = String::new();
    let _ = writeln!(
        o,
        "{}: {} ({} actuator, {} control, {} s)",
        s.scenario, s.description, s.actuator, s.control, s.duration
    );
    let _ = writeln!(
        o,
        "{:>4}  {:<36} {:>10} {:>10} {:>10} {:>10} {:>9} {:>9} {:>9} {:>9} {:>9} {:>9}",
        "case",
        "label",
        "x(T) m",
        "θ(T) rad",
        "ζ(T)",
        "u1(T)",
        "NMAE x",
        "NRMSE x",
        "NMAE θ",
        "NRMSE θ",
        "ts x s",
        "max|v| V"
    );
    for c in &s.cases {
        let metric = |sig: &str, f: fn(&SignalMetrics) -> &Num| {
            c.metrics
                .iter()
                .find(|m| m.signal == sig)
                .map(|m| fmt_num(f(m)))
                .unwrap_or_else(|| "—".into())
        };
        let label: String = c.label.chars().take(36).collect();
        let _ = writeln!(
            o,
            "{:>4}  {:<36} {:>10} {:>10} {:>10} {:>10} {:>9} {:>9} {:>9} {:>9} {:>9} {:>9}",
            c.case,
            label,
            fmt(c.finals.x),
            fmt(c.finals.theta),
            fmt(c.finals.zeta),
            fmt(c.finals.u1),
            metric("x", |m| &m.nmae),
            metric("x", |m| &m.nrmse),
            metric("theta", |m| &m.nmae),
            metric("theta", |m| &m.nrmse),
            c.settling_time.get("x").map(fmt_num).unwrap_or_default(),
            fmt(c.max_abs_v),
        );
    }
    let refs: Vec<String> = s
        .cases
        .iter()
        .filter_map(|c| {
            c.metrics
                .first()
                .filter(|m| m.reference != "set point 0")
                .map(|m| format!("{} vs {}", c.case, m.reference))
        })
        .collect();
    if !refs.is_empty() {
        let _ = writeln!(o, "metrics against the partner run: {}", refs.join(", "));
    }
    for c in &s.cases {
        if let Some(p) = &c.predictions {
            let zeta = match p.zeta {
                Some(z) => format!(", ζ* {} (ζ(T) {})", fmt(z), fmt(c.finals.zeta)),
                None => String::new(),
            };
            let _ = writeln!(
                o,
                "case {}: predicted (d = {}) x* {} (x(T) {}){zeta}, u* {} (u1(T) {})",
                c.case,
                fmt(p.d),
                fmt(p.x),
                fmt(c.finals.x),
                fmt(p.u1),
                fmt(c.finals.u1)
            );
        }
    }
    o
}

/// Writes a trajectory's CSV into `dir`, creating it.
pub fn write_csv(dir: &Path, name: &str, traj: &Trajectory) -> Result<PathBuf> {
    std::fs::create_dir_all(dir).with_context(|| format!("cannot create {}", dir.display()))?;
    let path = dir.join(name);
    traj.write_csv_file(&path)
        .with_context(|| format!("cannot write {}", path.display()))?;
    Ok(path)
}

/// The `idapbc simulate` command.
pub fn run(
    scenario: &str,
    case: Option<u32>,
    out: &Path,
    actuator: Option<ActuatorChoice>,
    format: Format,
) -> Result<()> {
    let sc = load_scenario(scenario)?;
    let name = sc.name.clone();
    let variant = Variant::new(&name, sc, actuator)?;
    let cases: Vec<u32> = match case {
        Some(n) => {
            variant
                .scenario
                .case(n)
                .ok_or_else(|| no_such_case(&variant.scenario, n))?;
            vec![n]
        }
        None => variant.scenario.cases.iter().map(|c| c.number).collect(),
    };
    let trajs = run_variant(&variant, &cases, default_threads(), &|_| {})?;
    let mut written = BTreeMap::new();
    for n in &cases {
        let path = write_csv(out, &variant.csv_name(*n), &trajs[n])?;
        written.insert(*n, path.display().to_string());
    }
    let s = summary(&variant, &cases, &trajs, &|n| written.get(&n).cloned())?;
    let json = serde_json::to_string_pretty(&s).context("cannot serialise the summary")?;
    let mut text = String::new();
    if format == Format::Text {
        text.push_str(&table(&s));
        for p in written.values() {
            let _ = writeln!(text, "wrote {p}");
        }
        text.push('\n');
    }
    text.push_str(&json);
    text.push('\n');
    print_out(&text)
}
