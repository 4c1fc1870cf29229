//! The library behind the `idapbc` command: one module per command, its `Args` and `run`
//! (read the arguments, build the request, call, print). The simulations, scenarios and
//! metrics are `idapbc-experiment`'s, the reports, tables and figures `idapbc-report`'s.

pub mod app;
pub mod codegen_cmd;
pub mod design_cmd;
pub mod error;
pub mod eval_cmd;
pub mod montecarlo_cmd;
pub mod output;
pub mod reproduce_cmd;
pub mod simulate_cmd;
pub mod tune_cmd;
pub mod verify_cmd;

pub use error::InputError;
