//! `hal::HBridge` (feature `embedded-hal`) on a fake PWM channel and fake pins that log every
//! call: the duty and direction it sets, the order of the calls on a reversal, and a driver
//! error becoming the loop's latched `Fault::Actuator` at 0 V.
//!
//!     cargo test -p idapbc-firmware --features embedded-hal --test hal

use std::cell::RefCell;
use std::convert::Infallible;
use std::f64::consts::TAU;
use std::rc::Rc;

use embedded_hal::digital::{self, OutputPin};
use embedded_hal::pwm::{self, SetDutyCycle};
use idapbc_firmware::hal::{HBridge, HBridgeError, OnePin, TwoPins};
use idapbc_firmware::systems::uips::{Model, Params};
use idapbc_firmware::{
    Actuator, ActuatorFault, Command, Config, ControlLoop, Counts, Fault, SensorFault, Sensors,
    Status,
};

/// What the hardware saw, in order.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Event {
    Duty(u16),
    Pin(char, bool),
}

type Log = Rc<RefCell<Vec<Event>>>;

#[derive(Debug)]
struct FakeError;

impl pwm::Error for FakeError {
    fn kind(&self) -> pwm::ErrorKind {
        pwm::ErrorKind::Other
    }
}

impl digital::Error for FakeError {
    fn kind(&self) -> digital::ErrorKind {
        digital::ErrorKind::Other
    }
}

/// A PWM channel of `max` steps that fails once `fail_after` more calls have succeeded.
struct FakePwm {
    max: u16,
    log: Log,
    fail_after: Rc<RefCell<Option<usize>>>,
}

impl pwm::ErrorType for FakePwm {
    type Error = FakeError;
}

impl SetDutyCycle for FakePwm {
    fn max_duty_cycle(&self) -> u16 {
        self.max
    }

    fn set_duty_cycle(&mut self, duty: u16) -> Result<(), FakeError> {
        let mut f = self.fail_after.borrow_mut();
        match *f {
            Some(0) => return Err(FakeError),
            Some(ref mut n) => *n -= 1,
            None => {}
        }
        self.log.borrow_mut().push(Event::Duty(duty));
        Ok(())
    }
}

struct FakePin {
    name: char,
    log: Log,
    broken: Rc<RefCell<bool>>,
}

impl digital::ErrorType for FakePin {
    type Error = FakeError;
}

impl OutputPin for FakePin {
    fn set_low(&mut self) -> Result<(), FakeError> {
        self.set(false)
    }

    fn set_high(&mut self) -> Result<(), FakeError> {
        self.set(true)
    }
}

impl FakePin {
    fn set(&mut self, high: bool) -> Result<(), FakeError> {
        if *self.broken.borrow() {
            return Err(FakeError);
        }
        self.log.borrow_mut().push(Event::Pin(self.name, high));
        Ok(())
    }
}

/// A pin that cannot fail, as many HALs' are.
struct GoodPin;

impl digital::ErrorType for GoodPin {
    type Error = Infallible;
}

impl OutputPin for GoodPin {
    fn set_low(&mut self) -> Result<(), Infallible> {
        Ok(())
    }

    fn set_high(&mut self) -> Result<(), Infallible> {
        Ok(())
    }
}

struct Rig {
    log: Log,
    pwm_fail_after: Rc<RefCell<Option<usize>>>,
    pin_broken: Rc<RefCell<bool>>,
}

impl Rig {
    fn new() -> Rig {
        Rig {
            log: Rc::default(),
            pwm_fail_after: Rc::default(),
            pin_broken: Rc::default(),
        }
    }

    fn pwm(&self, max: u16) -> FakePwm {
        FakePwm {
            max,
            log: self.log.clone(),
            fail_after: self.pwm_fail_after.clone(),
        }
    }

    fn pin(&self, name: char) -> FakePin {
        FakePin {
            name,
            log: self.log.clone(),
            broken: self.pin_broken.clone(),
        }
    }

