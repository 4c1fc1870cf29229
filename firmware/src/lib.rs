#![no_std]
#![forbid(unsafe_code)]
#![warn(missing_docs)]
//! The firmware core for any generated 2-DOF model: the f32 iIDA-PBC on encoder counts, at a
//! fixed rate, with no heap and no panic. A board crate depends on it (`examples/board-mps2`
//! is one) and supplies two traits. See `docs/firmware.md`.
//!
//! * [`systems`] holds the standalone files that `idapbc codegen --float f32` writes, one per
//!   system ([`systems::uips`] for the cart-pole), checked in and kept equal to a fresh
//!   generation by `tests/drift.rs`.
//! * [`ControlLoop`] turns encoder counts into a saturated voltage (and a PWM duty): the
//!   configuration coordinates from the counts, their rates from a filtered difference
//!   ([`velocity`]), one iIDA-PBC step of [`controller::IIdaPbc`] (saturation with
//!   conditional-integration anti-windup on ζ, the model's domain guard, non-finite checks) on
//!   the generated model, every error a [`Status`], never a panic.
//! * A board provides two traits: [`Sensors`] (read the encoders) and [`Actuator`] (apply a
//!   [`Command`]), and calls [`ControlLoop::tick`] from a timer at [`Config::rate_hz`].
//!   With the feature `embedded-hal`, `hal::HBridge` is an [`Actuator`] for an H-bridge on an
//!   embedded-hal 1.0 PWM channel and direction pins.
//! * Before the law runs, every sample is checked against the previous one: a count that
//!   moved by more than [`Config::max_rate`] allows is [`Fault::CountJump`], a gap in the
//!   board's sample sequence ([`Sensors::sequence`]) is [`Fault::MissedSample`].
//!
//! The crate knows nothing of the processor-in-the-loop rig: its wire format is the crate
//! `idapbc-pil-protocol` (`pil-protocol/`), shared by the QEMU board (`examples/board-mps2`)
//! and the host (`tools/pil`).
//!
//! ```
//! use idapbc_firmware::systems::uips::{Model, Params};
//! use idapbc_firmware::{
//!     Actuator, ActuatorFault, Command, Config, ControlLoop, Counts, SensorFault, Sensors,
//! };
//!
//! struct Encoders { x: i32, theta: i32 }
//! impl Sensors for Encoders {
//!     fn read(&mut self) -> Result<Counts, SensorFault> {
//!         Ok([self.x, self.theta])                      // a board reads its timers here
//!     }
//! }
//! struct Pwm { duty: f32 }
//! impl Actuator<f32> for Pwm {
//!     fn apply(&mut self, c: &Command<f32>) -> Result<(), ActuatorFault> {
//!         self.duty = c.duty;                            // a board sets its H-bridge here
//!         Ok(())                                         // (or `hal::HBridge`, embedded-hal)
//!     }
//! }
//!
//! // 4096 counts/rev on both encoders, x behind the r = 0.019099 m pulley, 12 V.
//! let r = 0.019099;
//! let cfg = Config::from_encoders(1000.0, [4096, 4096], [core::f64::consts::TAU * r, core::f64::consts::TAU], 12.0);
//! let mut ctl = ControlLoop::<Model>::new(&Params::DEFAULT, &cfg).unwrap();
//! let (mut enc, mut pwm) = (Encoders { x: 0, theta: 100 }, Pwm { duty: 0.0 });
//! let status = ctl.tick(&mut enc, &mut pwm);              // once per timer interrupt
//! assert!(!status.is_fault() && pwm.duty.abs() <= 1.0);
//! ```

#[cfg(feature = "std")]
extern crate std;

#[cfg(feature = "embedded-hal")]
pub mod hal;
pub mod swingup;
pub mod systems;
pub mod velocity;

use core::fmt;

pub use controller::{Law, ParamError, Real, Step, StepError};
use swingup::Supervisor;
pub use swingup::{Mode, Region, SwingUpConfig};
use velocity::VelocityFilter;

/// The float types a [`ControlLoop`] runs in: f32 (the firmware) and f64 (its twin, for
/// comparison).
pub trait Float: Real {
    /// The unit roundoff (half the machine epsilon): every rounding is within this relative
    /// error (the bounds of [`Region::contains`]).
    const UNIT_ROUNDOFF: Self;
    /// An encoder count (difference) as this float.
    fn from_i32(v: i32) -> Self;
}

impl Float for f32 {
    const UNIT_ROUNDOFF: f32 = f32::EPSILON / 2.0;
    #[inline]
    fn from_i32(v: i32) -> f32 {
        // Exact below 2^24 counts; one rounding above.
        v as f32
    }
}

