//! The closed loop: a plant of the `plant` crate with a controller, continuous or sampled.
//!
//! * Continuous (default, as in the paper, docs/math/uips.md section 5): the controller is
//!   evaluated inside the ODE right-hand side and `ζ` is integrated with the plant as a
//!   fifth state, `ζ̇` from (25).
//! * Sampled: at `t_k = k/f_s` the controller sees a measurement (sensor model) and returns
//!   a voltage, held (zero-order hold) until `t_{k+1}`; the controller owns its `ζ`.
//!
//! The commanded voltage `v` plus any voltage offset goes through the actuator model to
//! give the motor voltage; the matched disturbance `d(t)` enters the plant directly
//! ([`plant::Drive`]).

use std::sync::Arc;

use plant::{
    Actuator, ActuatorError, ConfigError, Disturbance, DisturbanceError, Drive, IntegrateError,
    IntegratorConfig, Method, OdeSystem, PlantModel, Sensor, SensorError, Solver, State,
};
use serde::{Deserialize, Serialize};

use crate::trajectory::Trajectory;

/// What a continuous-time controller returns at one instant.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ControlOutput {
    /// Commanded motor voltage `v = (u1 − f1)/g1` (10), (V).
    pub v: f64,
    /// `ζ̇` (25); 0 for plain IDA-PBC.
    pub zeta_dot: f64,
    /// `u1 = u_es + u_di + u` (37), logged.
    pub u1: f64,
}

/// What a sampled-data controller returns at one sample.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SampleOutput {
    /// Voltage held until the next sample (V).
    pub v: f64,
    /// The `ζ` the controller used at this sample, logged.
    pub zeta: f64,
    /// `u1` (37), logged.
    pub u1: f64,
}

/// A controller's own failure, carried to the simulation error.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ControlError {
    /// E.g. `|θ| ≥ θ_max`: `M_d` is not positive definite there (Remark 3).
    #[error("outside the controller's domain: {0}")]
    OutOfDomain(String),
    #[error("controller computed a non-finite {0}")]
    NonFinite(String),
    /// After the hand-over from the swing-up, the state left the certified region
    /// (crate::swingup).
    #[error("the loop left the certified region after the hand-over: {0}")]
    LeftRegion(String),
    #[error("controller failed: {0}")]
    Other(String),
}

impl ControlError {
    /// Wraps any error (e.g. the controller crate's) as [`ControlError::Other`].
    pub fn other(e: impl std::fmt::Display) -> Self {
        Self::Other(e.to_string())
    }
}

/// A controller evaluated inside the ODE right-hand side.
///
/// Must be a function of its arguments: the integrator calls it at trial
/// stages, out of time order, and may reject the step.
pub trait ContinuousController {
    fn eval(&mut self, t: f64, meas: State, zeta: f64) -> Result<ControlOutput, ControlError>;
}

impl<C: ContinuousController + ?Sized> ContinuousController for &mut C {
    fn eval(&mut self, t: f64, meas: State, zeta: f64) -> Result<ControlOutput, ControlError> {
        (**self).eval(t, meas, zeta)
    }
}

/// A sampled-data controller, called once per sample in time order; it owns
/// its `ζ`.
pub trait DiscreteController {
    /// Called once before the first sample with the scenario's `ζ(0)`.
    fn reset(&mut self, zeta0: f64);
    /// The output for the sample at `t`, `dt = 1/f_s` to the next one.
    fn step(&mut self, t: f64, meas: State, dt: f64) -> Result<SampleOutput, ControlError>;
}

/// A continuous controller run at a sample rate: `v` held, `ζ` advanced by
/// forward Euler, `ζ_{k+1} = ζ_k + dt ζ̇_k`.
#[derive(Debug, Clone)]
pub struct EulerZoh<C> {
    pub inner: C,
    zeta: f64,
}

