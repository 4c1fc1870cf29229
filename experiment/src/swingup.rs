//! From hanging to balanced (docs/math/swingup.md): the model file's energy-pumping swing-up
//! (its function `swingup`), and the supervisor that hands the loop over to iIDA-PBC when the
//! state enters the region `verify --certify --loop real` proved, and at no other time.
//!
//! After the hand-over the loop must stay in the region: leaving it is the error
//! [`ControlError::LeftRegion`], unless the scenario says `recover = true`, when the
//! swing-up takes the loop back. A state outside the law's domain is the law's own fault
//! ([`ControlError::OutOfDomain`]), as without a supervisor.

use std::f64::consts::PI;
use std::sync::Arc;

use idapbc_codegen::interface::swingup as names;
use plant::State;
use serde::{Deserialize, Serialize};

use crate::law::GeneratedLaw;
use crate::sim::{ControlError, DiscreteController, SampleOutput};
use crate::system::System;

/// `[swingup]` of a scenario: the run starts in the swing-up mode.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SwingUpSpec {
    /// After the hand-over, leaving the certified region switches back to the swing-up
    /// instead of failing the run.
    #[serde(default)]
    pub recover: bool,
    /// A configuration coordinate the plant does not depend on (the inertia wheel's angle):
    /// the hand-over ignores it, and the law takes its value at the hand-over as its origin.
    /// The closed loop is then the certified one translated along it.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub free: Option<String>,
    /// The hand-over level as a fraction of the certified `c`, in (0, 1]: the supervisor
    /// hands over where `V < handover · c`, inside the certified region, and the loop must
    /// then stay in `V < c`. The certificate is about the continuous loop on the exact state;
    /// a sampled loop on encoder counts that hands over at `c` itself can leave the region at
    /// the next sample (docs/math/swingup.md §3). Default [`DEFAULT_HANDOVER`].
    #[serde(default = "default_handover")]
    pub handover: f64,
}

/// The default hand-over level, half the certified level (docs/math/swingup.md §3; the
/// firmware's SIL, docs/firmware.md §8b, measured the margin it leaves).
pub const DEFAULT_HANDOVER: f64 = 0.5;

fn default_handover() -> f64 {
    DEFAULT_HANDOVER
}

impl Default for SwingUpSpec {
    fn default() -> Self {
        SwingUpSpec {
            recover: false,
            free: None,
            handover: DEFAULT_HANDOVER,
        }
    }
}

impl SwingUpSpec {
    /// `handover`, checked: in (0, 1].
    pub fn handover_level(&self) -> Result<f64, String> {
        if self.handover > 0.0 && self.handover <= 1.0 {
            Ok(self.handover)
        } else {
            Err(format!(
                "handover = {} must be in (0, 1]: a fraction of the certified level c",
                self.handover
            ))
        }
    }

    /// `free`'s position in the state, checked: a configuration coordinate that the model's
    /// `plant` does not depend on.
    pub fn free_index(&self, system: &System) -> Result<Option<usize>, String> {
        let Some(n) = &self.free else {
            return Ok(None);
        };
        let i = system.state[..2]
            .iter()
            .position(|q| q == n)
            .ok_or_else(|| {
                format!(
                    "free = {n:?} is not a configuration coordinate ({}, {})",
                    system.state[0], system.state[1]
                )
            })?;
        let meta = system.meta();
        let input = meta.input_id(n);
        let plant = meta.function(idapbc_codegen::interface::primitive::PLANT);
        match (input, plant) {
            (Some(g), Some(f)) if !f.depends_on(g) => Ok(Some(i)),
            (_, None) => Err("the model has no `plant` to show that it does not depend on it".into()),
            _ => Err(format!(
                "free = {n:?}: the model's plant depends on it, so the loop is not the certified one translated along it"
            )),
        }
    }
}

/// Whether a system's model file has a swing-up (its module declares the gains).
pub fn can_swing_up(system: &System) -> bool {
    system.meta().function(names::FUNCTION).is_some()
}

