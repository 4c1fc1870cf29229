//! The real loop's certified region (`idapbc_verify::certify_real_loop`) checked by simulation
//! of the hand-written plant (the `plant` crate: its own friction, independent from the model
//! file), and the basin measured by bisection.
//!
//! * [`check_region`]: from states drawn uniformly in `{V < level}` (seeded), the generated law
//!   ([`GeneratedLaw`], its default gains, ζ the fifth state) with continuous control and no
//!   saturation: every run must converge to `x*`, stay in the region, and keep `|v|` below
//!   the supply.
//! * [`measure_basin`]: the largest offset of the guarded coordinate from rest (the rest of the
//!   state at `x*`) that still converges, saturation on at the supply and the law sampled at
//!   the rig's rate with anti-windup, as on the rig. The ratio of the certificate's bound from
//!   rest to it is the certificate's conservatism.

use std::sync::Arc;
use std::time::Instant;

use controller::Config;
use idapbc_rng::SplitMix64;
use idapbc_verify::certify::real_loop::uniform_in_ball;
use idapbc_verify::RealLoop;
use plant::{Actuator, PlantModel, PlantSpec};
use rayon::prelude::*;

use crate::error::Result;
use crate::law::GeneratedLaw;
use crate::sim::{simulate, ControlMode, SimConfig};
use crate::system::System;
use crate::trajectory::Trajectory;

/// What [`check_region`] found.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct RegionCheck {
    /// The system.
    pub system: String,
    /// The level sampled: the states are drawn in `{V < level}`.
    pub level: f64,
    /// Runs.
    pub runs: usize,
    /// Runs that converged (`V(x(T)) ≤ 1e-6 · level`) without leaving the region or
    /// reaching the supply.
    pub converged: usize,
    /// The largest `V(x(t)) / level` over every run and output row (≤ 1 if the region is
    /// positively invariant for the simulated plant).
    pub max_v_ratio: f64,
    /// The largest `V(x(T)) / level`.
    pub worst_final_ratio: f64,
    /// The largest `|v|` over every run and output row (V).
    pub max_abs_v: f64,
    /// The supply (V).
    pub supply: f64,
    /// The first failures, with their run index and why.
    pub failures: Vec<String>,
    /// Seconds.
    pub seconds: f64,
}

impl RegionCheck {
    /// Every run converged inside the region with `|v|` below the supply.
    pub fn passed(&self) -> bool {
        self.runs > 0 && self.converged == self.runs
    }
}

/// What [`measure_basin`] found.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct Basin {
    /// The guarded coordinate.
    pub coordinate: String,
    /// The largest positive offset from rest that converged (to the bisection's tolerance).
    pub plus: f64,
    /// The largest negative offset (as a magnitude).
    pub minus: f64,
    /// `min(plus, minus)`.
    pub offset: f64,
    /// Runs simulated.
    pub runs: usize,
    /// Seconds.
    pub seconds: f64,
}

fn region_index(region: &RealLoop, plant: &dyn PlantModel) -> std::result::Result<(), String> {
    let names = plant.state_names();
    if region.state.len() != 5 || names.iter().zip(&region.state).any(|(a, b)| a != b) {
        return Err(format!(
            "the plant's state ({}) is not the region's ({})",
            names.join(", "),
            region.state.join(", ")
        ));
    }
    Ok(())
}

/// The law at the model file's default gains and physical values (the certificate's), with
/// this config.
fn law(system: &'static System, config: Config<f64>) -> Result<GeneratedLaw> {
    Ok(system.law(&system.default_params()?, config)?)
}

fn v_of(region: &RealLoop, tr: &Trajectory, i: usize) -> f64 {
    let s = tr.state(i).expect("a row");
    let z = tr.column("zeta").expect("the zeta column")[i];
    region.value(&[s[0], s[1], s[2], s[3], z])
}