impl<C: ContinuousController> EulerZoh<C> {
    pub fn new(inner: C) -> Self {
        Self { inner, zeta: 0.0 }
    }
}

impl<C: ContinuousController> DiscreteController for EulerZoh<C> {
    fn reset(&mut self, zeta0: f64) {
        self.zeta = zeta0;
    }

    fn step(&mut self, t: f64, meas: State, dt: f64) -> Result<SampleOutput, ControlError> {
        let out = self.inner.eval(t, meas, self.zeta)?;
        let zeta = self.zeta;
        self.zeta += dt * out.zeta_dot;
        Ok(SampleOutput {
            v: out.v,
            zeta,
            u1: out.u1,
        })
    }
}

/// Where the controller runs.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(tag = "mode", rename_all = "snake_case", deny_unknown_fields)]
pub enum ControlMode {
    /// Inside the ODE right-hand side (the paper's simulations).
    #[default]
    Continuous,
    /// Zero-order hold at `fs` (Hz).
    Sampled { fs: f64 },
}

/// Everything a run needs besides the controller.
#[derive(Debug, Clone)]
pub struct SimConfig {
    /// The plant that is simulated (a controller's nominal model may differ).
    pub plant: Arc<dyn PlantModel>,
    /// `(q, q̇)` at `t = 0`.
    pub initial_state: State,
    pub zeta0: f64,
    /// `T` (s); the output runs from 0 to `T` inclusive.
    pub duration: f64,
    /// Output grid step (s), 1 ms by default.
    pub output_dt: f64,
    pub disturbance: Disturbance,
    pub actuator: Actuator,
    pub sensor: Sensor,
    pub mode: ControlMode,
    pub integrator: IntegratorConfig,
}

impl SimConfig {
    /// `plant` from `(q, q̇) = 0`, ζ(0) = 0, no disturbance, ideal actuator and sensor,
    /// continuous control, the default integrator, a 1 ms output step.
    pub fn new(plant: Arc<dyn PlantModel>, duration: f64) -> Self {
        Self {
            plant,
            initial_state: [0.0; 4],
            zeta0: 0.0,
            duration,
            output_dt: 1e-3,
            disturbance: Disturbance::None,
            actuator: Actuator::ideal(),
            sensor: Sensor::ideal(),
            mode: ControlMode::Continuous,
            integrator: IntegratorConfig::default(),
        }
    }

    /// Checks every part; returns the number of output rows.
    pub fn validate(&self) -> Result<usize, SimError> {
        self.disturbance.validate()?;
        self.actuator.validate()?;
        self.sensor.validate()?;
        self.integrator.validate()?;
        let bad = |what: String| Err(SimError::BadConfig(what));
        if !self.initial_state.iter().all(|v| v.is_finite()) || !self.zeta0.is_finite() {
            return bad("initial state and zeta0 must be finite".into());
        }
        if !(self.duration.is_finite() && self.duration > 0.0) {
            return bad(format!("duration must be > 0, got {}", self.duration));
        }
        if !(self.output_dt.is_finite() && self.output_dt > 0.0) {
            return bad(format!("output_dt must be > 0, got {}", self.output_dt));
        }
        let n = (self.duration / self.output_dt).round();
        if (n * self.output_dt - self.duration).abs() > 1e-9 * self.duration.max(1.0) {
            return bad(format!(
                "duration {} is not a whole number of output steps {}",
                self.duration, self.output_dt
            ));
        }
        if n > 1e8 {
            return bad(format!("{n} output rows is too many"));
        }
        match self.mode {
            ControlMode::Sampled { fs } if !(fs.is_finite() && fs > 0.0) => {
                return bad(format!("sample rate fs must be > 0, got {fs}"));
            }
            ControlMode::Continuous if !self.sensor.is_ideal() => {
                return Err(SimError::SensorNeedsSampledMode);
            }
            ControlMode::Continuous
                if self.actuator.v_dz.is_some_and(|d| d > 0.0)
                    && self.integrator.method == Method::Dopri5 =>
            {
                return Err(SimError::DeadZoneNeedsFixedStep);
            }
            _ => {}
        }
        Ok(n as usize + 1)
    }

