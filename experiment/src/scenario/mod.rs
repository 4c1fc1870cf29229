//! Scenario files (`scenarios/<system>/*.toml`): the system, its plant, the initial state,
//! the disturbance, actuator, sensor, control mode, integrator, metrics, and the numbered
//! cases, whose gains are checked by name against the system's model. Unknown keys are
//! errors, so a typo cannot be ignored.
//!
//! A file's `name` and `system` come from its path, `scenarios/<system>/<name>.toml`: the
//! shipped files state neither. A file elsewhere states `system` (and may state `name`, else
//! its stem is the name). A case names only the gains that differ from the model's defaults.
//!
//! The module is split by what a reader comes for: `schema` is the file format (every key a
//! file may hold), `case` one numbered case and its gains by name, `load` reading a file and
//! filling in what its path implies, `resolve` turning the file's names into the simulator's
//! values, `validate` the checks against the system, and `error` the one error type, whose
//! variants name each refusal.

mod case;
mod error;
mod load;
mod resolve;
mod schema;
mod validate;

#[cfg(test)]
mod tests;

pub use case::Case;
pub use error::ScenarioError;
pub use schema::{
    ActuatorSpec, CentreSpec, ControllerSpec, DeadZoneSpec, MetricsSpec, ReproduceSpec, Scenario,
    SensorSpec,
};
