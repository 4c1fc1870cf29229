#![no_std]
#![forbid(unsafe_code)]
//! IDA-PBC and iIDA-PBC controllers on generated models, in f64 and f32.
//!
//! The law itself is the generated code of [`systems`] (from `model/<name>.json`, made by the
//! design script); this crate adds what a user needs around it, for any model with the
//! standard interface: parameter validation, the domain guard (the certified domain of the
//! model's guarded inputs), the discrete ζ integrator with optional saturation and
//! anti-windup, optional dead-zone compensation, and diagnostics. The state's size and names are the model's ([`Law::STATE`]).
//! No heap, no panics: every failure is a [`StepError`] or [`ParamError`].
//!
//! ```
//! use controller::systems::uips::f64::{Model, Params};
//! use controller::{Config, IIdaPbc};
//! let mut c = IIdaPbc::<Model>::new(&Params::default(), Config::default()).unwrap();
//! let s = c.step(&[0.1, 0.3, 0.0, 0.0], 1e-3).unwrap();
//! assert!(s.v.is_finite());
//! ```

pub mod systems;

mod error;
mod ida;
mod law;
mod real;

pub use error::{names, ParamError, StepError};
pub use ida::{check_inputs, Centre, Config, DeadZone, IIdaPbc, IdaPbc, Output, Step};
pub use law::{params_by_name, Diagnostics, Kernel, Law, Raw, SwingUp};
pub use real::Real;