    /// Output times `0, dt, …, T`, computed as `i / rate` when `1/dt` is a
    /// whole number (so 1 ms rows are exact decimals), and ending exactly at `T`.
    fn output_times(&self, rows: usize) -> Vec<f64> {
        let rate = 1.0 / self.output_dt;
        let whole = (rate - rate.round()).abs() < 1e-9 * rate;
        let mut ts: Vec<f64> = (0..rows)
            .map(|i| {
                if whole {
                    i as f64 / rate.round()
                } else {
                    i as f64 * self.output_dt
                }
            })
            .collect();
        if let Some(last) = ts.last_mut() {
            *last = self.duration;
        }
        ts
    }
}

/// Why a run did not complete. Failures during the run name the time, the
/// plant state `(q, q̇)` and `ζ`.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SimError {
    #[error(transparent)]
    Disturbance(#[from] DisturbanceError),
    #[error(transparent)]
    Actuator(#[from] ActuatorError),
    #[error(transparent)]
    Sensor(#[from] SensorError),
    #[error(transparent)]
    Integrator(#[from] ConfigError),
    #[error("bad simulation config: {0}")]
    BadConfig(String),
    #[error("sensor quantisation and noise need the sampled control mode (a continuous controller would make the ODE right-hand side discontinuous or random)")]
    SensorNeedsSampledMode,
    /// Measured: on EXP the adaptive step collapses where `v` slides along
    /// `±v_dz` (20 M steps before t = 2 s).
    #[error("a dead zone makes the continuous-mode right-hand side discontinuous, and adaptive Dopri5 stalls where the voltage slides along the band edge: use mode = sampled, or method = rk4")]
    DeadZoneNeedsFixedStep,
    #[error("controller error at t = {t}, state {state:?}, zeta {zeta}: {cause}")]
    Controller {
        t: f64,
        state: State,
        zeta: f64,
        /// The controller's error (in the message; not a separate `source`, so that a printer
        /// of the error's chain shows it once).
        cause: ControlError,
    },
    #[error("non-finite {what} at t = {t}, state {state:?}, zeta {zeta}")]
    NonFinite {
        t: f64,
        state: State,
        zeta: f64,
        what: &'static str,
    },
    #[error("step size {h:e} fell below h_min {h_min:e} at t = {t}, state {state:?}, zeta {zeta}")]
    StepSizeUnderflow {
        t: f64,
        h: f64,
        h_min: f64,
        state: State,
        zeta: f64,
    },
    #[error("more than {max_steps} integrator steps at t = {t}, state {state:?}, zeta {zeta}")]
    TooManySteps {
        t: f64,
        state: State,
        zeta: f64,
        max_steps: u64,
    },
}

impl SimError {
    /// The time of failure, for errors that happen during a run.
    pub fn time(&self) -> Option<f64> {
        match self {
            Self::Controller { t, .. }
            | Self::NonFinite { t, .. }
            | Self::StepSizeUnderflow { t, .. }
            | Self::TooManySteps { t, .. } => Some(*t),
            _ => None,
        }
    }
}

/// The failures of the closed-loop right-hand side.
#[derive(Debug)]
enum RhsError {
    Control(ControlError),
    NonFiniteControl(&'static str),
}

fn split<const N: usize>(y: &[f64; N]) -> (State, f64) {
    let s = [y[0], y[1], y[2], y[3]];
    (s, if N > 4 { y[4] } else { f64::NAN })
}

/// Maps an integrator error to a [`SimError`]; `zeta` is used when the ODE
/// has no ζ state (sampled mode).
fn sim_err<const N: usize>(e: IntegrateError<RhsError, N>, zeta: f64) -> SimError {
    let z = |y: &[f64; N]| {
        let (s, z) = split(y);
        (s, if N > 4 { z } else { zeta })
    };
    match e {
        IntegrateError::StepSizeUnderflow { t, h, h_min, y } => {
            let (state, zeta) = z(&y);
            SimError::StepSizeUnderflow {
                t,
                h,
                h_min,
                state,
                zeta,
            }
        }
        IntegrateError::NonFinite { t, y } => {
            let (state, zeta) = z(&y);
            SimError::NonFinite {
                t,
                state,
                zeta,
                what: "state or derivative",
            }
        }
        IntegrateError::Rhs { t, y, source } => {
            let (state, zeta) = z(&y);
            match source {
                RhsError::Control(cause) => SimError::Controller {
                    t,
                    state,
                    zeta,
                    cause,
                },
                RhsError::NonFiniteControl(what) => SimError::NonFinite {
                    t,
                    state,
                    zeta,
                    what,
                },
            }
        }
        IntegrateError::TooManySteps { t, y, max_steps } => {
            let (state, zeta) = z(&y);
            SimError::TooManySteps {
                t,
                state,
                zeta,
                max_steps,
            }
        }
        IntegrateError::BadOutputs { t0, t1 } => {
            SimError::BadConfig(format!("internal: bad output times in [{t0}, {t1}]"))
        }
    }
}

/// The plant with the controller in the loop: `y = (q, q̇, ζ)`.
struct ContinuousLoop<'a, C> {
    drive: Drive<'a>,
    ctrl: &'a mut C,
}

fn check_output(out: &ControlOutput) -> Result<(), RhsError> {
    for (what, v) in [("v", out.v), ("zeta_dot", out.zeta_dot), ("u1", out.u1)] {
        if !v.is_finite() {
            return Err(RhsError::NonFiniteControl(what));
        }
    }
    Ok(())
}

impl<C: ContinuousController> OdeSystem<5> for ContinuousLoop<'_, C> {
    type Error = RhsError;
    fn rhs(&mut self, t: f64, y: &[f64; 5]) -> Result<[f64; 5], RhsError> {
        let (s, zeta) = split(y);
        let out = self.ctrl.eval(t, s, zeta).map_err(RhsError::Control)?;
        check_output(&out)?;
        let ds = self.drive.derivative(t, &s, out.v);
        Ok([ds[0], ds[1], ds[2], ds[3], out.zeta_dot])
    }
}

/// The plant with a held voltage.
struct HeldLoop<'a> {
    drive: Drive<'a>,
    v: f64,
}

impl OdeSystem<4> for HeldLoop<'_> {
    type Error = RhsError;
    fn rhs(&mut self, t: f64, y: &[f64; 4]) -> Result<[f64; 4], RhsError> {
        Ok(self.drive.derivative(t, y, self.v))
    }
}