    fn take(&self) -> Vec<Event> {
        std::mem::take(&mut *self.log.borrow_mut())
    }
}

fn command(duty: f32) -> Command<f32> {
    Command {
        volts: 12.0 * duty,
        duty,
        status: Status::Running,
    }
}

#[test]
fn the_duty_sets_the_level_and_a_reversal_zeroes_the_pwm_before_the_pin_switches() {
    use Event::*;
    let rig = Rig::new();
    let mut hb = HBridge::new(rig.pwm(1000), OnePin(rig.pin('d')));
    hb.apply(&command(0.25)).unwrap();
    // The first non-zero command sets the direction (unknown before), PWM at 0 meanwhile.
    assert_eq!(rig.take(), [Duty(0), Pin('d', true), Duty(250)]);
    hb.apply(&command(0.5004)).unwrap();
    // Same direction: the level only (rounded to the nearest step).
    assert_eq!(rig.take(), [Duty(500)]);
    hb.apply(&command(-1.0)).unwrap();
    assert_eq!(rig.take(), [Duty(0), Pin('d', false), Duty(1000)]);
    // 0 V (a fault's command): the PWM off, the direction left as it was.
    hb.apply(&command(0.0)).unwrap();
    assert_eq!(rig.take(), [Duty(0)]);
    hb.apply(&command(-0.1)).unwrap();
    assert_eq!(rig.take(), [Duty(100)]);
    assert_eq!(hb.last_error(), None);
}

#[test]
fn two_direction_pins_are_never_both_high() {
    use Event::*;
    let rig = Rig::new();
    let mut hb = HBridge::new(rig.pwm(u16::MAX), TwoPins(rig.pin('a'), rig.pin('b')));
    let mut high = [false, false];
    for duty in [0.3, -0.3, 0.7, -1.0, 1.0] {
        hb.apply(&command(duty)).unwrap();
        let ev = rig.take();
        for e in &ev {
            if let Pin(name, h) = *e {
                high[usize::from(name == 'b')] = h;
                assert!(!(high[0] && high[1]), "both pins high after {ev:?}");
            }
        }
        assert_eq!(high, [duty > 0.0, duty < 0.0], "after duty {duty}: {ev:?}");
        let level = (f32::from(u16::MAX) * duty.abs()).round() as u16;
        assert_eq!(ev.last(), Some(&Duty(level)));
    }
    // An infallible pin works the same way.
    let mut hb = HBridge::new(rig.pwm(100), OnePin(GoodPin));
    hb.apply(&command(-0.5)).unwrap();
    assert_eq!(rig.take(), [Duty(0), Duty(50)]);
}

/// The cart-pole's rig (as in `control_loop.rs`), the pendulum off upright: the law drives.
fn cfg() -> Config {
    Config::from_encoders(1000.0, [4096, 4096], [TAU * 0.019099, TAU], 12.0)
        .with_max_rate([10.0, 50.0])
}

struct Fixed(Counts);

impl Sensors for Fixed {
    fn read(&mut self) -> Result<Counts, SensorFault> {
        Ok(self.0)
    }
}

struct Failing;

impl Sensors for Failing {
    fn read(&mut self) -> Result<Counts, SensorFault> {
        Err(SensorFault)
    }
}

const COUNTS: Counts = [0, 70];

