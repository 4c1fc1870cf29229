//! Independent, hand-written UIPS plant (spec §1, (9)) and its simulation.
//!
//! This crate depends on no other workspace crate, so that it checks the
//! generated controller rather than sharing its mistakes. A controller is
//! plugged in through [`ContinuousController`] (evaluated inside the ODE
//! right-hand side, the default) or [`DiscreteController`] (zero-order hold).
//!
//! ```no_run
//! use plant::{simulate, Scenario};
//! # fn run(ctrl: &mut impl plant::ContinuousController) -> Result<(), Box<dyn std::error::Error>> {
//! let sc = Scenario::load("scenarios/cs2.toml")?;
//! let cfg = sc.sim_config()?;
//! let traj = simulate(&cfg, ctrl)?;
//! traj.write_csv_file("cs2-case1.csv")?;
//! # Ok(()) }
//! ```

pub mod actuator;
pub mod disturbance;
pub mod integrate;
pub mod metrics;
pub mod model;
pub mod params;
pub mod scenario;
pub mod sensor;
pub mod sim;

pub use actuator::{Actuator, ActuatorError};
pub use disturbance::{Disturbance, DisturbanceError};
pub use integrate::{IntegrateError, IntegratorConfig, Method, OdeSystem, Solver};
pub use model::{ModelTerms, Plant, State};
pub use params::{Convention, ParamError, PlantParams};
pub use scenario::{Case, Scenario, ScenarioError};
pub use sensor::{Sensor, SensorError};
pub use sim::{
    simulate, simulate_continuous, simulate_sampled, write_csv, ContinuousController, ControlError,
    ControlMode, ControlOutput, DiscreteController, EulerZoh, SampleOutput, SimConfig, SimError,
    Trajectory, CSV_HEADER,
};
