#![no_std]
#![forbid(unsafe_code)]
#![warn(missing_docs)]
//! Example firmware for the UIPS cart-pole: the generated f32 iIDA-PBC on encoder counts, at
//! a fixed rate, with no heap and no panic. See `docs/firmware.md`.
//!
//! * [`uips_f32`] is the standalone file that `idapbc codegen --float f32` writes, checked in
//!   and kept equal to a fresh generation by `tests/drift.rs`.
//! * [`ControlLoop`] turns encoder counts into a saturated voltage (and a PWM duty): positions
//!   from the counts, rates from a filtered difference ([`velocity`]), one iIDA-PBC step of
//!   [`controller::IIdaPbc`] (saturation with conditional-integration anti-windup on ζ, the
//!   domain guard |θ| < θ_max, non-finite checks) on the generated model, every error a
//!   [`Status`], never a panic.
//! * A board provides two traits: [`Sensors`] (read the two encoders) and [`Actuator`] (apply a
//!   [`Command`]), and calls [`ControlLoop::tick`] from a timer at [`Config::rate_hz`].
//!
//! ```
//! use idapbc_firmware::{uips_f32::Params, Actuator, Command, Config, ControlLoopF32, Counts,
//!                       SensorFault, Sensors};
//!
//! struct Encoders { x: i32, theta: i32 }
//! impl Sensors for Encoders {
//!     fn read(&mut self) -> Result<Counts, SensorFault> {
//!         Ok(Counts { x: self.x, theta: self.theta })   // a board reads its timers here
//!     }
//! }
//! struct Pwm { duty: f32 }
//! impl Actuator<f32> for Pwm {
//!     fn apply(&mut self, c: &Command<f32>) {
//!         self.duty = c.duty;                            // a board sets its H-bridge here
//!     }
//! }
//!
//! let mut ctl = ControlLoopF32::new(&Params::DEFAULT, &Config::rig(1000.0)).unwrap();
//! let (mut enc, mut pwm) = (Encoders { x: 0, theta: 100 }, Pwm { duty: 0.0 });
//! let status = ctl.tick(&mut enc, &mut pwm);              // once per timer interrupt
//! assert!(!status.is_fault() && pwm.duty.abs() <= 1.0);
//! ```

#[cfg(feature = "std")]
extern crate std;

/// The generated model (`idapbc codegen --model controller/model/uips.json --float f32`: the
/// float-only math kernels, no f64 per step). Do not edit: `tests/drift.rs` fails on any
/// difference from a fresh generation.
#[rustfmt::skip]
// rustdoc reads the generated docs' units (`[m]`, `[1]`) as intra-doc links.
#[allow(missing_docs, rustdoc::broken_intra_doc_links, clippy::all, clippy::pedantic)]
pub mod uips_f32;

pub mod exchange;
mod law;
pub mod velocity;

use core::f64::consts::{FRAC_PI_2, TAU};
use core::fmt;

pub use controller::{Law, ParamError, Real, State, Step, StepError};
use velocity::VelocityFilter;

/// The float types a [`ControlLoop`] runs in: f32 (the firmware) and f64 (its twin, for
/// comparison).
pub trait Float: Real {
    /// An encoder count (difference) as this float.
    fn from_i32(v: i32) -> Self;
}

impl Float for f32 {
    #[inline]
    fn from_i32(v: i32) -> f32 {
        // Exact below 2^24 counts; one rounding above.
        v as f32
    }
}

impl Float for f64 {
    #[inline]
    fn from_i32(v: i32) -> f64 {
        f64::from(v)
    }
}

/// One sample of the two encoders, in counts from the reference pose: x = 0 at the track's
/// centre, θ = 0 upright, positive in the directions of the model (spec section 1).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub struct Counts {
    /// Cart position encoder (on the motor shaft, or a linear encoder).
    pub x: i32,
    /// Pendulum angle encoder.
    pub theta: i32,
}

/// The sensors could not be read (a board-defined failure: encoder error flag, bus error).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct SensorFault;

/// The board's encoders. Called once per control period, from [`ControlLoop::tick`].
pub trait Sensors {
    /// Both encoder counts of this sample, latched as close together in time as the hardware
    /// allows.
    fn read(&mut self) -> Result<Counts, SensorFault>;