fn drive(cfg: &SimConfig) -> Drive<'_> {
    Drive {
        plant: &*cfg.plant,
        disturbance: &cfg.disturbance,
        actuator: &cfg.actuator,
    }
}

/// Segment ends: 0, the disturbance onset if inside, `T`.
fn breakpoints(cfg: &SimConfig) -> Vec<f64> {
    let mut b = vec![0.0];
    if let Some(t0) = cfg.disturbance.onset() {
        if t0 > 0.0 && t0 < cfg.duration {
            b.push(t0);
        }
    }
    b.push(cfg.duration);
    b
}

/// Runs `cfg` with `ctrl` in the mode `cfg.mode` says: continuous, or
/// sampled through [`EulerZoh`].
pub fn simulate<C: ContinuousController>(
    cfg: &SimConfig,
    ctrl: &mut C,
) -> Result<Trajectory, SimError> {
    match cfg.mode {
        ControlMode::Continuous => simulate_continuous(cfg, ctrl),
        ControlMode::Sampled { .. } => simulate_sampled(cfg, &mut EulerZoh::new(ctrl)),
    }
}

/// The controller inside the ODE right-hand side, `ζ` the fifth state (as the paper).
/// Needs `cfg.mode` continuous and an ideal sensor.
pub fn simulate_continuous<C: ContinuousController>(
    cfg: &SimConfig,
    ctrl: &mut C,
) -> Result<Trajectory, SimError> {
    if cfg.mode != ControlMode::Continuous {
        return Err(SimError::BadConfig(
            "simulate_continuous needs mode = continuous".into(),
        ));
    }
    let rows = cfg.validate()?;
    let times = cfg.output_times(rows);
    let s0 = cfg.initial_state;
    let mut y = [s0[0], s0[1], s0[2], s0[3], cfg.zeta0];
    let mut solver = Solver::new(cfg.integrator)?;
    let mut ys: Vec<[f64; 5]> = Vec::with_capacity(rows);
    let bps = breakpoints(cfg);
    let mut oi = 0;
    for (j, w) in bps.windows(2).enumerate() {
        let (a, b) = (w[0], w[1]);
        let last_seg = j + 2 == bps.len();
        let start = oi;
        while oi < times.len() && (times[oi] < b || last_seg) {
            oi += 1;
        }
        let mut sys = ContinuousLoop {
            drive: drive(cfg),
            ctrl: &mut *ctrl,
        };
        y = solver
            .solve(&mut sys, a, y, b, &times[start..oi], &mut ys)
            .map_err(|e| sim_err(e, f64::NAN))?;
    }
    // Log u1 and v at the output rows: one more controller call each.
    let drive = drive(cfg);
    let mut traj = Trajectory::with_capacity(cfg.plant.state_names(), rows);
    for (&t, y) in times.iter().zip(&ys) {
        let (s, zeta) = split(y);
        let out = ctrl
            .eval(t, s, zeta)
            .map_err(|cause| SimError::Controller {
                t,
                state: s,
                zeta,
                cause,
            })?;
        check_output(&out).map_err(|_| SimError::NonFinite {
            t,
            state: s,
            zeta,
            what: "controller output",
        })?;
        traj.push(
            t,
            &s,
            zeta,
            out.u1,
            out.v,
            drive.equivalent_d(t),
            drive.motor_voltage(t, out.v),
        );
    }
    Ok(traj)
}

