//! Software in the loop: the firmware's [`ControlLoop`] (f32, the checked-in generated file)
//! on the independent plant of the `plant` crate.
//!
//! * Plant: (9) with RK4 at h = 0.1 ms between samples.
//! * Sensor: the plant's encoder model, 4096 counts/rev on θ and 4096 counts/rev on the motor
//!   shaft for x (through the r = 0.019099 m pulley: 29.3 µm per count); the harness turns
//!   the quantised measurement back into integer counts, the only thing the firmware sees.
//!   The plant's rates are not given to the firmware: it estimates them.
//! * Zero-order hold: the plant's sampled mode holds the commanded voltage for 1/f_s.
//! * The board: the harness implements [`Sensors`] and [`Actuator`], and calls
//!   [`ControlLoop::tick`] exactly as a timer interrupt would.
//!
//! The f64 twin is the same loop on `controller::model::f64::Model` (the same JSON, same
//! codegen, in f64), with the same counts. The design is the f64 law in continuous time with
//! exact measurements, as the paper simulates. Run with `-- --nocapture --test-threads=1` to
//! see the figures that docs/firmware.md reports.

use controller::model::f64 as m64;
use idapbc_firmware::uips_f32 as m32;
use idapbc_firmware::{
    Actuator, Command, Config, ControlLoop, Counts, Float, Law, Real, SensorFault, Sensors,
};
use plant::metrics::oscillation_amplitude;
use plant::{
    Case, ControlError, ControlMode, DiscreteController, IntegratorConfig, Method, PlantParams,
    SampleOutput, Scenario, Sensor, SimConfig, Trajectory,
};

const THETA_COUNTS: u32 = 4096;
const X_COUNTS: u32 = 4096;

fn scenario(name: &str) -> Scenario {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../scenarios/");
    Scenario::load(format!("{path}{name}.toml")).expect("scenario")
}

fn params32(p: &PlantParams, c: &Case) -> m32::Params {
    let f = |v: f64| v as f32;
    m32::Params {
        g: f(p.g),
        r: f(p.r),
        R: f(p.R),
        B: f(p.B),
        kt: f(p.kt),
        l: f(p.l),
        b1: f(p.b1),
        b2: f(p.b2),
        J: f(p.J),
        m: f(p.m),
        M: f(p.M),
        k: f(c.k),
        P: f(c.P),
        K_v: f(c.K_v),
        K_v_hat: f(c.K_v_hat),
        c1: f(c.c1),
        c2: f(c.c2),
        c3: f(c.c3),
    }
}

fn params64(p: &PlantParams, c: &Case) -> m64::Params {
    m64::Params {
        g: p.g,
        r: p.r,
        R: p.R,
        B: p.B,
        kt: p.kt,
        l: p.l,
        b1: p.b1,
        b2: p.b2,
        J: p.J,
        m: p.m,
        M: p.M,
        k: c.k,
        P: c.P,
        K_v: c.K_v,
        K_v_hat: c.K_v_hat,
        c1: c.c1,
        c2: c.c2,
        c3: c.c3,
    }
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
    fn apply(&mut self, c: &Command<T>) {
        self.volts = c.volts.to_f64();
        self.duty = c.duty.to_f64();
    }
}

/// The firmware on the simulated board.
struct Board<L: Law> {
    ctl: ControlLoop<L>,
    enc: SimEncoders,
    drive: SimDrive,
    q: (f64, f64),
    saturated: u64,
    /// The time of the last saturated period.
    last_saturated: Option<f64>,
    max_duty: f64,
}