impl Float for f64 {
    const UNIT_ROUNDOFF: f64 = f64::EPSILON / 2.0;
    #[inline]
    fn from_i32(v: i32) -> f64 {
        f64::from(v)
    }
}

/// One sample of the encoders on the two configuration coordinates, in the model's `STATE`
/// order (the cart-pole: `[x, theta]`), in counts from the reference pose (the design's q*,
/// e.g. θ = 0 upright), positive in the directions of the model.
pub type Counts = [i32; 2];

/// The sensors could not be read (a board-defined failure: encoder error flag, bus error).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct SensorFault;

/// The board's encoders. Called once per control period, from [`ControlLoop::tick`].
pub trait Sensors {
    /// The encoder counts of this sample, latched as close together in time as the hardware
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

/// The motor drive could not be set (a board-defined failure: a PWM or GPIO driver error).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct ActuatorFault;

/// The board's motor drive. Called once per control period, from [`ControlLoop::tick`],
/// also after a fault (with 0 V).
pub trait Actuator<T> {
    /// Applies `command`: `volts` in `[−v_max, v_max]`, or equivalently `duty` in `[−1, 1]`
    /// of the supply. An error latches [`Fault::Actuator`]: the loop then asks for 0 V.
    fn apply(&mut self, command: &Command<T>) -> Result<(), ActuatorFault>;
}

/// Why the loop is not running the law. Latched: the output stays 0 V until
/// [`ControlLoop::reset`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Fault {
    /// A guarded coordinate left the law's certified domain (the cart-pole: the pendulum has
    /// fallen, Remark 3).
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
    /// [`Actuator::apply`] failed: the drive may not be doing what the law asked.
    Actuator,
    /// After the hand-over from the swing-up, the state left the certified region
    /// ([`ControlLoop::with_swingup`] without `recover`).
    LeftRegion,
}

/// What one control period did.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Status {
    /// The law's voltage is applied as is.
    Running,
    /// The voltage is clipped at ±v_max; ζ was held if integrating would wind it up.
    Saturated,
    /// The swing-up has the loop ([`ControlLoop::with_swingup`]): its voltage, saturated at
    /// ±v_max, is applied.
    SwingUp,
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
    /// sample, 8 actuator fault, 9 swing-up, 10 left the certified region.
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
            Status::Fault(Fault::Actuator) => 8,
            Status::SwingUp => 9,
            Status::Fault(Fault::LeftRegion) => 10,
        }
    }
}

impl fmt::Display for Fault {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Fault::OutOfDomain => "a guarded coordinate left the law's certified domain",
            Fault::NonFiniteInput => "non-finite measurement, rate estimate or zeta",
            Fault::NonFiniteOutput => "the law produced a non-finite voltage or zeta",
            Fault::Sensor => "the encoders could not be read",
            Fault::CountJump => "an encoder count jumped by more than max_rate allows",
            Fault::MissedSample => "a sample was missed or repeated (sequence gap)",
            Fault::Actuator => "the motor drive could not be set",
            Fault::LeftRegion => "the state left the certified region after the hand-over",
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

impl fmt::Display for ActuatorFault {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str("the motor drive could not be set")
    }
}

#[cfg(feature = "std")]
impl std::error::Error for ActuatorFault {}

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
/// [`ControlLoop::new`] (in f64; nothing of it is f64 per step). The law's domain guard is the
/// model's (its certified domain), not a setting.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Config {
    /// The control rate (Hz): [`ControlLoop::tick`] is called every `1/rate_hz` s.
    pub rate_hz: f64,
    /// Each configuration coordinate per count (m or rad), in `STATE` order.
    pub per_count: [f64; 2],
    /// Cut-off of the rate filters (Hz), below the Nyquist rate `rate_hz / 2`
    /// (see [`velocity`]).
    pub velocity_cutoff_hz: f64,
    /// Saturation of the commanded voltage (V), at most `v_supply`.
    pub v_max: f64,
    /// The H-bridge supply (V): `duty = volts / v_supply`.
    pub v_supply: f64,
    /// Push the voltage past the motor's dead zone before saturating it (see
    /// [`controller::DeadZone`]); `None` for none.
    pub dead_zone: Option<controller::DeadZone<f64>>,
    /// The largest plausible rate of each configuration coordinate, in its SI unit per second
    /// and in `STATE` order: a count that changes by more than
    /// `max_rate / (per_count · rate_hz)` (rounded up, at least 1) between two consecutive
    /// samples is [`Fault::CountJump`]. `f64::INFINITY` turns a channel's check off. A board
    /// sets its rig's limits with [`Config::with_max_rate`].
    pub max_rate: [f64; 2],
}