    /// The sequence number of the sample that [`Sensors::read`] just returned, if the board
    /// has one (a frame counter of a sensor link, a DMA transfer count): it must grow by
    /// exactly 1 (wrapping) per period, and a gap or a repeat is [`Fault::MissedSample`].
    /// `None` (the default) turns the check off.
    fn sequence(&self) -> Option<u32> {
        None
    }
}

/// The board's motor drive. Called once per control period, from [`ControlLoop::tick`],
/// also after a fault (with 0 V).
pub trait Actuator<T> {
    /// Applies `command`: `volts` in `[−v_max, v_max]`, or equivalently `duty` in `[−1, 1]`
    /// of the supply.
    fn apply(&mut self, command: &Command<T>);
}

/// Why the loop is not running the law. Latched: the output stays 0 V until
/// [`ControlLoop::reset`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Fault {
    /// |θ| ≥ θ_max: the pendulum has fallen out of the law's domain (Remark 3).
    OutOfDomain,
    /// A measurement, a rate estimate or ζ is NaN or infinite.
    NonFiniteInput,
    /// The law produced a NaN or infinite voltage or ζ.
    NonFiniteOutput,
    /// [`Sensors::read`] failed.
    Sensor,
    /// A count changed by more than [`Config::max_rate`] allows in one period: an encoder
    /// glitch (a lost or spurious edge burst, a corrupted reading).
    CountJump,
    /// The sample's sequence number ([`Sensors::sequence`]) is not the previous one + 1: a
    /// sample was missed or repeated.
    MissedSample,
}

/// What one control period did.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Status {
    /// The law's voltage is applied as is.
    Running,
    /// The voltage is clipped at ±v_max; ζ was held if integrating would wind it up.
    Saturated,
    /// The output is 0 V (see [`Fault`]).
    Fault(Fault),
}

impl Status {
    /// Whether the loop has stopped on a fault.
    pub fn is_fault(self) -> bool {
        matches!(self, Status::Fault(_))
    }

    /// A one-byte code for a status register or telemetry: 0 running, 1 saturated, 2 out of
    /// domain, 3 non-finite input, 4 non-finite output, 5 sensor fault, 6 count jump, 7 missed
    /// sample.
    pub fn code(self) -> u8 {
        match self {
            Status::Running => 0,
            Status::Saturated => 1,
            Status::Fault(Fault::OutOfDomain) => 2,
            Status::Fault(Fault::NonFiniteInput) => 3,
            Status::Fault(Fault::NonFiniteOutput) => 4,
            Status::Fault(Fault::Sensor) => 5,
            Status::Fault(Fault::CountJump) => 6,
            Status::Fault(Fault::MissedSample) => 7,
        }
    }
}

impl fmt::Display for Fault {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Fault::OutOfDomain => "pendulum angle outside the law's domain |theta| < theta_max",
            Fault::NonFiniteInput => "non-finite measurement, rate estimate or zeta",
            Fault::NonFiniteOutput => "the law produced a non-finite voltage or zeta",
            Fault::Sensor => "the encoders could not be read",
            Fault::CountJump => "an encoder count jumped by more than max_rate allows",
            Fault::MissedSample => "a sample was missed or repeated (sequence gap)",
        })
    }
}

impl fmt::Display for SensorFault {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str("the encoders could not be read")
    }
}

#[cfg(feature = "std")]
impl std::error::Error for Fault {}
#[cfg(feature = "std")]
impl std::error::Error for SensorFault {}

/// The voltage for one control period.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Command<T> {
    /// Motor voltage (V), saturated at ±v_max; 0 on a fault.
    pub volts: T,
    /// `volts / v_supply`, in `[−1, 1]`: the signed PWM duty of an H-bridge on `v_supply`.
    pub duty: T,
    /// What happened.
    pub status: Status,
}

impl<T: Real> Command<T> {
    fn off(fault: Fault) -> Self {
        Command {
            volts: T::ZERO,
            duty: T::ZERO,
            status: Status::Fault(fault),
        }
    }
}

