//! What every plant model is to the rest of the toolchain: [`PlantModel`], built by a
//! system's [`Family`] from a [`PlantSpec`] (a preset, per-name overrides, options), and driven
//! through an actuator and a disturbance by [`Drive`].

use std::collections::BTreeMap;
use std::fmt;

use serde::{Deserialize, Serialize};

use crate::actuator::Actuator;
use crate::disturbance::Disturbance;

/// A 2-DOF state `(q1, q2, q̇1, q̇2)`, in the order of the system's [`PlantModel::state_names`]
/// (which is the generated law's `STATE` order).
pub type State = [f64; 4];

/// One system's plant, written by hand from its spec: it checks the generated controller,
/// so it shares no code with it.
pub trait PlantModel: Send + Sync + fmt::Debug {
    /// The state names, in [`State`] order.
    fn state_names(&self) -> [&'static str; 4];

    /// q̈ for the voltage `v` at the motor terminals and the matched disturbance `d`.
    fn accel(&self, s: &State, v: f64, d: f64) -> [f64; 2];

    /// The gain `k` of a voltage offset at the terminals as a matched disturbance:
    /// `v_d` acts as `d = −k v_d` (`kt/R` for the cart-pole's paper convention).
    fn voltage_to_d(&self) -> f64;

    /// What one revolution of an encoder on each configuration coordinate measures: 2π for
    /// an angle, the pulley's circumference for the cart.
    fn per_rev(&self) -> [f64; 2];

    /// The physical parameters, by the names the design script gives them (a controller's
    /// nominal model is built from these).
    fn params(&self) -> Vec<(&'static str, f64)>;

    /// Physical quantities of the plant that are not state coordinates (a wheeled robot's
    /// travel), which the report shows beside the state; none by default.
    fn observables(&self) -> &'static [Observable] {
        &[]
    }

    /// The values of [`PlantModel::observables`] at `s`, in their order.
    fn observe(&self, _s: &State) -> Vec<f64> {
        Vec::new()
    }

    /// `d/dt (q, q̇)`.
    fn derivative(&self, s: &State, v: f64, d: f64) -> State {
        let a = self.accel(s, v, d);
        [s[2], s[3], a[0], a[1]]
    }
}

/// A physical quantity of a plant computed from its state (see [`PlantModel::observables`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Observable {
    /// Its name in the report (not a state name).
    pub name: &'static str,
    /// Its SI unit.
    pub unit: &'static str,
    /// What it is, with its formula.
    pub doc: &'static str,
}

/// `[plant]` of a scenario: a preset, overrides by parameter name, and the system's own
/// options (the cart-pole's `convention`). Every name is checked by the system's [`Family`].
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct PlantSpec {
    /// A preset of the system ([`Family::presets`]); the first one if absent.
    #[serde(default)]
    pub preset: Option<String>,
    /// Parameter values that replace the preset's, by name.
    #[serde(default)]
    pub overrides: BTreeMap<String, f64>,
    /// Anything else: the system's options, as text.
    #[serde(flatten)]
    pub options: BTreeMap<String, toml::Value>,
}