/// Sampled-data control: at `t_k = k/f_s` the controller gets the sensor's
/// measurement of the state and its voltage is held until `t_{k+1}`. Needs
/// `cfg.mode` sampled; the run's `ζ(0)` goes to [`DiscreteController::reset`].
pub fn simulate_sampled<C: DiscreteController>(
    cfg: &SimConfig,
    ctrl: &mut C,
) -> Result<Trajectory, SimError> {
    let rows = cfg.validate()?;
    let fs = match cfg.mode {
        ControlMode::Sampled { fs } => fs,
        ControlMode::Continuous => {
            return Err(SimError::BadConfig(
                "simulate_sampled needs mode = sampled with a rate fs".into(),
            ))
        }
    };
    let dt = 1.0 / fs;
    let times = cfg.output_times(rows);
    let big_t = cfg.duration;
    let tol = 1e-12 * big_t.max(1.0);
    let mut solver = Solver::new(cfg.integrator)?;
    let per_rev = cfg.plant.per_rev();
    let bps = breakpoints(cfg);
    let mut s = cfg.initial_state;
    ctrl.reset(cfg.zeta0);
    let mut zeta = cfg.zeta0;
    let mut traj = Trajectory::with_capacity(cfg.plant.state_names(), rows);
    let mut ys: Vec<State> = Vec::new();
    let mut oi = 0;
    let mut k: u64 = 0;
    let mut tk = 0.0;
    loop {
        let meas = cfg.sensor.measure(&s, per_rev, k);
        let out = ctrl
            .step(tk, meas, dt)
            .map_err(|cause| SimError::Controller {
                t: tk,
                state: s,
                zeta,
                cause,
            })?;
        for (what, v) in [("v", out.v), ("zeta", out.zeta), ("u1", out.u1)] {
            if !v.is_finite() {
                return Err(SimError::NonFinite {
                    t: tk,
                    state: s,
                    zeta,
                    what,
                });
            }
        }
        zeta = out.zeta;
        let log = |traj: &mut Trajectory, t: f64, y: &State| {
            let dr = drive(cfg);
            traj.push(
                t,
                y,
                out.zeta,
                out.u1,
                out.v,
                dr.equivalent_d(t),
                dr.motor_voltage(t, out.v),
            );
        };
        if tk >= big_t {
            // A sample at T itself: it gives the last row.
            for &t in &times[oi..] {
                log(&mut traj, t, &s);
            }
            break;
        }
        // The next sample, snapped to T when within rounding of it.
        let t_raw = (k + 1) as f64 / fs;
        let (t_next, ends) = if t_raw < big_t - tol {
            (t_raw, false)
        } else if t_raw <= big_t + tol {
            (big_t, false)
        } else {
            (big_t, true)
        };
        // Sub-segments of [tk, t_next] split at the disturbance onset.
        let mut cuts = vec![tk];
        cuts.extend(bps.iter().copied().filter(|&b| b > tk && b < t_next));
        cuts.push(t_next);
        for w in cuts.windows(2) {
            let (a, b) = (w[0], w[1]);
            // Rows at b belong to the next sample, except at the very end.
            let take_b = ends && b == t_next;
            let start = oi;
            while oi < times.len() && (times[oi] < b || (take_b && times[oi] <= b)) {
                oi += 1;
            }
            ys.clear();
            let mut sys = HeldLoop {
                drive: drive(cfg),
                v: out.v,
            };
            s = solver
                .solve(&mut sys, a, s, b, &times[start..oi], &mut ys)
                .map_err(|e| sim_err(e, zeta))?;
            for (&t, y) in times[start..oi].iter().zip(&ys) {
                log(&mut traj, t, y);
            }
        }
        if ends {
            break;
        }
        k += 1;
        tk = t_next;
    }
    Ok(traj)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// An open-loop voltage with `ζ̇ = 1`: these tests check plumbing, not control.
    struct Const(f64);
    impl ContinuousController for Const {
        fn eval(&mut self, _t: f64, _m: State, _z: f64) -> Result<ControlOutput, ControlError> {
            Ok(ControlOutput {
                v: self.0,
                zeta_dot: 1.0,
                u1: 2.0 * self.0,
            })
        }
    }

    fn hanging_cfg(duration: f64) -> SimConfig {
        // Start at rest upright exactly: with v = 0, d = 0 nothing moves.
        let plant = (plant::systems::uips::FAMILY.build)(&plant::PlantSpec::default()).unwrap();
        SimConfig::new(Arc::from(plant), duration)
    }

    #[test]
    fn grid_columns_and_zeta_integration() {
        let cfg = hanging_cfg(0.5);
        let tr = simulate(&cfg, &mut Const(0.0)).unwrap();
        assert_eq!(tr.len(), 501);
        assert_eq!(tr.t[0], 0.0);
        assert_eq!(tr.t[123], 0.123);
        assert_eq!(*tr.t.last().unwrap(), 0.5);
        // ζ̇ = 1 integrated as the fifth state.
        for (t, z) in tr.t.iter().zip(tr.column("zeta").unwrap()) {
            assert!((t - z).abs() < 1e-12);
        }
        let col = |n| tr.column(n).unwrap();
        assert!(col("x").iter().chain(col("theta")).all(|&v| v == 0.0));
        assert!(col("u1").iter().all(|&u| u == 0.0));
    }

    #[test]
    fn csv_header_and_rows() {
        let cfg = hanging_cfg(0.002);
        let tr = simulate(&cfg, &mut Const(0.0)).unwrap();
        let mut buf = Vec::new();
        tr.write_csv(&mut buf, 1).unwrap();
        let s = String::from_utf8(buf).unwrap();
        let lines: Vec<&str> = s.lines().collect();
        assert_eq!(lines[0], "t,x,theta,x_dot,theta_dot,zeta,u1,v,d");
        assert_eq!(lines.len(), 4);
        assert!(lines[2].starts_with("0.001,0,0,0,0,"), "{}", lines[2]);
        for l in &lines[1..] {
            let vals: Vec<f64> = l.split(',').map(|v| v.parse().unwrap()).collect();
            assert_eq!(vals.len(), 9);
        }
        assert_eq!(crate::trajectory::csv_num(1.5e-7), "1.5e-7");
        assert_eq!("1.5e-7".parse::<f64>().unwrap(), 1.5e-7);
        // Every second row, and the last one always.
        let tr = simulate(&hanging_cfg(0.005), &mut Const(0.0)).unwrap();
        let mut buf = Vec::new();
        tr.write_csv(&mut buf, 2).unwrap();
        let rows: Vec<String> = String::from_utf8(buf)
            .unwrap()
            .lines()
            .skip(1)
            .map(|l| l.split(',').next().unwrap().to_string())
            .collect();
        assert_eq!(rows, ["0", "0.002", "0.004", "0.005"]);
    }

    /// Returns the sample time as the voltage, to check the hold.
    struct Clock(u32);
    impl DiscreteController for Clock {
        fn reset(&mut self, _zeta0: f64) {
            self.0 = 0;
        }
        fn step(&mut self, t: f64, _m: State, _dt: f64) -> Result<SampleOutput, ControlError> {
            self.0 += 1;
            Ok(SampleOutput {
                v: t,
                zeta: 0.0,
                u1: 0.0,
            })
        }
    }

    #[test]
    fn zero_order_hold_at_a_rate_unrelated_to_the_grid() {
        for fs in [300.0, 7.0, 1000.0] {
            let mut cfg = hanging_cfg(1.0);
            cfg.mode = ControlMode::Sampled { fs };
            let mut c = Clock(0);
            let tr = simulate_sampled(&cfg, &mut c).unwrap();
            assert_eq!(tr.len(), 1001);
            // Samples at k/fs for k = 0..=fs (the last one at T gives the last row).
            assert_eq!(c.0, fs as u32 + 1, "fs {fs}");
            for (i, (&t, &v)) in tr.t.iter().zip(tr.column("v").unwrap()).enumerate() {
                let held = (t * fs + 1e-9).floor() / fs;
                assert!((v - held).abs() < 1e-12, "fs {fs}, row {i}: t {t} v {v}");
            }
            // The held voltage moved the cart: the plant saw it.
            assert!(tr.column("x").unwrap().last().unwrap().abs() > 0.0);
        }
        let cfg = hanging_cfg(1.0);
        assert!(matches!(
            simulate_sampled(&cfg, &mut Clock(0)),
            Err(SimError::BadConfig(_))
        ));
    }

    #[test]
    fn duration_must_fit_the_grid_and_sensor_needs_sampled() {
        let cfg = hanging_cfg(0.0015);
        assert!(matches!(
            simulate(&cfg, &mut Const(0.0)),
            Err(SimError::BadConfig(_))
        ));
        let mut cfg = hanging_cfg(1.0);
        cfg.sensor.noise_std[1] = 1e-3;
        assert_eq!(
            simulate(&cfg, &mut Const(0.0)),
            Err(SimError::SensorNeedsSampledMode)
        );
        cfg.mode = ControlMode::Sampled { fs: 0.0 };
        assert!(matches!(
            simulate(&cfg, &mut Const(0.0)),
            Err(SimError::BadConfig(_))
        ));
    }
}