impl Config {
    /// The rate filters' default cut-off (Hz). See `docs/firmware.md` for how it was chosen.
    pub const DEFAULT_VELOCITY_CUTOFF_HZ: f64 = 50.0;

    /// The count change per period that [`Config::from_encoders`]'s default `max_rate`
    /// allows: 2^15 − 1, the largest step a 16-bit hardware counter (a timer in encoder mode)
    /// can report unambiguously between two reads. Beyond it the reading is corrupt whatever
    /// the rig; a rig's own limits are tighter ([`Config::with_max_rate`]).
    pub const DEFAULT_MAX_COUNT_STEP: f64 = 32767.0;

    /// Encoders of `counts_per_rev` on the two configuration coordinates, where one revolution
    /// measures `per_rev` (2π for an angle, the pulley's circumference for a cart), a supply of
    /// `v_supply` volts that is also the saturation, the default cut-off, and a `max_rate` of
    /// [`Config::DEFAULT_MAX_COUNT_STEP`] counts per period.
    pub fn from_encoders(
        rate_hz: f64,
        counts_per_rev: [u32; 2],
        per_rev: [f64; 2],
        v_supply: f64,
    ) -> Config {
        let per_count = [0, 1].map(|i| per_rev[i] / f64::from(counts_per_rev[i]));
        Config {
            rate_hz,
            per_count,
            velocity_cutoff_hz: Self::DEFAULT_VELOCITY_CUTOFF_HZ.min(0.4 * rate_hz),
            v_max: v_supply,
            v_supply,
            dead_zone: None,
            max_rate: per_count.map(|r| Self::DEFAULT_MAX_COUNT_STEP * r * rate_hz),
        }
    }

    /// The same configuration with the rig's largest plausible rates (see
    /// [`Config::max_rate`]).
    #[must_use]
    pub fn with_max_rate(self, max_rate: [f64; 2]) -> Config {
        Config { max_rate, ..self }
    }

