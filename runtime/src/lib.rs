//! A model file run without Rust: the law and the plant of any `idapbc-graph` JSON, loaded at
//! run time.
//!
//! ```text
//! bytes ──codegen::parse──▶ ir::Model ──codegen::compile (CSE, folding, identities, DCE,
//!   [reciprocals], hoisting)──▶ Program ──tape::Layout::compile (sin/cos pairing)──▶ tapes
//! ```
//!
//! [`Runtime::load`] does every check of the file (codegen's parser, the standard functions
//! and their outputs, the roles) and compiles `iida_step`, `iida_diag`, `dv_dzeta` and
//! `plant` into flat register tapes ([`tape`]): one `f64` register per value, instructions
//! that name registers by index. After loading there is no error path, no string lookup on
//! the step path and no allocation per evaluation. The parameter-only part (codegen's
//! prelude) runs once per parameter set, when a [`RuntimeLaw`] or a [`RuntimePlant`] is built.
//!
//! * [`RuntimeLaw`]: the API of a compiled law (`controller::Law`), and [`DynLaw`], the
//!   object-safe sibling both implement (`Law` itself needs the model at compile time).
//! * [`RuntimePlant`]: a [`plant::PlantModel`] from the `plant` function.
//!
//! With the default [`Options`] the tapes compute what the generated f64 code computes, bit
//! for bit: the same passes, the same op semantics (codegen's `interp`, libm), `sincos` where
//! the emitter pairs a sine and a cosine.

// Unsafe code is in `jit` alone (calling the native code, freeing it): see its safety notes.
#![deny(unsafe_code)]
#![warn(missing_docs)]

mod error;
mod jit;
mod law;
mod load;
mod plant;
mod regs;
pub mod tape;

pub use error::{LoadError, UnknownParam};
pub use law::{Compiled, DynLaw, RuntimeLaw};
pub use load::{Options, Params, Runtime, PLANT};
pub use plant::RuntimePlant;
pub use tape::Engine;
