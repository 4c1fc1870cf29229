//! Independent, hand-written plant models and the physics around them: integrators,
//! disturbances, actuators and sensors.
//!
//! This crate depends on no other workspace crate, so that it checks the generated
//! controller rather than sharing its mistakes. It knows no controller: no gains, no
//! integral state. The closed loop is built by the experiment crate.
//!
//! A system is one module of [`systems`], exporting a [`Family`] that builds its
//! [`PlantModel`] from a [`PlantSpec`].

pub mod actuator;
pub mod disturbance;
pub mod integrate;
pub mod model;
pub mod sensor;
pub mod systems;

pub use actuator::{Actuator, ActuatorError};
pub use disturbance::{Disturbance, DisturbanceError};
pub use integrate::{ConfigError, IntegrateError, IntegratorConfig, Method, OdeSystem, Solver};
pub use model::{Drive, Family, Observable, PlantError, PlantModel, PlantSpec, Range, State};
pub use sensor::{Sensor, SensorError};
