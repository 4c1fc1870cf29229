//! Matched disturbance profiles `d(t)`, and voltage offsets at the motor terminals
//! (docs/math/general.md section 1: `ṗ = … + G (u − g_d d)`).

use serde::{Deserialize, Serialize};

/// A disturbance profile. `d` enters the plant as `ṗ = … − G g_d d` (the cart-pole's (9):
/// `ẍ = … − g_d d`).
///
/// All profiles are 0 for `t < t0` and switch on at `t ≥ t0`.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum Disturbance {
    #[default]
    None,
    /// `d(t) = d` for `t ≥ t0` (CS2, CS3).
    Step { d: f64, t0: f64 },
    /// `d(t) = amplitude · sin(omega · t + phase)` for `t ≥ t0`.
    ///
    /// The phase is measured from `t = 0`, not from the onset: the spec's CS4
    /// is `d(t) = 0.2 sin(2t)` from 15 s, i.e. `phase = 0` (so `d` jumps to
    /// `0.2 sin 30 ≈ −0.198` at onset). `sin(ω (t − t0))` is
    /// `phase = −ω t0`.
    Sine {
        amplitude: f64,
        omega: f64,
        t0: f64,
        #[serde(default)]
        phase: f64,
    },
    /// A motor voltage offset `v_d` (V) from `t0` (EXP). It is added to the
    /// commanded voltage before the actuator model; with an ideal actuator it
    /// is the matched disturbance `d = −k_in v_d` (docs/math/uips.md §1), which is what the
    /// trajectory logs in its `d` column.
    VoltageOffset { v_d: f64, t0: f64 },
}

/// An invalid disturbance description.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum DisturbanceError {
    #[error("disturbance field {name} is not finite ({value})")]
    NonFinite { name: &'static str, value: f64 },
    #[error("disturbance onset t0 must be >= 0, got {0}")]
    NegativeOnset(f64),
}

impl Disturbance {
    pub fn validate(&self) -> Result<(), DisturbanceError> {
        let fields: &[(&'static str, f64)] = match self {
            Self::None => &[],
            Self::Step { d, t0 } => &[("d", *d), ("t0", *t0)],
            Self::Sine {
                amplitude,
                omega,
                t0,
                phase,
            } => &[
                ("amplitude", *amplitude),
                ("omega", *omega),
                ("t0", *t0),
                ("phase", *phase),
            ],
            Self::VoltageOffset { v_d, t0 } => &[("v_d", *v_d), ("t0", *t0)],
        };
        for &(name, value) in fields {
            if !value.is_finite() {
                return Err(DisturbanceError::NonFinite { name, value });
            }
        }
        match self.onset() {
            Some(t0) if t0 < 0.0 => Err(DisturbanceError::NegativeOnset(t0)),
            _ => Ok(()),
        }
    }

    /// The switch-on time, where `d(t)` is discontinuous; the integrators
    /// stop and restart there instead of stepping across it.
    pub fn onset(&self) -> Option<f64> {
        match *self {
            Self::None => None,
            Self::Step { t0, .. } | Self::Sine { t0, .. } | Self::VoltageOffset { t0, .. } => {
                Some(t0)
            }
        }
    }

    /// The matched disturbance `d(t)` that enters the plant directly (a force or a torque;
    /// 0 for [`Disturbance::VoltageOffset`], which enters through the motor).
    pub fn matched(&self, t: f64) -> f64 {
        match *self {
            Self::Step { d, t0 } if t >= t0 => d,
            Self::Sine {
                amplitude,
                omega,
                t0,
                phase,
            } if t >= t0 => amplitude * (omega * t + phase).sin(),
            _ => 0.0,
        }
    }

    /// The voltage offset `v_d(t)` added to the commanded voltage.
    pub fn voltage_offset(&self, t: f64) -> f64 {
        match *self {
            Self::VoltageOffset { v_d, t0 } if t >= t0 => v_d,
            _ => 0.0,
        }
    }

    /// The equivalent matched disturbance `d(t)`, for logging: the matched part plus
    /// `−k v_d(t)`, with `k` the plant's voltage-to-disturbance gain.
    pub fn equivalent_d(&self, t: f64, input_gain: f64) -> f64 {
        self.matched(t) - input_gain * self.voltage_offset(t)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn profiles_switch_on_at_t0() {
        let s = Disturbance::Step { d: 0.1, t0: 15.0 };
        assert_eq!(s.matched(14.999), 0.0);
        assert_eq!(s.matched(15.0), 0.1);
        assert_eq!(s.voltage_offset(20.0), 0.0);
        let w = Disturbance::Sine {
            amplitude: 0.2,
            omega: 2.0,
            t0: 15.0,
            phase: 0.0,
        };
        assert_eq!(w.matched(14.9), 0.0);
        assert_eq!(w.matched(16.0), 0.2 * 32f64.sin());
        let v = Disturbance::VoltageOffset {
            v_d: -2.0,
            t0: 15.0,
        };
        assert_eq!(v.matched(20.0), 0.0);
        assert_eq!(v.voltage_offset(20.0), -2.0);
        assert_eq!(v.voltage_offset(10.0), 0.0);
        assert_eq!(v.equivalent_d(20.0, 0.5), 1.0);
        assert_eq!(Disturbance::None.onset(), None);
    }

    #[test]
    fn validation() {
        assert!(Disturbance::Step {
            d: f64::NAN,
            t0: 1.0
        }
        .validate()
        .is_err());
        assert_eq!(
            Disturbance::Step { d: 0.1, t0: -1.0 }.validate(),
            Err(DisturbanceError::NegativeOnset(-1.0))
        );
        assert!(Disturbance::None.validate().is_ok());
    }
}