/// Everything the loop needs besides the model's parameters. Read once, at
/// [`ControlLoop::new`] (in f64; nothing of it is f64 per step).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Config {
    /// The control rate (Hz): [`ControlLoop::tick`] is called every `1/rate_hz` s.
    pub rate_hz: f64,
    /// Cart position per x count (m).
    pub x_per_count: f64,
    /// Pendulum angle per θ count (rad).
    pub theta_per_count: f64,
    /// Cut-off of the rate filters (Hz), below the Nyquist rate `rate_hz / 2`
    /// (see [`velocity`]).
    pub velocity_cutoff_hz: f64,
    /// Saturation of the commanded voltage (V), at most `v_supply`.
    pub v_max: f64,
    /// The H-bridge supply (V): `duty = volts / v_supply`.
    pub v_supply: f64,
    /// The domain guard (rad), in (0, π/2): |θ| ≥ θ_max stops the loop with
    /// [`Fault::OutOfDomain`].
    pub theta_max: f64,
    /// The largest plausible rate of each encoder channel, in its SI unit per second and in
    /// the order of [`Counts`]' fields: a count that changes by more than
    /// `max_rate / (resolution · rate_hz)` (rounded up, at least 1) between two consecutive
    /// samples is [`Fault::CountJump`]. `f64::INFINITY` turns a channel's check off.
    pub max_rate: [f64; 2],
}

impl Config {
    /// The rate filters' default cut-off (Hz). See `docs/firmware.md` for how it was chosen.
    pub const DEFAULT_VELOCITY_CUTOFF_HZ: f64 = 50.0;

    /// The largest count change per period that [`Config::max_rate`] allows on a channel of
    /// `resolution` (SI units per count): ⌈max_rate / (resolution · rate_hz)⌉, at least 1,
    /// saturated at `i32::MAX` (no check).
    pub fn count_limit(&self, max_rate: f64, resolution: f64) -> i32 {
        let n = libm::ceil(max_rate / (resolution * self.rate_hz));
        if n >= f64::from(i32::MAX) || n.is_nan() {
            i32::MAX
        } else if n < 1.0 {
            1
        } else {
            n as i32
        }
    }

    /// Encoders of `theta_counts_per_rev` on the pendulum and `x_counts_per_rev` on the motor
    /// shaft (through the pulley of radius `pulley_radius` m), a 12 V supply and saturation,
    /// θ_max = 1.5 rad, the default cut-off, and plausible rates of 10 m/s for the cart and
    /// 50 rad/s for the pendulum (well above what the rig reaches: a jump beyond them is a
    /// glitch).
    pub fn from_encoders(
        rate_hz: f64,
        theta_counts_per_rev: u32,
        x_counts_per_rev: u32,
        pulley_radius: f64,
    ) -> Config {
        Config {
            rate_hz,
            x_per_count: TAU * pulley_radius / f64::from(x_counts_per_rev),
            theta_per_count: TAU / f64::from(theta_counts_per_rev),
            velocity_cutoff_hz: Self::DEFAULT_VELOCITY_CUTOFF_HZ.min(0.4 * rate_hz),
            v_max: 12.0,
            v_supply: 12.0,
            theta_max: 1.5,
            max_rate: [10.0, 50.0],
        }
    }

    /// The paper's rig as far as it is known (spec section 5): a 12 V supply; the paper prints
    /// no encoder resolution, so 4096 counts/rev on the pendulum (1.53 mrad per count) and,
    /// assumed, the same encoder on the motor shaft behind the r = 0.019099 m pulley (29.3 µm
    /// per x count).
    pub fn rig(rate_hz: f64) -> Config {
        Self::from_encoders(rate_hz, 4096, 4096, 0.019099)
    }

    /// The control period `1/rate_hz` (s).
    pub fn dt(&self) -> f64 {
        1.0 / self.rate_hz
    }

    /// Checks every field; names the first bad one.
    pub fn validate(&self) -> Result<(), ParamError> {
        let positive = |name, value: f64| {
            if value.is_finite() && value > 0.0 {
                Ok(())
            } else {
                Err(ParamError {
                    name,
                    value,
                    requirement: "finite and > 0",
                })
            }
        };
        positive("rate_hz", self.rate_hz)?;
        positive("x_per_count", self.x_per_count)?;
        positive("theta_per_count", self.theta_per_count)?;
        positive("velocity_cutoff_hz", self.velocity_cutoff_hz)?;
        positive("v_max", self.v_max)?;
        positive("v_supply", self.v_supply)?;
        for (name, r) in [
            ("max_rate[0]", self.max_rate[0]),
            ("max_rate[1]", self.max_rate[1]),
        ] {
            if !(r > 0.0) {
                return Err(ParamError {
                    name,
                    value: r,
                    requirement: "> 0 (infinity: no check)",
                });
            }
        }
        if self.velocity_cutoff_hz >= 0.5 * self.rate_hz {
            return Err(ParamError {
                name: "velocity_cutoff_hz",
                value: self.velocity_cutoff_hz,
                requirement: "below the Nyquist rate rate_hz / 2",
            });
        }
        if self.v_max > self.v_supply {
            return Err(ParamError {
                name: "v_max",
                value: self.v_max,
                requirement: "at most v_supply",
            });
        }
        if !(self.theta_max > 0.0 && self.theta_max < FRAC_PI_2) {
            return Err(ParamError {
                name: "theta_max",
                value: self.theta_max,
                requirement: "in (0, pi/2)",
            });
        }
        Ok(())
    }
}