/// The hand-over region `{V(x) < c}`, `V(x) = (x − x*)ᵀ P (x − x*)`, over `x = (q, q̇, ζ)`.
#[derive(Debug, Clone, PartialEq)]
pub struct Region {
    pub x_star: [f64; 5],
    /// Row-major 5 × 5.
    pub p: [[f64; 5]; 5],
    pub c: f64,
}

impl Region {
    /// V(x).
    pub fn value(&self, x: &[f64; 5]) -> f64 {
        let e: [f64; 5] = std::array::from_fn(|i| x[i] - self.x_star[i]);
        (0..5)
            .map(|i| e[i] * (0..5).map(|j| self.p[i][j] * e[j]).sum::<f64>())
            .sum()
    }

    /// V(x) < c (1 − margin): the certificate's own test
    /// ([`idapbc_verify::certify::real_loop::CONTAINS_MARGIN`]), so that a hand-over is inside
    /// what was proved despite the rounding of V.
    pub fn contains(&self, x: &[f64; 5]) -> bool {
        self.value(x) < self.c * (1.0 - idapbc_verify::certify::real_loop::CONTAINS_MARGIN)
    }
}

/// Which law has the loop.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Mode {
    SwingUp,
    Balance,
}

/// The supervisor: a [`DiscreteController`] that runs the swing-up until the measured state
/// (with ζ = ζ* of the region) is inside the region, then iIDA-PBC.
pub struct Supervisor {
    /// The law, which also carries the model's swing-up.
    law: GeneratedLaw,
    region: Arc<Region>,
    /// The region at the hand-over level (`handover · c`).
    inner: Region,
    supply: f64,
    recover: bool,
    /// The guarded coordinate when it is an angle: the law and the region see it wrapped
    /// into (q*_u − π, q*_u + π]; the swing-up's graph is periodic in it.
    wrap: Option<usize>,
    /// `[swingup] free`'s position in the state, and the law's origin on it.
    free: Option<usize>,
    offset: f64,
    mode: Mode,
    /// When the law took the loop (the last time, with `recover`).
    pub handover: Option<f64>,
    /// How often the loop left the region after a hand-over (with `recover`).
    pub left: u32,
    /// Every switch: `(t, true)` to the law, `(t, false)` back to the swing-up.
    pub switches: Vec<(f64, bool)>,
}

impl Supervisor {
    pub fn new(
        system: &'static System,
        law: GeneratedLaw,
        region: Arc<Region>,
        handover: f64,
        supply: f64,
        recover: bool,
        free: Option<usize>,
    ) -> Self {
        let wrap = (0..2).find(|&i| {
            system.guard[i].iter().all(|b| b.is_finite()) && system.unit(system.state[i]) == "rad"
        });
        let inner = Region {
            c: region.c * handover,
            ..(*region).clone()
        };
        Supervisor {
            law,
            region,
            inner,
            supply,
            recover,
            wrap,
            free,
            offset: 0.0,
            mode: Mode::SwingUp,
            handover: None,
            left: 0,
            switches: Vec::new(),
        }
    }

    pub fn mode(&self) -> Mode {
        self.mode
    }

    /// The state as the law and the region see it: the guarded angle wrapped, the free
    /// coordinate from the law's origin.
    fn wrapped(&self, s: &State) -> State {
        let mut w = *s;
        if let Some(i) = self.free {
            w[i] -= self.offset;
        }
        if let Some(i) = self.wrap {
            let c = self.region.x_star[i];
            let d = w[i] - c;
            w[i] = c + (d - 2.0 * PI * ((d + PI) / (2.0 * PI)).floor());
        }
        w
    }

    fn x(w: &State, zeta: f64) -> [f64; 5] {
        [w[0], w[1], w[2], w[3], zeta]
    }
}

