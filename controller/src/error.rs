//! Named errors: a bad parameter at construction, a bad measurement at a step.

use core::fmt;

/// A parameter or configuration value that the law cannot be built from.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ParamError {
    /// The parameter's name, as in the JSON and in `Params`.
    pub name: &'static str,
    /// The value that was given.
    pub value: f64,
    /// What it must satisfy, e.g. "> 0".
    pub requirement: &'static str,
}

impl fmt::Display for ParamError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "parameter `{}` = {} must be {}",
            self.name, self.value, self.requirement
        )
    }
}

/// The names of the quantities a step error can be about besides the model's state inputs.
pub mod names {
    /// The iIDA-PBC integral state ζ (25).
    pub const ZETA: &str = "zeta";
    /// The voltage of the actuator map.
    pub const VOLTAGE: &str = "v";
    /// ζ̇ (25).
    pub const ZETA_DOT: &str = "zeta_dot";
    /// H_d (17), returned for logging.
    pub const H_D: &str = "H_d";
}

/// Why a step produced no voltage. The controller's state is left as it was.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum StepError {
    /// A measurement (or ζ) is NaN or infinite. `name` is a state input's or `zeta`.
    NonFiniteInput { name: &'static str, value: f64 },
    /// A guarded state input is outside the closed interval the design is certified on
    /// (the cart-pole's θ: M_d loses rank at ±π/2, Remark 3).
    OutOfDomain {
        name: &'static str,
        value: f64,
        lo: f64,
        hi: f64,
    },
    /// The time step is not finite and positive.
    BadTimeStep { dt: f64 },
    /// The law evaluated to NaN or infinity (e.g. huge momenta overflowed). `name` is `v`,
    /// `zeta_dot`, `zeta`, or `H_d` when the logged energy is NaN (an overflow of terms of
    /// both signs; `+inf` is passed on: the energy is ≥ 0).
    NonFiniteOutput { name: &'static str, value: f64 },
}

impl fmt::Display for StepError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            StepError::NonFiniteInput { name, value } => {
                write!(f, "non-finite input {name} = {value}")
            }
            StepError::OutOfDomain {
                name,
                value,
                lo,
                hi,
            } => write!(
                f,
                "{name} = {value} is outside the law's certified domain [{lo}, {hi}]"
            ),
            StepError::BadTimeStep { dt } => {
                write!(f, "time step dt = {dt} s must be finite and > 0")
            }
            StepError::NonFiniteOutput { name, value } => {
                write!(f, "the law produced a non-finite {name} = {value}")
            }
        }
    }
}

#[cfg(feature = "std")]
extern crate std;
#[cfg(feature = "std")]
impl std::error::Error for ParamError {}
#[cfg(feature = "std")]
impl std::error::Error for StepError {}