/// A plant that cannot be built from its spec, or a physical parameter out of range.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum PlantError {
    #[error("{system}: unknown preset {preset:?}; presets: {known}")]
    UnknownPreset {
        system: &'static str,
        preset: String,
        known: String,
    },
    #[error("{system}: unknown parameter {name:?} in overrides; parameters: {known}")]
    UnknownParam {
        system: &'static str,
        name: String,
        known: String,
    },
    #[error("{system}: unknown or bad plant option {key} = {value}; options: {known}")]
    BadOption {
        system: &'static str,
        key: String,
        value: String,
        known: String,
    },
    #[error("parameter {name} is not finite ({value})")]
    NonFinite { name: &'static str, value: f64 },
    #[error("parameter {name} must be > 0, got {value}")]
    NotPositive { name: &'static str, value: f64 },
    #[error("parameter {name} must be >= 0, got {value}")]
    Negative { name: &'static str, value: f64 },
    /// A parameter against the constraint its model file declares (a plant from a model file).
    #[error("parameter {name} = {value} must be {requirement}")]
    Constraint {
        name: &'static str,
        value: f64,
        requirement: &'static str,
    },
}

/// Whether a physical parameter may be zero.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Range {
    /// Finite and > 0 (masses, lengths, resistances).
    Positive,
    /// Finite and ≥ 0 (frictions).
    Nonnegative,
}

/// Checks named values against their ranges; names the first bad one.
pub fn check_params(values: &[(&'static str, f64, Range)]) -> Result<(), PlantError> {
    for &(name, value, range) in values {
        if !value.is_finite() {
            return Err(PlantError::NonFinite { name, value });
        }
        match range {
            Range::Positive if value <= 0.0 => return Err(PlantError::NotPositive { name, value }),
            Range::Nonnegative if value < 0.0 => return Err(PlantError::Negative { name, value }),
            _ => {}
        }
    }
    Ok(())
}

/// Applies `spec.overrides` to a parameter list `(name, &mut value)`, refusing unknown names.
pub fn apply_overrides(
    system: &'static str,
    fields: &mut [(&'static str, &mut f64)],
    overrides: &BTreeMap<String, f64>,
) -> Result<(), PlantError> {
    for (name, &v) in overrides {
        match fields.iter_mut().find(|(n, _)| n == name) {
            Some((_, field)) => **field = v,
            None => {
                return Err(PlantError::UnknownParam {
                    system,
                    name: name.clone(),
                    known: fields
                        .iter()
                        .map(|(n, _)| *n)
                        .collect::<Vec<_>>()
                        .join(", "),
                })
            }
        }
    }
    Ok(())
}

/// A system's plant family: its presets, how to build it from a spec, and the actuators of
/// its rigs.
#[derive(Clone, Copy)]
pub struct Family {
    /// The system's name, as in the design script's registry (`uips`).
    pub name: &'static str,
    /// The parameter presets; the first is the default.
    pub presets: &'static [&'static str],
    /// Builds (and validates) the plant.
    pub build: fn(&PlantSpec) -> Result<Box<dyn PlantModel>, PlantError>,
    /// Named actuators of this system's rigs, besides `ideal`.
    pub actuators: &'static [(&'static str, Actuator)],
}

impl fmt::Debug for Family {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("Family")
            .field("name", &self.name)
            .field("presets", &self.presets)
            .finish_non_exhaustive()
    }
}

impl Family {
    /// The actuator of that name: `ideal` or one of [`Family::actuators`].
    pub fn actuator(&self, name: &str) -> Option<Actuator> {
        if name == "ideal" {
            return Some(Actuator::ideal());
        }
        self.actuators
            .iter()
            .find(|(n, _)| *n == name)
            .map(|(_, a)| *a)
    }

    /// The names [`Family::actuator`] accepts.
    pub fn actuator_names(&self) -> Vec<&'static str> {
        std::iter::once("ideal")
            .chain(self.actuators.iter().map(|(n, _)| *n))
            .collect()
    }

    /// The preset a spec names, checked; the default when it names none.
    pub fn preset<'a>(&self, spec: &'a PlantSpec) -> Result<&'a str, PlantError>
    where
        'static: 'a,
    {
        match spec.preset.as_deref() {
            None => Ok(self.presets[0]),
            Some(p) if self.presets.contains(&p) => Ok(p),
            Some(p) => Err(PlantError::UnknownPreset {
                system: self.name,
                preset: p.to_string(),
                known: self.presets.join(", "),
            }),
        }
    }

    /// The spec's options, refusing any key not in `allowed` (with its allowed values).
    pub fn options<'a>(
        &self,
        spec: &'a PlantSpec,
        allowed: &[(&str, &[&str])],
    ) -> Result<BTreeMap<&'a str, &'a str>, PlantError> {
        let known = || {
            if allowed.is_empty() {
                "none".to_string()
            } else {
                allowed
                    .iter()
                    .map(|(k, v)| format!("{k} ({})", v.join(", ")))
                    .collect::<Vec<_>>()
                    .join("; ")
            }
        };
        let mut out = BTreeMap::new();
        for (key, value) in &spec.options {
            let text = value.as_str();
            match (allowed.iter().find(|(k, _)| k == key), text) {
                (Some((_, values)), Some(t)) if values.contains(&t) => {
                    out.insert(key.as_str(), t);
                }
                _ => {
                    return Err(PlantError::BadOption {
                        system: self.name,
                        key: key.clone(),
                        value: value.to_string(),
                        known: known(),
                    })
                }
            }
        }
        Ok(out)
    }
}

/// A plant driven by a commanded voltage: the voltage offset of the disturbance is added,
/// the actuator model maps the sum to the motor voltage, and the matched part of the
/// disturbance enters the plant directly.
pub struct Drive<'a> {
    pub plant: &'a dyn PlantModel,
    pub disturbance: &'a Disturbance,
    pub actuator: &'a Actuator,
}

impl Drive<'_> {
    /// The voltage at the motor terminals for the commanded `v` at time `t`.
    pub fn motor_voltage(&self, t: f64, v: f64) -> f64 {
        self.actuator.apply(v + self.disturbance.voltage_offset(t))
    }

    /// `d/dt (q, q̇)` at time `t` for the commanded voltage `v`.
    pub fn derivative(&self, t: f64, s: &State, v: f64) -> State {
        self.plant
            .derivative(s, self.motor_voltage(t, v), self.disturbance.matched(t))
    }

    /// The matched disturbance the plant sees at `t`, a voltage offset included as
    /// `−k v_d` (what a trajectory logs as `d`).
    pub fn equivalent_d(&self, t: f64) -> f64 {
        self.disturbance.equivalent_d(t, self.plant.voltage_to_d())
    }
}