impl DiscreteController for Supervisor {
    fn reset(&mut self, zeta0: f64) {
        self.law.reset(zeta0);
        self.mode = Mode::SwingUp;
        self.handover = None;
        self.left = 0;
        self.switches.clear();
    }

    fn step(&mut self, t: f64, meas: State, dt: f64) -> Result<SampleOutput, ControlError> {
        let w = self.wrapped(&meas);
        let zeta_star = self.region.x_star[4];
        let mut at = Self::x(&w, zeta_star);
        if let Some(i) = self.free {
            at[i] = self.region.x_star[i];
        }
        if self.mode == Mode::SwingUp && self.inner.contains(&at) {
            // The hand-over: ζ = ζ*, and the free coordinate's origin where it is now.
            if let Some(i) = self.free {
                self.offset += w[i] - self.region.x_star[i];
            }
            return self.balance(t, self.wrapped(&meas), dt, true);
        }
        match self.mode {
            Mode::Balance => self.balance(t, w, dt, false),
            Mode::SwingUp => self.swing_step(&meas),
        }
    }
}

impl Supervisor {
    /// A sample with the law in the loop; `first` at the hand-over.
    fn balance(
        &mut self,
        t: f64,
        w: State,
        dt: f64,
        first: bool,
    ) -> Result<SampleOutput, ControlError> {
        if first {
            self.mode = Mode::Balance;
            self.law.reset(self.region.x_star[4]);
            self.handover = Some(t);
            self.switches.push((t, true));
        }
        let out = self.law.step(t, w, dt)?;
        let x = Self::x(&w, out.zeta);
        if !self.region.contains(&x) {
            if !self.recover {
                return Err(ControlError::LeftRegion(format!(
                    "V = {:.6e} ≥ c = {:.6e} at t = {t} s, after the hand-over at t = {} s",
                    self.region.value(&x),
                    self.region.c,
                    self.handover.unwrap_or(f64::NAN)
                )));
            }
            self.left += 1;
            self.mode = Mode::SwingUp;
            self.switches.push((t, false));
            return self.swing_step(&w);
        }
        Ok(out)
    }

    fn swing_step(&self, meas: &State) -> Result<SampleOutput, ControlError> {
        let (v, _) = self
            .law
            .swingup(meas)?
            .ok_or_else(|| ControlError::Other("the model has no swing-up".into()))?;
        Ok(SampleOutput {
            v: v.clamp(-self.supply, self.supply),
            zeta: self.region.x_star[4],
            u1: 0.0,
        })
    }
}

/// What a supervised run did besides its trajectory.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Handover {
    /// When the law took the loop (`None`: never).
    pub t: Option<f64>,
    /// How often the loop left the region after a hand-over (`recover = true` only).
    pub left: u32,
}

/// One case of a swing-up scenario: the supervisor on the scenario's plant, sampled. The
/// trajectory's guarded angle is logged wrapped, as the law and the region see it, and its
/// `mode` column says which law had the loop.
pub fn run_case(
    v: &crate::Prepared,
    params: &crate::ControllerParams,
    spec: SwingUpSpec,
) -> crate::Result<(crate::Trajectory, Handover)> {
    run_on(v, &v.config, params, spec)
}

/// [`run_case`] on another plant (a Monte Carlo's drawn one): `cfg` instead of the scenario's.
pub fn run_on(
    v: &crate::Prepared,
    cfg: &crate::SimConfig,
    params: &crate::ControllerParams,
    spec: SwingUpSpec,
) -> crate::Result<(crate::Trajectory, Handover)> {
    let region = region_of(params)?;
    run_in(v, cfg, params, spec, region)
}