    /// The largest count change per period that a `max_rate` allows on a channel of
    /// `per_count` (SI units per count): ⌈max_rate / (per_count · rate_hz)⌉, at least 1,
    /// saturated at `i32::MAX` (no check).
    pub fn count_limit(&self, max_rate: f64, per_count: f64) -> i32 {
        let n = libm::ceil(max_rate / (per_count * self.rate_hz));
        if n >= f64::from(i32::MAX) || n.is_nan() {
            i32::MAX
        } else if n < 1.0 {
            1
        } else {
            n as i32
        }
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
        positive("per_count[0]", self.per_count[0])?;
        positive("per_count[1]", self.per_count[1])?;
        positive("velocity_cutoff_hz", self.velocity_cutoff_hz)?;
        positive("v_max", self.v_max)?;
        positive("v_supply", self.v_supply)?;
        for (name, r) in [
            ("max_rate[0]", self.max_rate[0]),
            ("max_rate[1]", self.max_rate[1]),
        ] {
            if r.is_nan() || r <= 0.0 {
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
        Ok(())
    }
}

/// The firmware's control loop: encoder counts in, a saturated voltage out, once per period.
///
/// `L` is the generated model: a standalone f32 file of [`systems`] on the target, or any
/// other [`controller::Law`] of a 2-DOF model (the tests run `controller`'s f64 models as the
/// f64 twins).
///
/// Per period ([`ControlLoop::step`]): q_i = n_i · per_count_i from the counts; q̇_i from the
/// [`velocity`] filters; then one [`controller::IIdaPbc::step`] with dt = 1/rate: v from ζ_k,
/// ζ_{k+1} = ζ_k + dt ζ̇_k unless the voltage is saturated and integrating would push it
/// further out (conditional integration). A failed step leaves ζ as it was, latches the
/// [`Fault`] and outputs 0 V from then on; the rate filters keep tracking the counts. Before
/// the law, the sample is checked against the previous one ([`ControlLoop::step_sample`]).
#[derive(Clone, Debug)]
pub struct ControlLoop<L: Law> {
    law: controller::IIdaPbc<L>,
    per_count: [L::T; 2],
    dt: L::T,
    inv_supply: L::T,
    rates: [VelocityFilter<L::T>; 2],
    state: L::State,
    last: Option<Step<L::T>>,
    fault: Option<Fault>,
    last_error: Option<StepError>,
    /// [`Config::count_limit`] of each channel.
    count_limit: Counts,
    /// The previous sample's counts and sequence number (none after a reset).
    prev: Option<Counts>,
    prev_seq: Option<u32>,
    /// The swing-up and its hand-over ([`ControlLoop::with_swingup`]).
    supervisor: Option<Supervisor<L::T>>,
}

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
    /// parameter-only values, and starts at rest with ζ = 0. The model must be a 2-DOF one
    /// (four state inputs).
    pub fn new(params: &L::Params, config: &Config) -> Result<Self, ParamError> {
        config.validate()?;
        if L::STATE.len() != 4 {
            return Err(ParamError {
                name: "STATE_LEN",
                value: L::STATE.len() as f64,
                requirement: "4: the loop reads two encoders (a 2-DOF model)",
            });
        }
        let t = |v: f64| L::T::from_f64(v);
        let law = controller::IIdaPbc::new(
            params,
            controller::Config {
                v_max: Some(t(config.v_max)),
                dead_zone: config.dead_zone.map(|d| controller::DeadZone {
                    v_dz: t(d.v_dz),
                    band: t(d.band),
                    centre: d.centre,
                }),
            },
        )?;
        let dt = config.dt();
        let filter =
            |i: usize| VelocityFilter::new(config.per_count[i], dt, config.velocity_cutoff_hz);
        Ok(ControlLoop {
            law,
            per_count: config.per_count.map(t),
            dt: t(dt),
            inv_supply: t(1.0 / config.v_supply),
            rates: [filter(0), filter(1)],
            state: L::State::default(),
            last: None,
            fault: None,
            last_error: None,
            count_limit: [0, 1]
                .map(|i| config.count_limit(config.max_rate[i], config.per_count[i])),
            prev: None,
            prev_seq: None,
            supervisor: None,
        })
    }

    /// [`ControlLoop::new`], starting in the model's swing-up: the loop hands over to
    /// iIDA-PBC at the first sample whose state (with ζ = ζ*) is inside `swingup`'s region, and
    /// at no other time (see [`swingup`]). The model must have a swing-up (its design module
    /// declares `core.swingup_gains`).
    pub fn with_swingup(
        params: &L::Params,
        config: &Config,
        swingup: &SwingUpConfig,
    ) -> Result<Self, ParamError> {
        let mut ctl = Self::new(params, config)?;
        if !matches!(ctl.law.swingup(&L::State::default()), Ok(Some(_))) {
            return Err(ParamError {
                name: "swingup",
                value: 0.0,
                requirement: "a model with a swing-up (its module declares core.swingup_gains)",
            });
        }
        let sv = Supervisor::new(swingup, config.per_count)?;
        ctl.law.reset(sv.zeta_star);
        ctl.supervisor = Some(sv);
        Ok(ctl)
    }

    /// The sample checks: a sequence gap ([`Fault::MissedSample`]) or a count change beyond
    /// the channel's limit ([`Fault::CountJump`]) against the previous sample.
    fn check_sample(&mut self, counts: Counts, seq: Option<u32>) -> Option<Fault> {
        let missed = matches!((self.prev_seq, seq), (Some(p), Some(s)) if s != p.wrapping_add(1));
        let jump = self.prev.is_some_and(|p| {
            counts
                .iter()
                .zip(&p)
                .zip(&self.count_limit)
                .any(|((&now, &before), &limit)| {
                    now.wrapping_sub(before).unsigned_abs() > limit.unsigned_abs()
                })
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
        let seen = match &self.supervisor {
            Some(sv) => sv.view(counts),
            None => counts,
        };
        for (i, (&n, rate)) in counts.iter().zip(&mut self.rates).enumerate() {
            // The rates follow the raw counts (a wrapped angle's jump is not a rate).
            let r = rate.update(n);
            let s = self.state.as_mut();
            // The state has four entries (checked at construction): q_i, then q̇_i at i + 2.
            if let Some(q) = s.get_mut(i) {
                *q = L::T::from_i32(seen[i]) * self.per_count[i];
            }
            if let Some(q_dot) = s.get_mut(i + 2) {
                *q_dot = r;
            }
        }
        if let (None, Some(f)) = (self.fault, bad_sample) {
            self.fault = Some(f);
        }
        if let Some(f) = self.fault {
            return Command::off(f);
        }
        if self.supervisor.is_some() {
            return self.supervised(seen);
        }
        self.balance()
    }

    /// One period of iIDA-PBC on the state.
    fn balance(&mut self) -> Command<L::T> {
        match self.law.step(&self.state, self.dt) {
            Ok(s) => {
                self.last = Some(s);
                let status = if s.saturated {
                    Status::Saturated
                } else {
                    Status::Running
                };
                self.command(s.v, status)
            }
            Err(e) => self.law_fault(e),
        }
    }

    fn command(&self, volts: L::T, status: Status) -> Command<L::T> {
        Command {
            volts,
            duty: volts * self.inv_supply,
            status,
        }
    }

    fn law_fault(&mut self, e: StepError) -> Command<L::T> {
        let f = fault_of(&e);
        self.last_error = Some(e);
        self.fault = Some(f);
        Command::off(f)
    }

    /// A period with the supervisor: the hand-over test, then the swing-up or the law.
    fn supervised(&mut self, seen: Counts) -> Command<L::T> {
        let Some(sv) = self.supervisor.as_mut() else {
            return self.balance();
        };
        if sv.mode == Mode::SwingUp && sv.may_take_over(self.state.as_ref()) {
            sv.take_over(seen);
            let zeta_star = sv.zeta_star;
            if let Some((i, star)) = sv.free {
                // The free coordinate from its new origin: at x*'s count.
                let q_star = L::T::from_i32(star) * self.per_count[i];
                if let Some(q) = self.state.as_mut().get_mut(i) {
                    *q = q_star;
                }
            }
            self.law.reset(zeta_star);
        }
        match sv.mode {
            Mode::SwingUp => self.swing(),
            Mode::Balance => {
                let c = self.balance();
                let Some(sv) = self.supervisor.as_mut() else {
                    return c;
                };
                let Some(s) = self.last else {
                    return c;
                };
                if c.status.is_fault()
                    || sv
                        .region
                        .contains(&Supervisor::x(self.state.as_ref(), s.zeta))
                {
                    return c;
                }
                if sv.recover {
                    sv.mode = Mode::SwingUp;
                    return self.swing();
                }
                self.fault = Some(Fault::LeftRegion);
                Command::off(Fault::LeftRegion)
            }
        }
    }

    /// One period of the swing-up (saturated at v_max); ζ stays at ζ*.
    fn swing(&mut self) -> Command<L::T> {
        self.last = None;
        match self.law.swingup(&self.state) {
            Ok(Some(s)) => self.command(s.v, Status::SwingUp),
            // `with_swingup` checked that the model has one; were it gone, no voltage is valid.
            Ok(None) => {
                self.fault = Some(Fault::NonFiniteOutput);
                Command::off(Fault::NonFiniteOutput)
            }
            Err(e) => self.law_fault(e),
        }
    }

    /// One control period on the board: reads `sensors`, [`ControlLoop::step`]s, applies the
    /// command to `actuator` (0 V after a fault), returns the status. Call it from the timer
    /// interrupt at [`Config::rate_hz`].
    ///
    /// If the sensors fail, [`Fault::Sensor`] latches; if the actuator refuses a command,
    /// [`Fault::Actuator`] does. Either way a fault latched before is kept: the first cause
    /// is the one reported. When the actuator refuses, 0 V is applied at once, best effort: a
    /// drive that fails again is left as it is, and the status says why the loop stopped.
    pub fn tick<S: Sensors, A: Actuator<L::T>>(
        &mut self,
        sensors: &mut S,
        actuator: &mut A,
    ) -> Status {
        let command = match sensors.read() {
            Ok(counts) => self.step_sample(counts, sensors.sequence()),
            // A fault latched earlier is the first cause and stays the one reported: a
            // sensor that fails afterwards is a consequence to be read from the board.
            Err(SensorFault) => Command::off(*self.fault.get_or_insert(Fault::Sensor)),
        };
        match actuator.apply(&command) {
            Ok(()) => command.status,
            Err(ActuatorFault) => {
                let fault = *self.fault.get_or_insert(Fault::Actuator);
                let off = Command::off(fault);
                if command != off {
                    // Best effort: the status already says the drive failed.
                    let _ = actuator.apply(&off);
                }
                off.status
            }
        }
    }

    /// Restarts: ζ = 0, rate filters from rest, fault cleared. Call it with the system held
    /// at its reference pose and still.
    pub fn reset(&mut self) {
        self.law.reset(L::T::ZERO);
        for r in &mut self.rates {
            r.reset();
        }
        self.last = None;
        self.fault = None;
        self.last_error = None;
        self.prev = None;
        self.prev_seq = None;
        if let Some(sv) = &mut self.supervisor {
            sv.mode = Mode::SwingUp;
            sv.origin = 0;
            self.law.reset(sv.zeta_star);
        }
    }

    /// Which law has the loop, with a swing-up ([`ControlLoop::with_swingup`]).
    pub fn mode(&self) -> Option<Mode> {
        self.supervisor.as_ref().map(|s| s.mode)
    }

    /// The state the law saw at the last period: q from the counts, q̇ estimated.
    pub fn state(&self) -> L::State {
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
