//! The software-in-the-loop harness, for any system: the firmware's [`ControlLoop`] on the
//! independent plant of the `plant` crate, through the experiment crate's sampled closed loop.
//!
//! * Plant: the scenario's plant with RK4 at h = 0.1 ms between samples.
//! * Sensor: the plant's encoder model on both configuration coordinates; the harness turns
//!   the quantised measurement back into integer counts, the only thing the firmware sees.
//!   The plant's rates are not given to the firmware: it estimates them.
//! * Zero-order hold: the sampled mode holds the commanded voltage for 1/f_s.
//! * The board: the harness implements [`Sensors`] and [`Actuator`], and calls
//!   [`ControlLoop::tick`] exactly as a timer interrupt would.
//!
//! The f64 twin is the same loop on `controller`'s f64 model of the same JSON. The design is
//! the f64 law in continuous time with exact measurements, as the case studies simulate.

#![allow(dead_code)]

use controller::{params_by_name, Law};
use idapbc_experiment::{
    load_scenario, ControlError, ControlMode, DiscreteController, Prepared, SampleOutput, Scenario,
    SimConfig, Trajectory,
};
use idapbc_firmware::{
    Actuator, ActuatorFault, Command, Config, ControlLoop, Counts, Float, Real, SensorFault,
    Sensors,
};
use plant::{IntegratorConfig, Method, Sensor};

pub fn variant(name: &str) -> Prepared {
    let sc: Scenario = load_scenario(name).expect("shipped scenario");
    Prepared::new(&sc.name.clone(), sc, None).expect("valid scenario")
}

/// The controller's parameters of a case in the float of `L`, by name.
pub fn params<L: Law>(v: &Prepared, case: u32) -> L::Params {
    let p = v.params(v.case(case).unwrap()).unwrap();
    params_by_name::<L>(
        p.iter()
            .map(|(_, d, x)| (d.name.as_str(), L::T::from_f64(x))),
    )
    .unwrap()
}

/// The board's encoders, loaded by the harness with the plant's quantised measurement.
struct SimEncoders {
    counts: Counts,
}

impl Sensors for SimEncoders {
    fn read(&mut self) -> Result<Counts, SensorFault> {
        Ok(self.counts)
    }
}

/// The board's H-bridge: keeps the last command for the plant's zero-order hold.
struct SimDrive {
    volts: f64,
    duty: f64,
}

impl<T: Real> Actuator<T> for SimDrive {
    fn apply(&mut self, c: &Command<T>) -> Result<(), ActuatorFault> {
        self.volts = c.volts.to_f64();
        self.duty = c.duty.to_f64();
        Ok(())
    }
}

/// The firmware on the simulated board.
pub struct Board<L: Law> {
    pub ctl: ControlLoop<L>,
    enc: SimEncoders,
    drive: SimDrive,
    per_count: [f64; 2],
    pub saturated: u64,
    /// The time of the last saturated period.
    pub last_saturated: Option<f64>,
    pub max_duty: f64,
}

impl<L: Law> Board<L>
where
    L::T: Float,
{
    pub fn new(params: &L::Params, config: &Config) -> Self {
        Board {
            ctl: ControlLoop::new(params, config).expect("valid parameters"),
            enc: SimEncoders { counts: [0; 2] },
            drive: SimDrive {
                volts: 0.0,
                duty: 0.0,
            },
            per_count: config.per_count,
            saturated: 0,
            last_saturated: None,
            max_duty: 0.0,
        }
    }
}

impl<L: Law> DiscreteController for Board<L>
where
    L::T: Float,
{
    fn reset(&mut self, zeta0: f64) {
        assert_eq!(zeta0, 0.0, "the firmware starts with zeta = 0");
        self.ctl.reset();
    }

    fn step(&mut self, t: f64, meas: plant::State, dt: f64) -> Result<SampleOutput, ControlError> {
        assert!(
            (dt - self.ctl.dt().to_f64()).abs() < 1e-6 * dt,
            "sample rate mismatch"
        );
        // The plant's sensor has already rounded q to whole counts.
        self.enc.counts = [0, 1].map(|i| (meas[i] / self.per_count[i]).round() as i32);
        let status = self.ctl.tick(&mut self.enc, &mut self.drive);
        if status.is_fault() {
            let e = format!("t = {t}: {status:?} ({:?})", self.ctl.last_error());
            return Err(ControlError::Other(e));
        }
        if status == idapbc_firmware::Status::Saturated {
            self.saturated += 1;
            self.last_saturated = Some(t);
        }
        self.max_duty = self.max_duty.max(self.drive.duty.abs());
        let s = self.ctl.last_step().expect("a step ran");
        Ok(SampleOutput {
            v: self.drive.volts,
            zeta: s.zeta.to_f64(),
            u1: s.u1.to_f64(),
        })
    }
}