/// [`run_on`] handing over into `region`, whatever proved it (a test's own region).
pub fn run_in(
    v: &crate::Prepared,
    cfg: &crate::SimConfig,
    params: &crate::ControllerParams,
    spec: SwingUpSpec,
    region: Arc<Region>,
) -> crate::Result<(crate::Trajectory, Handover)> {
    let system = v.system;
    let err = |why: String| crate::Error::SwingUp {
        system: system.name,
        why,
    };
    if !can_swing_up(system) {
        return Err(err("its model file has no function `swingup`".into()));
    }
    let supply = cfg
        .actuator
        .v_max
        .ok_or_else(|| err("the scenario's actuator has no supply limit (v_max)".into()))?;
    let law = system.law(params, v.scenario.controller.config())?;
    let free = spec.free_index(system).map_err(err)?;
    let handover = spec.handover_level().map_err(err)?;
    let mut sup = Supervisor::new(system, law, region, handover, supply, spec.recover, free);
    let mut traj = crate::simulate_sampled(cfg, &mut sup)?;
    if let Some(i) = sup.wrap {
        traj.wrap_column(i, sup.region.x_star[i]);
    }
    traj.set_modes(&sup.switches);
    Ok((
        traj,
        Handover {
            t: sup.handover,
            left: sup.left,
        },
    ))
}

/// The certificate's limits for a hand-over region: 60,000 boxes per level and 150,000 over
/// the whole search, so that the region a run hands over into is the same on every machine
/// (BENCHMARKS.md, "The real loop's region"); the time limit, an hour, is only a safety net.
pub fn real_loop_options() -> idapbc_verify::RealLoopOptions {
    idapbc_verify::RealLoopOptions {
        max_boxes: 60_000,
        total_boxes: 150_000,
        time: std::time::Duration::from_secs(3600),
        ..Default::default()
    }
}

/// The real loop's certificate of a system at a parameter set (`verify --certify --loop
/// real`), proved once per (system, parameters) and kept for the process: a Monte Carlo's runs
/// share the nominal controller's, and `reproduce` reports the one its runs handed over into.
pub fn real_loop(params: &crate::ControllerParams) -> crate::Result<Arc<idapbc_verify::RealLoop>> {
    let system = params.system();
    use std::collections::HashMap;
    use std::sync::Mutex;
    type Key = (&'static str, Vec<u64>);
    type Cell = Arc<Mutex<Option<Arc<idapbc_verify::RealLoop>>>>;
    static CACHE: Mutex<Option<HashMap<Key, Cell>>> = Mutex::new(None);
    let values = params.values();
    let key: Key = (system.name, values.iter().map(|v| v.to_bits()).collect());
    // One cell per key, locked while it is proved: parallel runs of one case wait for the
    // first one's proof instead of each proving it again.
    let cell: Cell = CACHE
        .lock()
        .unwrap_or_else(|e| e.into_inner())
        .get_or_insert_with(HashMap::new)
        .entry(key)
        .or_default()
        .clone();
    let mut slot = cell.lock().unwrap_or_else(|e| e.into_inner());
    if let Some(r) = slot.as_ref() {
        return Ok(r.clone());
    }
    let cert = idapbc_verify::certify_real_loop(system.graphs(), values, &real_loop_options())
        .map_err(|e| crate::Error::SwingUp {
            system: system.name,
            why: format!("the real loop's certificate: {e}"),
        })?;
    let cert = Arc::new(cert);
    *slot = Some(cert.clone());
    Ok(cert)
}

/// The hand-over region of a system at a parameter set: [`real_loop`]'s. An unproved region
/// is an error: the supervisor hands over nowhere else.
pub fn region_of(params: &crate::ControllerParams) -> crate::Result<Arc<Region>> {
    let system = params.system();
    let err = |why: String| crate::Error::SwingUp {
        system: system.name,
        why,
    };
    let cert = real_loop(params)?;
    if cert.status != idapbc_verify::Status::Proved || !(cert.c > 0.0) {
        return Err(err(format!(
            "the real loop has no certified region to hand over into ({:?}): {}",
            cert.status, cert.message
        )));
    }
    let rows: Option<Vec<[f64; 5]>> = cert
        .p
        .iter()
        .map(|r| <[f64; 5]>::try_from(r.as_slice()).ok())
        .collect();
    let (Ok(x_star), Some(Ok(p))) = (
        <[f64; 5]>::try_from(cert.x_star.as_slice()),
        rows.map(<[[f64; 5]; 5]>::try_from),
    ) else {
        return Err(err(
            "the real loop's region is not over (q, q̇, ζ) of a 2-DOF system".into(),
        ));
    };
    Ok(Arc::new(Region {
        x_star,
        p,
        c: cert.c,
    }))
}

/// The swing-up's metrics of one run (docs/math/swingup.md).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Metrics {
    /// When the law took the loop (`None`: never).
    pub handover: Option<f64>,
    /// The first time from which the guarded angle stays within `band · π` of the upright
    /// with the law in the loop (`None`: not by the end).
    pub settle: Option<f64>,
    /// The largest |v| commanded.
    pub v_max: f64,
    /// The actuated coordinate's largest excursion from its start.
    pub travel: f64,
    /// The law has the loop at the end, and the guarded angle is within the band.
    pub balanced: bool,
}

