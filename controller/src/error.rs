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

/// Which measured or internal quantity an error is about.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Quantity {
    X,
    Theta,
    XDot,
    ThetaDot,
    Zeta,
    Dt,
    Voltage,
    ZetaDot,
}

impl Quantity {
    pub fn name(self) -> &'static str {
        match self {
            Quantity::X => "x",
            Quantity::Theta => "theta",
            Quantity::XDot => "x_dot",
            Quantity::ThetaDot => "theta_dot",
            Quantity::Zeta => "zeta",
            Quantity::Dt => "dt",
            Quantity::Voltage => "v",
            Quantity::ZetaDot => "zeta_dot",
        }
    }
}

/// Why a step produced no voltage. The controller's state is left as it was.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum StepError {
    /// A measurement (or ζ) is NaN or infinite.
    NonFiniteInput { quantity: Quantity, value: f64 },
    /// |θ| ≥ θ_max: M_d loses rank at ±π/2, the law is undefined there (Remark 3).
    OutOfDomain { theta: f64, theta_max: f64 },
    /// The time step is not finite and positive.
    BadTimeStep { dt: f64 },
    /// The law evaluated to NaN or infinity (e.g. huge momenta overflowed).
    NonFiniteOutput { quantity: Quantity, value: f64 },
}

impl fmt::Display for StepError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            StepError::NonFiniteInput { quantity, value } => {
                write!(f, "non-finite input {} = {}", quantity.name(), value)
            }
            StepError::OutOfDomain { theta, theta_max } => write!(
                f,
                "theta = {theta} rad is outside the law's domain |theta| < {theta_max} (M_d is singular at ±pi/2)"
            ),
            StepError::BadTimeStep { dt } => write!(f, "time step dt = {dt} s must be finite and > 0"),
            StepError::NonFiniteOutput { quantity, value } => {
                write!(f, "the law produced a non-finite {} = {}", quantity.name(), value)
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
