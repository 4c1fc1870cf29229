#![no_std]
#![forbid(unsafe_code)]
//! IDA-PBC and iIDA-PBC controllers for the UIPS cart-pole, in f64 and f32.
//!
//! The law itself is the generated code of [`model`] (from `model/uips.json`,
//! made by the design script); this crate adds what a user needs around it:
//! parameter validation, the domain guard |θ| < θ_max, the discrete ζ
//! integrator with optional saturation and anti-windup, and diagnostics.
//! No heap, no panics: every failure is a [`StepError`] or [`ParamError`].
//!
//! ```
//! use controller::{f64::IIdaPbc, model::f64::Params, Config, State};
//! let mut c = IIdaPbc::new(&Params::default(), Config::default()).unwrap();
//! let s = c.step(&State::new(0.1, 0.3, 0.0, 0.0), 1e-3).unwrap();
//! assert!(s.v.is_finite());
//! ```

pub mod model;

mod error;
mod ida;
mod law;
mod real;

pub use error::{ParamError, Quantity, StepError};
pub use ida::{Config, IIdaPbc, IdaPbc, Output, State, Step};
pub use law::{Diagnostics, Law, Raw};
pub use real::Real;

/// The controllers on the f64 generated model.
pub mod f64 {
    pub type IdaPbc = crate::IdaPbc<crate::model::f64::Model>;
    pub type IIdaPbc = crate::IIdaPbc<crate::model::f64::Model>;
}

/// The controllers on the f32 generated model, for FPU-only microcontrollers.
pub mod f32 {
    pub type IdaPbc = crate::IdaPbc<crate::model::f32::Model>;
    pub type IIdaPbc = crate::IIdaPbc<crate::model::f32::Model>;
}