impl<L: Law> Board<L>
where
    L::T: Float,
{
    fn new(params: &L::Params, config: &Config) -> Self {
        Board {
            ctl: ControlLoop::new(params, config).expect("valid parameters"),
            enc: SimEncoders {
                counts: Counts::default(),
            },
            drive: SimDrive {
                volts: 0.0,
                duty: 0.0,
            },
            q: (config.x_per_count, config.theta_per_count),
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
        // The plant's sensor has already rounded x and θ to whole counts.
        self.enc.counts = Counts {
            x: (meas[0] / self.q.0).round() as i32,
            theta: (meas[1] / self.q.1).round() as i32,
        };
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

/// A scenario's config at `fs` with the SIL plant settings.
fn sil_config(sc: &Scenario, fs: f64) -> SimConfig {
    let mut cfg = sc.sim_config().expect("valid scenario");
    cfg.mode = ControlMode::Sampled { fs };
    cfg.integrator = IntegratorConfig {
        method: Method::Rk4,
        h: 1e-4,
        ..IntegratorConfig::default()
    };
    cfg.sensor = Sensor {
        theta_counts_per_rev: Some(THETA_COUNTS),
        x_counts_per_rev: Some(X_COUNTS),
        ..Sensor::ideal()
    };
    cfg
}

struct Run {
    traj: Trajectory,
    saturated: u64,
    last_saturated: Option<f64>,
    max_duty: f64,
}

fn run32(cfg: &SimConfig, case: &Case, fw: &Config) -> Run {
    let mut b = Board::<m32::Model>::new(&params32(&cfg.params, case), fw);
    let traj = plant::simulate_sampled(cfg, &mut b).expect("SIL run (f32)");
    Run {
        traj,
        saturated: b.saturated,
        last_saturated: b.last_saturated,
        max_duty: b.max_duty,
    }
}

fn run64(cfg: &SimConfig, case: &Case, fw: &Config) -> Run {
    let mut b = Board::<m64::Model>::new(&params64(&cfg.params, case), fw);
    let traj = plant::simulate_sampled(cfg, &mut b).expect("SIL run (f64)");
    Run {
        traj,
        saturated: b.saturated,
        last_saturated: b.last_saturated,
        max_duty: b.max_duty,
    }
}

/// max |y| over t ≥ from.
fn max_abs_after(t: &[f64], y: &[f64], from: f64) -> f64 {
    t.iter()
        .zip(y)
        .filter(|(&ti, _)| ti >= from - 1e-9)
        .map(|(_, v)| v.abs())
        .fold(0.0, f64::max)
}

/// The time after `t0` from which |x| ≤ bx and |θ| ≤ bth stay true to the end.
fn settling_after(tr: &Trajectory, t0: f64, bx: f64, bth: f64) -> f64 {
    let last_out = (0..tr.len())
        .rev()
        .find(|&i| tr.x[i].abs() > bx || tr.theta[i].abs() > bth)
        .map_or(0.0, |i| tr.t[i]);
    (last_out - t0).max(0.0)
}

fn max_gap(a: &[f64], b: &[f64]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(p, q)| (p - q).abs())
        .fold(0.0, f64::max)
}

/// The matched disturbance of a scenario, from its d column at the end (a constant step).
fn final_d(tr: &Trajectory) -> f64 {
    *tr.d.last().unwrap()
}

fn mean_after(t: &[f64], y: &[f64], from: f64) -> f64 {
    let v: Vec<f64> = t
        .iter()
        .zip(y)
        .filter(|(&ti, _)| ti >= from - 1e-9)
        .map(|(_, &v)| v)
        .collect();
    v.iter().sum::<f64>() / v.len() as f64
}

/// The design: the f64 law in continuous time, inside the plant's ODE (as the paper
/// simulates, spec section 5), exact measurements.
struct Continuous(controller::f64::IIdaPbc);

impl plant::ContinuousController for Continuous {
    fn eval(
        &mut self,
        _t: f64,
        s: plant::State,
        zeta: f64,
    ) -> Result<plant::ControlOutput, ControlError> {
        let o = self
            .0
            .eval(&controller::State::new(s[0], s[1], s[2], s[3]), zeta)
            .map_err(ControlError::other)?;
        Ok(plant::ControlOutput {
            v: o.v,
            zeta_dot: o.zeta_dot,
            u1: o.u1,
        })
    }
}

fn run_continuous(sc: &Scenario, case: &Case) -> Trajectory {
    let cfg = sc.sim_config().expect("valid scenario");
    assert_eq!(cfg.mode, ControlMode::Continuous);
    let law =
        controller::f64::IIdaPbc::new(&params64(&cfg.params, case), controller::Config::default())
            .unwrap();
    plant::simulate_continuous(&cfg, &mut Continuous(law)).expect("continuous run")
}

/// CS2 (d = 0.1 from 15 s), every iIDA-PBC case, at 1 kHz and 200 Hz, in f32 and in f64.
#[test]
fn cs2_disturbance_is_rejected_at_1khz_and_200hz_in_f32() {
    let sc = scenario("cs2");
    let t_step = sc.disturbance.onset().unwrap();
    let (bx, bth) = (5e-3, 0.01);
    println!("CS2 SIL: encoders {THETA_COUNTS} counts/rev on theta and on the motor shaft (x: {:.1} um/count), \
              RK4 h = 0.1 ms, default cut-off {} Hz", 1e6 * Config::rig(1000.0).x_per_count, Config::DEFAULT_VELOCITY_CUTOFF_HZ);
    let cases: Vec<&Case> = sc.cases.iter().filter(|c| !c.is_plain_ida_pbc()).collect();
    let design: Vec<Trajectory> = cases.iter().map(|c| run_continuous(&sc, c)).collect();
    println!("  fs    case  settle(s)  peak|x|(mm)  |x|max(mm)  |th|max(mrad)  zeta/zeta*  gap x(mm)  gap th(mrad)  gap v(V)  vs design x(mm)");
    for fs in [1000.0, 200.0] {
        for (case, design) in cases.iter().zip(&design) {
            let cfg = sil_config(&sc, fs);
            let fw = Config::from_encoders(fs, THETA_COUNTS, X_COUNTS, cfg.params.r);
            let a = run32(&cfg, case, &fw);
            let b = run64(&cfg, case, &fw);
            let tr = &a.traj;
            let after = t_step + 10.0;
            let mx = max_abs_after(&tr.t, &tr.x, after);
            let mth = max_abs_after(&tr.t, &tr.theta, after);
            let settle = settling_after(tr, t_step, bx, bth);
            let peak = max_abs_after(&tr.t, &tr.x, t_step);
            let zeta_star = m64::Model::new(&params64(&cfg.params, case))
                .predictions(final_d(tr))
                .zeta_star;
            let zeta_ratio = mean_after(&tr.t, &tr.zeta, tr.t.last().unwrap() - 1.0) / zeta_star;
            let (gx, gth, gv) = (
                max_gap(&tr.x, &b.traj.x),
                max_gap(&tr.theta, &b.traj.theta),
                max_gap(&tr.v, &b.traj.v),
            );
            let dx = max_gap(&tr.x, &design.x);
            println!(
                "  {fs:<5} {:>4}  {settle:>9.2}  {:>11.1}  {:>10.2}  {:>13.2}  {zeta_ratio:>10.3}  {:>9.2}  {:>12.2}  {gv:>8.3}  {:>15.2}",
                case.number, 1e3 * peak, 1e3 * mx, 1e3 * mth, 1e3 * gx, 1e3 * gth, 1e3 * dx
            );
            let what = format!("CS2 case {} at {fs} Hz", case.number);
            assert!(
                mx <= bx && mth <= bth,
                "{what}: |x| {mx} m, |theta| {mth} rad after {after} s"
            );
            assert!(settle < 10.0, "{what}: settles {settle} s after the step");
            // It follows the design's continuous-time trajectory: sampling, the rate filters'
            // lag and quantisation move it by millimetres (of a 0.1 m initial offset).
            assert!(dx < 0.025, "{what}: {dx} m from the continuous-time design");
            // The integral state carries the disturbance: zeta -> zeta* (Remark 6).
            assert!(
                (zeta_ratio - 1.0).abs() < 0.05,
                "{what}: zeta / zeta* = {zeta_ratio}"
            );
            // f64 twin: the same bounds; the gap is the phase of the quantisation limit cycle.
            let bmx = max_abs_after(&b.traj.t, &b.traj.x, after);
            let bmth = max_abs_after(&b.traj.t, &b.traj.theta, after);
            assert!(
                bmx <= bx && bmth <= bth,
                "{what} in f64: |x| {bmx}, |theta| {bmth}"
            );
            assert!(
                gx < bx && gth < bth,
                "{what}: f32-f64 gap x {gx} m, theta {gth} rad"
            );
            assert!(a.max_duty <= 1.0);
        }
    }
}

/// With encoders so fine that quantisation vanishes (1 nm, 1 nrad per count), the f32 and f64
/// loops differ only by their arithmetic.
#[test]
fn f32_and_f64_loops_differ_by_arithmetic_only_without_quantisation() {
    let sc = scenario("cs2");
    println!("CS2 SIL without quantisation (1e-9 per count): f32 against f64");
    println!("  fs    case  gap x(m)   gap th(rad)  gap v(V)   gap zeta");
    for fs in [1000.0, 200.0] {
        for n in [2, 6] {
            let case = sc.case(n).unwrap();
            let mut cfg = sil_config(&sc, fs);
            cfg.sensor = Sensor::ideal();
            let fw = Config {
                x_per_count: 1e-9,
                theta_per_count: 1e-9,
                ..Config::rig(fs)
            };
            let (a, b) = (run32(&cfg, case, &fw).traj, run64(&cfg, case, &fw).traj);
            let (gx, gth, gv, gz) = (
                max_gap(&a.x, &b.x),
                max_gap(&a.theta, &b.theta),
                max_gap(&a.v, &b.v),
                max_gap(&a.zeta, &b.zeta),
            );
            println!("  {fs:<5} {n:>4}  {gx:<9.2e}  {gth:<11.2e}  {gv:<9.2e}  {gz:.2e}");
            assert!(
                gx < 2e-5 && gth < 2e-5,
                "case {n} at {fs} Hz: gap x {gx}, theta {gth}"
            );
        }
    }
}

/// EXP (rig parameters, v_d = −2 V from 15 s) with the rig actuator (12 V, 2 V dead zone):
/// the loop neither diverges nor faults, and the cart and pendulum keep oscillating around
/// the equilibrium, as on the paper's rig; with an ideal actuator they do not.
#[test]
fn exp_rig_actuator_leaves_a_bounded_oscillation_around_the_equilibrium() {
    let sc = scenario("exp");
    assert_eq!(sc.actuator.actuator(), plant::Actuator::rig());
    let window = sc.metrics.oscillation_window.unwrap();
    let end = sc.duration;
    println!("EXP SIL, rig actuator (12 V, 2 V dead zone), last {window} s of {end} s:");
    println!("  fs    case  amp x(mm)  amp th(mrad)  mean x(mm)  mean th(mrad)  max|th|(mrad)  saturated  last sat.(s)  | ideal amp x(mm)  f64 amp x(mm)");
    for fs in [1000.0, 200.0] {
        for n in [2, 4] {
            let case = sc.case(n).unwrap();
            let cfg = sil_config(&sc, fs);
            let fw = Config::from_encoders(fs, THETA_COUNTS, X_COUNTS, cfg.params.r);
            let a = run32(&cfg, case, &fw);
            let tr = &a.traj;
            let from = end - window;
            let ax = oscillation_amplitude(&tr.t, &tr.x, window).unwrap();
            let ath = oscillation_amplitude(&tr.t, &tr.theta, window).unwrap();
            let (mx, mth) = (
                mean_after(&tr.t, &tr.x, from),
                mean_after(&tr.t, &tr.theta, from),
            );
            let pth = max_abs_after(&tr.t, &tr.theta, from);
            let mut ideal_cfg = cfg.clone();
            ideal_cfg.actuator = plant::Actuator::ideal();
            let ideal = run32(&ideal_cfg, case, &fw).traj;
            let ax_ideal = oscillation_amplitude(&ideal.t, &ideal.x, window).unwrap();
            let b = run64(&cfg, case, &fw).traj;
            let ax64 = oscillation_amplitude(&b.t, &b.x, window).unwrap();
            println!(
                "  {fs:<5} {n:>4}  {:>9.1}  {:>12.1}  {:>10.2}  {:>13.2}  {:>13.1}  {:>9}  {:>12.3}  | {:>15.2}  {:>13.1}",
                1e3 * ax, 1e3 * ath, 1e3 * mx, 1e3 * mth, 1e3 * pth, a.saturated,
                a.last_saturated.unwrap_or(f64::NAN), 1e3 * ax_ideal, 1e3 * ax64
            );
            let what = format!("EXP case {n} at {fs} Hz");
            // Bounded, and a real oscillation (not quantisation noise).
            assert!(ax > 5e-3 && ax < 0.1, "{what}: x amplitude {ax} m");
            assert!(
                ath < 0.15 && pth < 0.3,
                "{what}: theta amplitude {ath}, max {pth} rad"
            );
            // Around the equilibrium x = theta = 0 of iIDA-PBC.
            assert!(
                mx.abs() < 0.01 && mth.abs() < 0.01,
                "{what}: mean x {mx} m, theta {mth} rad"
            );
            // The 12 V saturation (and with it the anti-windup) was active.
            assert!(
                a.saturated > 0 && a.max_duty <= 1.0,
                "{what}: saturated {} samples",
                a.saturated
            );
            // The dead zone is the cause: the ideal actuator leaves only the quantisation limit cycle.
            assert!(
                ax_ideal < 3e-3 && ax > 5.0 * ax_ideal,
                "{what}: ideal amplitude {ax_ideal} m"
            );
            // f32 and f64 see the same oscillation (its phase differs: the dead zone makes it chaotic).
            assert!(
                (ax - ax64).abs() < 0.25 * ax64,
                "{what}: amplitude f32 {ax} vs f64 {ax64}"
            );
        }
    }
}