#[test]
fn a_pwm_error_latches_the_actuator_fault_at_zero_volts() {
    let rig = Rig::new();
    let mut hb = HBridge::new(rig.pwm(1000), OnePin(rig.pin('d')));
    let mut ctl = ControlLoop::<Model>::new(&Params::DEFAULT, &cfg()).unwrap();
    let st = ctl.tick(&mut Fixed(COUNTS), &mut hb);
    assert!(!st.is_fault());
    let level = match rig.take().last() {
        Some(Event::Duty(l)) => *l,
        e => panic!("the last event is not a duty: {e:?}"),
    };
    assert!(level > 0, "the law drives the motor");

    // From now on every duty write fails: the fault latches; the loop's retry at 0 V fails
    // too, and the status still says why the loop stopped.
    *rig.pwm_fail_after.borrow_mut() = Some(0);
    let st = ctl.tick(&mut Fixed(COUNTS), &mut hb);
    assert_eq!(st, Status::Fault(Fault::Actuator));
    assert_eq!(st.code(), 8);
    assert_eq!(ctl.fault(), Some(Fault::Actuator));
    assert_eq!(hb.last_error(), Some(HBridgeError::Pwm));
    assert_eq!(rig.take(), []);
    *rig.pwm_fail_after.borrow_mut() = None;
    // Latched: good samples and a working drive keep it at 0.
    for _ in 0..3 {
        let st = ctl.tick(&mut Fixed(COUNTS), &mut hb);
        assert_eq!(st, Status::Fault(Fault::Actuator));
        assert_eq!(rig.take(), [Event::Duty(0)]);
    }
    // After a reset the loop drives again.
    ctl.reset();
    hb.clear_error();
    assert!(!ctl.tick(&mut Fixed(COUNTS), &mut hb).is_fault());
    assert_eq!(rig.take().last(), Some(&Event::Duty(level)));
}

#[test]
fn a_failed_command_is_followed_by_zero_volts_and_a_pin_error_is_named() {
    let rig = Rig::new();
    let mut hb = HBridge::new(rig.pwm(1000), OnePin(rig.pin('d')));
    let mut ctl = ControlLoop::<Model>::new(&Params::DEFAULT, &cfg()).unwrap();
    // The direction pin is broken from the start: the first command (PWM 0, then the pin)
    // fails at the pin; the loop's retry at 0 V needs no pin and goes through.
    *rig.pin_broken.borrow_mut() = true;
    let st = ctl.tick(&mut Fixed(COUNTS), &mut hb);
    assert_eq!(st, Status::Fault(Fault::Actuator));
    assert_eq!(hb.last_error(), Some(HBridgeError::Direction));
    assert_eq!(rig.take(), [Event::Duty(0), Event::Duty(0)]);
}

#[test]
fn an_earlier_fault_is_kept_when_the_drive_also_fails() {
    let rig = Rig::new();
    let mut hb = HBridge::new(rig.pwm(1000), OnePin(rig.pin('d')));
    let mut ctl = ControlLoop::<Model>::new(&Params::DEFAULT, &cfg()).unwrap();
    assert!(!ctl.tick(&mut Fixed(COUNTS), &mut hb).is_fault());
    assert_eq!(
        ctl.tick(&mut Failing, &mut hb),
        Status::Fault(Fault::Sensor)
    );
    // The PWM now fails for good: the status still names the first cause.
    *rig.pwm_fail_after.borrow_mut() = Some(0);
    let st = ctl.tick(&mut Fixed(COUNTS), &mut hb);
    assert_eq!(st, Status::Fault(Fault::Sensor));
    assert_eq!(ctl.fault(), Some(Fault::Sensor));
    assert_eq!(hb.last_error(), Some(HBridgeError::Pwm));
}

/// A board's own actuator that fails: the same latching, without embedded-hal.
#[test]
fn any_actuator_error_latches() {
    struct Broken(u32);
    impl Actuator<f32> for Broken {
        fn apply(&mut self, c: &Command<f32>) -> Result<(), ActuatorFault> {
            self.0 += 1;
            if c.volts == 0.0 {
                Ok(())
            } else {
                Err(ActuatorFault)
            }
        }
    }
    let mut ctl = ControlLoop::<Model>::new(&Params::DEFAULT, &cfg()).unwrap();
    let mut drive = Broken(0);
    assert_eq!(
        ctl.tick(&mut Fixed(COUNTS), &mut drive),
        Status::Fault(Fault::Actuator)
    );
    // The refused command, then 0 V.
    assert_eq!(drive.0, 2);
}
