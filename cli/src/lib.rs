//! The library behind the `idapbc` command: one module per command (its `Args` and `run`),
//! the figures and the report. The simulations, scenarios and metrics are
//! `idapbc-experiment`'s; this crate parses arguments, prints, and writes files.

pub mod codegen_cmd;
pub mod design_cmd;
pub mod eval_cmd;
pub mod figures;
pub mod montecarlo_cmd;
pub mod output;
pub mod report;
pub mod reproduce_cmd;
pub mod simulate_cmd;
pub mod tune_cmd;
pub mod verify_cmd;
