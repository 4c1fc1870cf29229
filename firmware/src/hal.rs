//! An [`Actuator`] on the embedded-hal 1.0 traits (feature `embedded-hal`): an H-bridge whose
//! speed input is a PWM channel ([`SetDutyCycle`]) and whose direction is set by one or two
//! GPIO outputs ([`OutputPin`]). Any error of the PWM or of a pin is an [`ActuatorFault`],
//! which latches [`Fault::Actuator`](crate::Fault::Actuator) in [`ControlLoop::tick`]
//! (0 V from then on); [`HBridge::last_error`] says which part failed.
//!
//! The command's signed duty `d ∈ [−1, 1]` becomes the direction (`d > 0` forward, `d < 0`
//! reverse, `d = 0` keeps the last one) and the PWM level `round(|d| · max_duty_cycle)`, in
//! f32 only (nothing of it is f64). On a change of direction the PWM goes to 0 before the pins
//! switch, so the bridge never drives the old direction with the new duty.
//!
//! [`ControlLoop::tick`]: crate::ControlLoop::tick

use embedded_hal::digital::OutputPin;
use embedded_hal::pwm::SetDutyCycle;

use crate::{Actuator, ActuatorFault, Command};

/// Which part of the bridge refused a command.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum HBridgeError {
    /// The PWM channel ([`SetDutyCycle::set_duty_cycle`]).
    Pwm,
    /// A direction pin ([`OutputPin::set_high`] / [`OutputPin::set_low`]).
    Direction,
}

impl core::fmt::Display for HBridgeError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.write_str(match self {
            HBridgeError::Pwm => "the H-bridge's PWM channel refused a duty cycle",
            HBridgeError::Direction => "an H-bridge direction pin could not be set",
        })
    }
}

#[cfg(feature = "std")]
impl std::error::Error for HBridgeError {}

/// The direction input(s) of an H-bridge.
pub trait Direction {
    /// Sets the bridge to drive forward (`forward`, positive volts) or in reverse.
    fn set(&mut self, forward: bool) -> Result<(), HBridgeError>;
}

/// One direction pin (a phase/enable bridge such as the DRV8838 or a MAX14870): high is
/// forward.
#[derive(Debug)]
pub struct OnePin<P>(pub P);

impl<P: OutputPin> Direction for OnePin<P> {
    fn set(&mut self, forward: bool) -> Result<(), HBridgeError> {
        let r = if forward {
            self.0.set_high()
        } else {
            self.0.set_low()
        };
        r.map_err(|_| HBridgeError::Direction)
    }
}

/// Two direction pins (the IN1/IN2 of an L298-style bridge with the PWM on its enable):
/// forward is `(high, low)`, reverse `(low, high)`. The pin going low switches first, so the
/// two are never both high.
#[derive(Debug)]
pub struct TwoPins<A, B>(pub A, pub B);

impl<A: OutputPin, B: OutputPin> Direction for TwoPins<A, B> {
    fn set(&mut self, forward: bool) -> Result<(), HBridgeError> {
        let r = if forward {
            self.1.set_low().is_ok() && self.0.set_high().is_ok()
        } else {
            self.0.set_low().is_ok() && self.1.set_high().is_ok()
        };
        if r {
            Ok(())
        } else {
            Err(HBridgeError::Direction)
        }
    }
}

/// An H-bridge on a PWM channel `P` and direction pins `D` ([`OnePin`] or [`TwoPins`]).
#[derive(Debug)]
pub struct HBridge<P, D> {
    pwm: P,
    direction: D,
    /// The direction the pins are known to be set to (`None`: unknown, set at the next
    /// non-zero duty).
    forward: Option<bool>,
    last_error: Option<HBridgeError>,
}

impl<P: SetDutyCycle, D: Direction> HBridge<P, D> {
    /// The bridge, its direction unknown until the first non-zero command.
    pub fn new(pwm: P, direction: D) -> Self {
        HBridge {
            pwm,
            direction,
            forward: None,
            last_error: None,
        }
    }

    /// The last error of the PWM or a pin, if any (kept until [`HBridge::clear_error`]).
    pub fn last_error(&self) -> Option<HBridgeError> {
        self.last_error
    }

    /// Forgets the last error (after [`ControlLoop::reset`](crate::ControlLoop::reset)).
    pub fn clear_error(&mut self) {
        self.last_error = None;
    }

    /// The PWM channel and the pins back.
    pub fn release(self) -> (P, D) {
        (self.pwm, self.direction)
    }

    fn set_level(&mut self, level: u16) -> Result<(), HBridgeError> {
        self.pwm
            .set_duty_cycle(level)
            .map_err(|_| HBridgeError::Pwm)
    }

    fn drive(&mut self, duty: f32) -> Result<(), HBridgeError> {
        let max = self.pwm.max_duty_cycle();
        let level = duty_level(duty, max);
        if level == 0 {
            return self.set_level(0);
        }
        let forward = duty > 0.0;
        if self.forward != Some(forward) {
            self.set_level(0)?;
            self.forward = None;
            self.direction.set(forward)?;
            self.forward = Some(forward);
        }
        self.set_level(level)
    }
}

/// `round(|duty| · max)`, at most `max`; 0 for a NaN (the loop never sends one).
fn duty_level(duty: f32, max: u16) -> u16 {
    let x = libm::fabsf(duty) * f32::from(max) + 0.5;
    // `as` saturates (and maps NaN to 0); `min` keeps a |duty| > 1 at full scale.
    (x as u16).min(max)
}

impl<P: SetDutyCycle, D: Direction> Actuator<f32> for HBridge<P, D> {
    fn apply(&mut self, command: &Command<f32>) -> Result<(), ActuatorFault> {
        self.drive(command.duty).map_err(|e| {
            self.last_error = Some(e);
            ActuatorFault
        })
    }
}

#[cfg(test)]
mod tests {
    use super::duty_level;

    #[test]
    fn duty_levels_round_and_clip() {
        assert_eq!(duty_level(0.0, 1000), 0);
        assert_eq!(duty_level(-0.0004, 1000), 0);
        assert_eq!(duty_level(0.0005, 1000), 1);
        assert_eq!(duty_level(-0.5, 1000), 500);
        assert_eq!(duty_level(1.0, u16::MAX), u16::MAX);
        assert_eq!(duty_level(1.5, 1000), 1000);
        assert_eq!(duty_level(f32::NAN, 1000), 0);
    }
}
