//! The physical bound on what any controller can do for a drawn plant: whether the supply's
//! full voltage can catch the unactuated coordinate from the scenario's start at all. Gain-free,
//! and read from the declarations only: the unactuated coordinate is the configuration
//! coordinate the law's domain guards (the model file's `guarded` input), its domain is that
//! guard, the supply is the actuator's saturation.
//!
//! The test (docs/tuning.md, "The physical bound"): hold the motor voltage at +V, then at −V,
//! from the start; the plant is *catchable* if in one of the two directions the unactuated
//! coordinate q_u reaches its equilibrium q*_u (the upright) before it leaves its domain.
//! Every controller's motor voltage lies in [−V, V]: to first order about the start, the
//! constant extreme voltage in the catching direction gives, at every instant, the largest
//! rate of q_u towards q*_u any admissible voltage history can give, so a plant it cannot catch
//! no controller can. With back-EMF and friction this is not exact, and the Monte Carlo
//! reports any stable run on a plant called uncatchable (a violation of the bound).

use crate::error::{Error, Result};
use plant::{Disturbance, IntegratorConfig, OdeSystem, PlantModel, Solver, State};

use crate::run::Prepared;
use crate::scenario::Case;
use crate::sim::ControlMode;
use crate::summary;

/// The outcome of the test for one plant.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Catch {
    /// The voltage `sign · V` held from t = 0 brings q_u to q*_u at `t`; on the way q_u got
    /// `peak` away from q*_u at most (the catch's margin is the domain's edge minus that).
    Caught { sign: f64, t: f64, peak: f64 },
    /// Neither direction does: with `+V` and with `−V` q_u leaves its domain at the time
    /// given (`None`: it neither leaves nor reaches q*_u within the scenario's duration, or
    /// the plant's integration fails).
    NotCaught { left: [Option<f64>; 2] },
    /// The actuator does not saturate: there is no supply to bound what a controller does,
    /// and every plant counts as catchable.
    Unbounded,
}

impl Catch {
    pub fn catchable(&self) -> bool {
        !matches!(self, Catch::NotCaught { .. })
    }
}

/// The test, prepared for a scenario: which coordinate, its domain and equilibrium, the start,
/// the supply.
#[derive(Debug, Clone)]
pub struct CatchTest {
    /// The position of q_u in the state.
    pub coordinate: usize,
    pub name: &'static str,
    /// The guard: the law refuses q_u outside (lo, hi).
    pub domain: [f64; 2],
    /// q*_u.
    pub target: f64,
    /// The supply V (the actuator's saturation); `None`: no saturation.
    pub v_max: Option<f64>,
    start: State,
    disturbance: Disturbance,
    integrator: IntegratorConfig,
    horizon: f64,
    /// How often q_u is checked (s): 1 ms, or the control period if shorter.
    check_dt: f64,
}

/// The plant under a held motor voltage (the matched disturbance still acts).
struct Held<'a> {
    plant: &'a dyn PlantModel,
    v: f64,
    disturbance: &'a Disturbance,
}

impl OdeSystem<4> for Held<'_> {
    type Error = std::convert::Infallible;
    fn rhs(&mut self, t: f64, y: &[f64; 4]) -> Result<[f64; 4], Self::Error> {
        Ok(self
            .plant
            .derivative(y, self.v, self.disturbance.matched(t)))
    }
}