/// Runs from `runs` states uniform in `{V < level}` (drawn with `seed`) for `duration`
/// seconds each: the hand-written plant at its default preset, the law continuous and
/// unsaturated. A state of the plant that differs from the region's is an error in the result
/// (every run fails), not a panic.
pub fn check_region(
    system: &'static System,
    region: &RealLoop,
    level: f64,
    runs: usize,
    seed: u64,
    duration: f64,
) -> Result<RegionCheck> {
    let start = Instant::now();
    let plant: Arc<dyn PlantModel> = Arc::from(system.plant.build(&PlantSpec::default())?);
    let mut out = RegionCheck {
        system: system.name.to_string(),
        level,
        runs,
        converged: 0,
        max_v_ratio: 0.0,
        worst_final_ratio: 0.0,
        max_abs_v: 0.0,
        supply: region.supply,
        failures: Vec::new(),
        seconds: 0.0,
    };
    if let Err(e) = region_index(region, &*plant) {
        out.failures.push(e);
        return Ok(out);
    }
    let mut rng = SplitMix64(seed);
    let starts: Vec<Vec<f64>> = (0..runs)
        .map(|_| {
            let u = uniform_in_ball(&mut rng, 5);
            region
                .from_unit_ball(&u, level * (1.0 - 1e-9))
                .expect("a region with its M")
        })
        .collect();
    let results: Vec<std::result::Result<(f64, f64, f64), String>> = starts
        .par_iter()
        .map(|x0| -> std::result::Result<(f64, f64, f64), String> {
            let mut ctrl = law(system, Config::default()).map_err(|e| e.to_string())?;
            let mut cfg = SimConfig::new(plant.clone(), duration);
            cfg.initial_state = [x0[0], x0[1], x0[2], x0[3]];
            cfg.zeta0 = x0[4];
            cfg.output_dt = 1e-2;
            let tr = simulate(&cfg, &mut ctrl).map_err(|e| e.to_string())?;
            let n = tr.len();
            let vmax = (0..n).map(|i| v_of(region, &tr, i)).fold(0.0, f64::max);
            let vabs = tr
                .column("v")
                .expect("the v column")
                .iter()
                .fold(0.0f64, |m, v| m.max(v.abs()));
            Ok((vmax / level, v_of(region, &tr, n - 1) / level, vabs))
        })
        .collect();
    for (k, r) in results.iter().enumerate() {
        match r {
            Ok((vr, fin, vabs)) => {
                out.max_v_ratio = out.max_v_ratio.max(*vr);
                out.worst_final_ratio = out.worst_final_ratio.max(*fin);
                out.max_abs_v = out.max_abs_v.max(*vabs);
                let ok = *fin <= 1e-6 && *vr <= 1.0 && *vabs < region.supply;
                if ok {
                    out.converged += 1;
                } else if out.failures.len() < 10 {
                    out.failures.push(format!(
                        "run {k} from {:?}: V(x(T))/level = {fin:.3e}, max V/level = {vr:.6}, max |v| = {vabs:.3} V",
                        starts[k]
                    ));
                }
            }
            Err(e) => {
                if out.failures.len() < 10 {
                    out.failures
                        .push(format!("run {k} from {:?}: {e}", starts[k]));
                }
            }
        }
    }
    out.seconds = start.elapsed().as_secs_f64();
    Ok(out)
}

/// Whether the run from rest with the guarded coordinate offset by `delta` converges: the
/// law sampled at `fs` (saturation at the supply, anti-windup), the actuator saturated at the
/// supply, `V(x(T)) ≤ 1e-6 · V(x(0))`.
fn converges(
    system: &'static System,
    region: &RealLoop,
    plant: &Arc<dyn PlantModel>,
    u: usize,
    delta: f64,
    fs: f64,
    duration: f64,
) -> bool {
    let mut x0 = region.x_star.clone();
    x0[u] += delta;
    let config = Config {
        v_max: Some(region.supply),
        dead_zone: None,
    };
    let Ok(mut ctrl) = law(system, config) else {
        return false;
    };
    let mut cfg = SimConfig::new(plant.clone(), duration);
    cfg.initial_state = [x0[0], x0[1], x0[2], x0[3]];
    cfg.zeta0 = x0[4];
    cfg.output_dt = 1e-2;
    cfg.mode = ControlMode::Sampled { fs };
    cfg.actuator = Actuator {
        v_max: Some(region.supply),
        v_dz: None,
    };
    let Ok(tr) = simulate(&cfg, &mut ctrl) else {
        return false;
    };
    let v0 = region.value(&x0);
    let vt = v_of(region, &tr, tr.len() - 1);
    vt.is_finite() && vt <= 1e-6 * v0
}

/// The largest offset of the region's guarded coordinate from rest that converges, each
/// direction by `steps` bisection steps between 0 and the edge of the coordinate's domain
/// (assuming the converging offsets are an interval around 0). `None` if the region has no
/// guarded coordinate.
pub fn measure_basin(
    system: &'static System,
    region: &RealLoop,
    steps: u32,
    duration: f64,
) -> Result<Option<Basin>> {
    let start = Instant::now();
    let Some(name) = region.guarded.clone() else {
        return Ok(None);
    };
    let Some(u) = region.state.iter().position(|s| *s == name) else {
        return Ok(None);
    };
    let plant: Arc<dyn PlantModel> = Arc::from(system.plant.build(&PlantSpec::default())?);
    if region_index(region, &*plant).is_err() {
        return Ok(None);
    }
    let m = system.meta();
    let dom = m
        .inputs
        .iter()
        .find(|i| i.name == name)
        .map(|i| i.domain)
        .expect("the guarded input");
    let fs = m.rig.as_ref().map_or(1000.0, |r| r.rate_hz);
    let xs = region.x_star[u];
    let edges = [dom[1] - xs, xs - dom[0]];
    let found: Vec<(f64, usize)> = [1.0f64, -1.0]
        .par_iter()
        .zip(edges.par_iter())
        .map(|(&sign, &edge)| {
            // Strictly inside the domain: the law refuses its edge.
            let edge = edge * (1.0 - 1e-9);
            let mut runs = 1;
            if converges(system, region, &plant, u, sign * edge, fs, duration) {
                return (edge, runs);
            }
            let (mut lo, mut hi) = (0.0, edge);
            for _ in 0..steps {
                let mid = 0.5 * (lo + hi);
                runs += 1;
                if converges(system, region, &plant, u, sign * mid, fs, duration) {
                    lo = mid;
                } else {
                    hi = mid;
                }
            }
            (lo, runs)
        })
        .collect();
    Ok(Some(Basin {
        coordinate: name,
        plus: found[0].0,
        minus: found[1].0,
        offset: found[0].0.min(found[1].0),
        runs: found[0].1 + found[1].1,
        seconds: start.elapsed().as_secs_f64(),
    }))
}