/// A variant's config at `fs` with the SIL plant settings: encoders of `counts` per revolution
/// on both configuration coordinates.
pub fn sil_config(v: &Prepared, fs: f64, counts: [u32; 2]) -> SimConfig {
    let mut cfg = v.config.clone();
    cfg.mode = ControlMode::Sampled { fs };
    cfg.integrator = IntegratorConfig {
        method: Method::Rk4,
        h: 1e-4,
        ..IntegratorConfig::default()
    };
    cfg.sensor = Sensor {
        counts_per_rev: counts.map(Some),
        ..Sensor::ideal()
    };
    cfg
}

/// The firmware's config for a SIL config: the same encoders, `v_supply` volts.
pub fn firmware_config(cfg: &SimConfig, fs: f64, v_supply: f64) -> Config {
    let counts = cfg.sensor.counts_per_rev.map(|c| c.unwrap_or(1 << 30));
    Config::from_encoders(fs, counts, cfg.plant.per_rev(), v_supply)
}

pub struct Run {
    pub traj: Trajectory,
    pub saturated: u64,
    pub last_saturated: Option<f64>,
    pub max_duty: f64,
}

/// One SIL run of the loop on the model `L` (f32 file or f64 twin).
pub fn run<L: Law>(cfg: &SimConfig, params: &L::Params, fw: &Config) -> Run
where
    L::T: Float,
{
    let mut b = Board::<L>::new(params, fw);
    let traj = idapbc_experiment::simulate_sampled(cfg, &mut b).expect("SIL run");
    Run {
        traj,
        saturated: b.saturated,
        last_saturated: b.last_saturated,
        max_duty: b.max_duty,
    }
}

/// The design: the f64 law in continuous time, inside the plant's ODE, exact measurements.
pub fn run_continuous(v: &Prepared, case: u32) -> Trajectory {
    assert_eq!(v.config.mode, ControlMode::Continuous);
    idapbc_experiment::run_variant_case(v, v.case(case).unwrap()).expect("continuous run")
}

/// max |y| over t ≥ from.
pub fn max_abs_after(t: &[f64], y: &[f64], from: f64) -> f64 {
    t.iter()
        .zip(y)
        .filter(|(&ti, _)| ti >= from - 1e-9)
        .map(|(_, v)| v.abs())
        .fold(0.0, f64::max)
}

/// The time after `t0` from which |q1| ≤ b[0] and |q2| ≤ b[1] stay true to the end.
pub fn settling_after(tr: &Trajectory, t0: f64, b: [f64; 2]) -> f64 {
    let [q1, q2] = tr.q_names().map(|n| tr.column(n).unwrap());
    let last_out = (0..tr.len())
        .rev()
        .find(|&i| q1[i].abs() > b[0] || q2[i].abs() > b[1])
        .map_or(0.0, |i| tr.t[i]);
    (last_out - t0).max(0.0)
}

pub fn max_gap(a: &[f64], b: &[f64]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(p, q)| (p - q).abs())
        .fold(0.0, f64::max)
}

pub fn mean_after(t: &[f64], y: &[f64], from: f64) -> f64 {
    let v: Vec<f64> = t
        .iter()
        .zip(y)
        .filter(|(&ti, _)| ti >= from - 1e-9)
        .map(|(_, &v)| v)
        .collect();
    v.iter().sum::<f64>() / v.len() as f64
}

/// ζ* of a case under the scenario's constant disturbance, from the report's predictions.
pub fn zeta_star(v: &Prepared, case: u32, traj: &Trajectory) -> f64 {
    let s =
        idapbc_experiment::summary::summarize(v, v.case(case).unwrap(), traj, None, None).unwrap();
    s.predictions
        .and_then(|p| p.zeta)
        .expect("an iIDA-PBC case with a constant d")
}

/// A column.
pub fn col<'a>(t: &'a Trajectory, name: &str) -> &'a [f64] {
    t.column(name).unwrap()
}
