//! Motor drive nonlinearities between the commanded and the motor voltage: the supply's
//! saturation and a dead zone (the cart-pole rig's motor does not move below about 2 V).

use serde::{Deserialize, Serialize};

/// Saturation then dead zone, applied to the commanded voltage (plus any
/// voltage offset). Both are off by default.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Actuator {
    /// Clip to `±v_max` (V) (supply limit). `None`: no saturation.
    pub v_max: Option<f64>,
    /// `|v| < v_dz` gives 0 V; at and above the band `v` passes unchanged (the
    /// band is zeroed, not subtracted: "|v| below about 2 V moves nothing").
    /// `None`: no dead zone.
    pub v_dz: Option<f64>,
}

/// An actuator that cannot be built.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ActuatorError {
    #[error("actuator v_max must be > 0 (or infinite for none), got {0}")]
    BadVmax(f64),
    #[error("actuator v_dz must be finite and >= 0, got {0}")]
    BadDeadZone(f64),
    #[error("actuator dead zone {v_dz} V is not below the saturation {v_max} V")]
    DeadZoneAboveSaturation { v_dz: f64, v_max: f64 },
}

impl Actuator {
    /// No saturation, no dead zone: motor voltage = command.
    pub const fn ideal() -> Self {
        Self {
            v_max: None,
            v_dz: None,
        }
    }

    /// `v_max > 0` (NaN rejected, `+inf` means none); `0 ≤ v_dz < v_max`.
    pub fn validate(&self) -> Result<(), ActuatorError> {
        if let Some(v) = self.v_max {
            if v.is_nan() || v <= 0.0 {
                return Err(ActuatorError::BadVmax(v));
            }
        }
        if let Some(dz) = self.v_dz {
            if !dz.is_finite() || dz < 0.0 {
                return Err(ActuatorError::BadDeadZone(dz));
            }
            if let Some(v_max) = self.v_max {
                if dz >= v_max {
                    return Err(ActuatorError::DeadZoneAboveSaturation { v_dz: dz, v_max });
                }
            }
        }
        Ok(())
    }

    /// True when the map is the identity.
    pub fn is_ideal(&self) -> bool {
        let no_sat = match self.v_max {
            None => true,
            Some(v) => v == f64::INFINITY,
        };
        let no_dz = match self.v_dz {
            None => true,
            Some(d) => d == 0.0,
        };
        no_sat && no_dz
    }

    /// Motor voltage for a commanded voltage `v` (NaN stays NaN, so the
    /// simulation's finiteness check catches it).
    pub fn apply(&self, v: f64) -> f64 {
        let mut out = v;
        if let Some(v_max) = self.v_max {
            // Not `clamp`: it panics on a NaN bound, and this must not.
            if out > v_max {
                out = v_max;
            } else if out < -v_max {
                out = -v_max;
            }
        }
        if let Some(dz) = self.v_dz {
            if out.abs() < dz {
                out = 0.0;
            }
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const RIG: Actuator = Actuator {
        v_max: Some(12.0),
        v_dz: Some(2.0),
    };

    #[test]
    fn rig_saturates_and_zeroes_the_band() {
        let a = RIG;
        assert_eq!(a.apply(30.0), 12.0);
        assert_eq!(a.apply(-30.0), -12.0);
        assert_eq!(a.apply(1.999), 0.0);
        assert_eq!(a.apply(-1.5), 0.0);
        assert_eq!(a.apply(2.0), 2.0);
        assert_eq!(a.apply(-5.0), -5.0);
        assert!(a.apply(f64::NAN).is_nan());
        assert!(!a.is_ideal());
    }

    #[test]
    fn ideal_is_identity_and_validation() {
        let a = Actuator::ideal();
        assert!(a.is_ideal());
        assert_eq!(a.apply(123.4), 123.4);
        assert!(RIG.validate().is_ok());
        let bad = Actuator {
            v_max: Some(1.0),
            v_dz: Some(2.0),
        };
        assert!(matches!(
            bad.validate(),
            Err(ActuatorError::DeadZoneAboveSaturation { .. })
        ));
        assert!(Actuator {
            v_max: Some(f64::NAN),
            v_dz: None
        }
        .validate()
        .is_err());
        assert!(Actuator {
            v_max: Some(f64::INFINITY),
            v_dz: Some(0.0)
        }
        .is_ideal());
    }
}