/// The firmware's control loop: encoder counts in, a saturated voltage out, once per period.
///
/// `L` is the generated model: [`uips_f32::Model`] on the target (the default), or any other
/// [`controller::Law`] (the tests run `controller::model::f64::Model` as the f64 twin).
///
/// Per period ([`ControlLoop::step`]): x = n_x · q_x and θ = n_θ · q_θ from the counts; ẋ, θ̇
/// from the [`velocity`] filters; then one [`controller::IIdaPbc::step`] with dt = 1/rate:
/// v from ζ_k, ζ_{k+1} = ζ_k + dt ζ̇_k unless the voltage is saturated and integrating would
/// push it further out (conditional integration). A failed step leaves ζ as it was, latches
/// the [`Fault`] and outputs 0 V from then on; the rate filters keep tracking the counts.
#[derive(Clone, Debug)]
pub struct ControlLoop<L: Law = uips_f32::Model> {
    law: controller::IIdaPbc<L>,
    x_per_count: L::T,
    theta_per_count: L::T,
    dt: L::T,
    inv_supply: L::T,
    x_rate: VelocityFilter<L::T>,
    theta_rate: VelocityFilter<L::T>,
    state: State<L::T>,
    last: Option<Step<L::T>>,
    fault: Option<Fault>,
    last_error: Option<StepError>,
    /// [`Config::count_limit`] of each channel.
    count_limit: Counts,
    /// The previous sample's counts and sequence number (none after a reset).
    prev: Option<Counts>,
    prev_seq: Option<u32>,
}

/// The firmware's loop, on the f32 generated file.
pub type ControlLoopF32 = ControlLoop<uips_f32::Model>;

fn fault_of(e: &StepError) -> Fault {
    match e {
        StepError::OutOfDomain { .. } => Fault::OutOfDomain,
        StepError::NonFiniteInput { .. } => Fault::NonFiniteInput,
        // dt is checked at construction, so `BadTimeStep` cannot happen; if it did, the
        // loop could not produce a valid output, which is what this fault says.
        StepError::NonFiniteOutput { .. } | StepError::BadTimeStep { .. } => Fault::NonFiniteOutput,
    }
}