impl Metrics {
    /// From a supervised run's trajectory (its guarded angle wrapped), `band` the scenario's
    /// settling band as a fraction of the swing from hanging, π.
    pub fn of(system: &System, traj: &crate::Trajectory, handover: Handover, band: f64) -> Self {
        let u = (0..2)
            .find(|&i| system.guard[i].iter().all(|b| b.is_finite()))
            .unwrap_or(1);
        let a = 1 - u;
        let col = |n: &str| traj.column(n).unwrap_or(&[]);
        let (qu, qa, v) = (col(system.state[u]), col(system.state[a]), col("v"));
        let mode = col(crate::trajectory::MODE);
        let tol = band * PI;
        let inside = |i: usize| mode.get(i) == Some(&1.0) && qu[i].abs() <= tol;
        let n = traj.len();
        let mut settle = None;
        for i in (0..n).rev() {
            if !inside(i) {
                break;
            }
            settle = Some(traj.t[i]);
        }
        let a0 = qa.first().copied().unwrap_or(0.0);
        Metrics {
            handover: handover.t,
            settle,
            v_max: v.iter().fold(0.0, |m: f64, x| m.max(x.abs())),
            travel: qa.iter().fold(0.0, |m: f64, x| m.max((x - a0).abs())),
            balanced: n > 0 && inside(n - 1),
        }
    }
}

/// The shipped scenarios with a `[swingup]` table, in registry order: what `reproduce` runs
/// in its swing-up section (they are left out of its main plan, `[reproduce] include =
/// false`, so that the case-study tables stay as they are).
pub fn shipped() -> crate::Result<Vec<crate::Prepared>> {
    let mut v = Vec::new();
    for name in crate::shipped_names() {
        let sc = crate::load_scenario(name)?;
        if sc.swingup.is_some() {
            v.push(crate::Prepared::new(name, sc, None)?);
        }
    }
    Ok(v)
}

/// One swing-up case's outcome.
#[derive(Debug)]
pub struct CaseRun {
    pub case: u32,
    pub label: String,
    /// The trajectory and its metrics, or why the run failed (the named error, said once).
    pub outcome: std::result::Result<(crate::Trajectory, Metrics), String>,
}

/// Every case of a swing-up scenario, in parallel.
pub fn run_all(v: &crate::Prepared) -> Vec<CaseRun> {
    use rayon::prelude::*;
    v.scenario
        .cases
        .par_iter()
        .map(|c| {
            let outcome = (|| -> crate::Result<_> {
                let spec = v.scenario.swingup.clone().unwrap_or_default();
                let params = v.params(c)?;
                let (traj, h) = run_case(v, &params, spec)?;
                let m = Metrics::of(v.system, &traj, h, v.scenario.metrics.settling_band);
                Ok((traj, m))
            })()
            .map_err(|e| e.to_string());
            CaseRun {
                case: c.number,
                label: c.label.clone(),
                outcome,
            }
        })
        .collect()
}
