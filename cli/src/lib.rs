//! The library behind the `idapbc` command, so that workspace tests can drive it.

pub mod codegen_cmd;
pub mod design_cmd;
pub mod figures;
pub mod glue;
pub mod report;
pub mod reproduce_cmd;
pub mod simulate_cmd;
pub mod verify_cmd;