impl CatchTest {
    /// The test of a scenario's variant; `case` gives q*_u (the unactuated coordinate's
    /// equilibrium, which no gain moves).
    pub fn new(v: &Prepared, case: &Case) -> Result<Self> {
        let guarded: Vec<usize> = (0..2)
            .filter(|&i| {
                v.system
                    .guard
                    .get(i)
                    .is_some_and(|[lo, hi]| lo.is_finite() || hi.is_finite())
            })
            .collect();
        let &[coordinate] = guarded.as_slice() else {
            return Err(Error::Catch(format!(
                "the catch test needs exactly one guarded configuration coordinate (the unactuated one); {} guards {}",
                v.system.name,
                guarded.len()
            )));
        };
        let domain = v.system.guard[coordinate];
        let target = summary::q_star(v, case)?[coordinate];
        if !(domain[0] < target && target < domain[1]) {
            return Err(Error::Catch(format!(
                "{}: the equilibrium {} = {target} is outside its domain ({}, {})",
                v.system.name, v.system.state[coordinate], domain[0], domain[1]
            )));
        }
        let v_max = v.config.actuator.v_max.filter(|m| m.is_finite());
        let check_dt = match v.config.mode {
            ControlMode::Sampled { fs } => (1.0 / fs).min(1e-3),
            ControlMode::Continuous => 1e-3,
        };
        let mut integrator = v.config.integrator;
        integrator.max_steps = integrator.max_steps.min(10_000_000);
        Ok(Self {
            coordinate,
            name: v.system.state[coordinate],
            domain,
            target,
            v_max,
            start: v.config.initial_state,
            disturbance: v.config.disturbance,
            integrator,
            horizon: v.config.duration,
            check_dt,
        })
    }

    fn inside(&self, q: f64) -> bool {
        self.domain[0] < q && q < self.domain[1]
    }

    /// With `sign · V` held: `Ok((t, peak))` when q_u reaches q*_u at t, having been `peak`
    /// away from it at most; `Err(Some(t))` when it leaves the domain at t, `Err(None)` when
    /// neither happens (or the integration fails).
    fn hold(&self, plant: &dyn PlantModel, v: f64) -> Result<(f64, f64), Option<f64>> {
        let u = self.coordinate;
        let s0 = self.start;
        let e0 = s0[u] - self.target;
        // The side q_u is on (or, from the equilibrium, moving to).
        let side = if e0 != 0.0 {
            e0.signum()
        } else {
            s0[u + 2].signum()
        };
        if !self.inside(s0[u]) {
            return Err(Some(0.0));
        }
        if side == 0.0 {
            return Ok((0.0, 0.0));
        }
        let mut peak = e0.abs();
        let mut solver = Solver::new(self.integrator).map_err(|_| None)?;
        let mut sys = Held {
            plant,
            v,
            disturbance: &self.disturbance,
        };
        let mut y = s0;
        let mut out = Vec::new();
        let n = (self.horizon / self.check_dt).ceil() as u64;
        for k in 1..=n {
            let t0 = (k - 1) as f64 * self.check_dt;
            let t1 = (k as f64 * self.check_dt).min(self.horizon);
            y = solver
                .solve(&mut sys, t0, y, t1, &[], &mut out)
                .map_err(|_| None)?;
            if !self.inside(y[u]) {
                return Err(Some(t1));
            }
            let e = side * (y[u] - self.target);
            if e <= 0.0 {
                return Ok((t1, peak));
            }
            peak = peak.max(e);
        }
        Err(None)
    }

    /// The test on one plant.
    pub fn run(&self, plant: &dyn PlantModel) -> Catch {
        let Some(v_max) = self.v_max else {
            return Catch::Unbounded;
        };
        let mut left = [None; 2];
        for (i, sign) in [1.0, -1.0].into_iter().enumerate() {
            match self.hold(plant, sign * v_max) {
                Ok((t, peak)) => return Catch::Caught { sign, t, peak },
                Err(t) => left[i] = t,
            }
        }
        Catch::NotCaught { left }
    }

    /// In words, for reports.
    pub fn describe(&self) -> String {
        match self.v_max {
            Some(v) => format!(
                "catchable: the motor voltage held at +{v} V or at −{v} V (the supply) from the start brings {} to its equilibrium {} before it leaves its domain ({}, {})",
                self.name, self.target, self.domain[0], self.domain[1]
            ),
            None => "catchable: the actuator does not saturate, so no supply bounds the catch and every plant counts as catchable".to_string(),
        }
    }
}