impl<L: Law> ControlLoop<L>
where
    L::T: Float,
{
    /// Validates `params` (the generated `Params::validate`) and `config`, hoists the
    /// parameter-only values, and starts at rest with ζ = 0.
    pub fn new(params: &L::Params, config: &Config) -> Result<Self, ParamError> {
        config.validate()?;
        let t = |v: f64| L::T::from_f64(v);
        let law = controller::IIdaPbc::new(
            params,
            controller::Config {
                theta_max: t(config.theta_max),
                v_max: Some(t(config.v_max)),
            },
        )?;
        let dt = config.dt();
        let zero = L::T::ZERO;
        Ok(ControlLoop {
            law,
            x_per_count: t(config.x_per_count),
            theta_per_count: t(config.theta_per_count),
            dt: t(dt),
            inv_supply: t(1.0 / config.v_supply),
            x_rate: VelocityFilter::new(config.x_per_count, dt, config.velocity_cutoff_hz),
            theta_rate: VelocityFilter::new(config.theta_per_count, dt, config.velocity_cutoff_hz),
            state: State::new(zero, zero, zero, zero),
            last: None,
            fault: None,
            last_error: None,
            count_limit: Counts {
                x: config.count_limit(config.max_rate[0], config.x_per_count),
                theta: config.count_limit(config.max_rate[1], config.theta_per_count),
            },
            prev: None,
            prev_seq: None,
        })
    }

    /// The sample checks: a sequence gap ([`Fault::MissedSample`]) or a count change beyond
    /// the channel's limit ([`Fault::CountJump`]) against the previous sample.
    fn check_sample(&mut self, counts: Counts, seq: Option<u32>) -> Option<Fault> {
        let missed = matches!((self.prev_seq, seq), (Some(p), Some(s)) if s != p.wrapping_add(1));
        let jump = self.prev.is_some_and(|p| {
            let over = |now: i32, before: i32, limit: i32| {
                now.wrapping_sub(before).unsigned_abs() > limit.unsigned_abs()
            };
            over(counts.x, p.x, self.count_limit.x)
                || over(counts.theta, p.theta, self.count_limit.theta)
        });
        self.prev = Some(counts);
        self.prev_seq = seq;
        if missed {
            Some(Fault::MissedSample)
        } else if jump {
            Some(Fault::CountJump)
        } else {
            None
        }
    }

    /// One control period on counts already read: the command to apply until the next one.
    pub fn step(&mut self, counts: Counts) -> Command<L::T> {
        self.step_sample(counts, None)
    }

    /// [`ControlLoop::step`] with the sample's sequence number (see [`Sensors::sequence`]).
    /// Before the law runs, the sample is checked against the previous one: a sequence gap is
    /// [`Fault::MissedSample`], a count change beyond [`Config::max_rate`] is
    /// [`Fault::CountJump`]; both latch like every fault.
    pub fn step_sample(&mut self, counts: Counts, seq: Option<u32>) -> Command<L::T> {
        let bad_sample = self.check_sample(counts, seq);
        let x = L::T::from_i32(counts.x) * self.x_per_count;
        let theta = L::T::from_i32(counts.theta) * self.theta_per_count;
        let x_dot = self.x_rate.update(counts.x);
        let theta_dot = self.theta_rate.update(counts.theta);
        self.state = State::new(x, theta, x_dot, theta_dot);
        if let (None, Some(f)) = (self.fault, bad_sample) {
            self.fault = Some(f);
        }
        if let Some(f) = self.fault {
            return Command::off(f);
        }
        match self.law.step(&self.state, self.dt) {
            Ok(s) => {
                self.last = Some(s);
                let status = if s.saturated {
                    Status::Saturated
                } else {
                    Status::Running
                };
                Command {
                    volts: s.v,
                    duty: s.v * self.inv_supply,
                    status,
                }
            }
            Err(e) => {
                let f = fault_of(&e);
                self.last_error = Some(e);
                self.fault = Some(f);
                Command::off(f)
            }
        }
    }

    /// One control period on the board: reads `sensors`, [`ControlLoop::step`]s, applies the
    /// command to `actuator` (0 V after a fault), returns the status. Call it from the timer
    /// interrupt at [`Config::rate_hz`].
    pub fn tick<S: Sensors, A: Actuator<L::T>>(
        &mut self,
        sensors: &mut S,
        actuator: &mut A,
    ) -> Status {
        let command = match sensors.read() {
            Ok(counts) => self.step_sample(counts, sensors.sequence()),
            Err(SensorFault) => {
                self.fault = Some(Fault::Sensor);
                Command::off(Fault::Sensor)
            }
        };
        actuator.apply(&command);
        command.status
    }

    /// Restarts: ζ = 0, rate filters from rest, fault cleared. Call it with the pendulum held
    /// upright and still.
    pub fn reset(&mut self) {
        self.law.reset(L::T::ZERO);
        self.x_rate.reset();
        self.theta_rate.reset();
        self.last = None;
        self.fault = None;
        self.last_error = None;
        self.prev = None;
        self.prev_seq = None;
    }

    /// The state the law saw at the last period: x, θ from the counts, ẋ, θ̇ estimated.
    pub fn state(&self) -> State<L::T> {
        self.state
    }

    /// The integral state ζ (for the next period).
    pub fn zeta(&self) -> L::T {
        self.law.zeta()
    }

    /// The last successful law step (voltage before saturation, ζ used, u1, H_d).
    pub fn last_step(&self) -> Option<Step<L::T>> {
        self.last
    }

    /// The latched fault, if any.
    pub fn fault(&self) -> Option<Fault> {
        self.fault
    }

    /// The law's error behind a latched fault (with the offending value), if it came from
    /// the law.
    pub fn last_error(&self) -> Option<StepError> {
        self.last_error
    }

    /// The control period (s), in the loop's float type.
    pub fn dt(&self) -> L::T {
        self.dt
    }

    /// The law (for its diagnostics).
    pub fn law(&self) -> &controller::IIdaPbc<L> {
        &self.law
    }
}
