//! The experiment layer: everything between a scenario file and a trajectory, for any
//! registered system.
//!
//! * [`system`]: the registry pairing each system's plant family (`plant`), its generated f64
//!   law (`controller`) and its model file's metadata (`idapbc_codegen`).
//! * [`scenario`]: the TOML scenario files, checked against the system by name.
//! * [`sim`]: the closed loop, continuous (the law inside the ODE right-hand side, ζ a state)
//!   or sampled (zero-order hold, the controller's own ζ).
//! * [`run`]: finding scenarios (the shipped ones are embedded), running cases in parallel.
//! * [`trajectory`], [`metrics`], [`summary`]: the rows, the paper's metrics and the rest.
//! * [`cost`]: what a run costs (the penalties, a failed run's score), for the tuner and the
//!   Monte Carlo alike.
//! * [`tune`]: a CMA-ES search over a case's gains, each evaluation a simulation.
//! * [`montecarlo`]: the case on plants drawn around the nominal ([`draws`]), the controller
//!   nominal; [`catch`]: the gain-free test of whether a drawn plant can be caught at all.
//! * [`robust`]: the tuner's robust objective, a risk measure over drawn plants.
//! * [`region`]: the real loop's certified region (`idapbc_verify::certify_real_loop`)
//!   checked by simulation of the hand-written plant, and the basin measured by bisection.
//! * [`replay`]: the scenarios a tune and a Monte Carlo write for `simulate` to replay.
//! * [`swingup`]: from hanging to balanced: the model file's swing-up and the supervisor that
//!   hands over to iIDA-PBC inside the region `verify --certify --loop real` proved.
//! * [`error`]: the one error type of the layer ([`Error`]).
//!
//! The command line (`idapbc`) only parses arguments, prints and writes files on top of this.

pub mod catch;
pub mod cost;
pub mod draws;
pub mod error;
pub mod law;
pub mod metrics;
pub mod montecarlo;
pub mod params;
pub mod region;
pub mod replay;
pub mod reproduce;
pub mod robust;
pub mod run;
pub mod scenario;
pub mod sim;
pub mod summary;
pub mod swingup;
pub mod system;
pub mod trajectory;
pub mod tune;

pub use error::{Error, Result};
pub use law::GeneratedLaw;
pub use params::ControllerParams;
pub use run::{
    load_scenario, reproduce_plan, reproduce_plan_of, run_case, run_variant, run_variant_case,
    shipped_names, Prepared, SHIPPED,
};

pub use scenario::{Case, Scenario, ScenarioError};
pub use sim::{
    simulate, simulate_continuous, simulate_sampled, ContinuousController, ControlError,
    ControlMode, ControlOutput, DiscreteController, EulerZoh, SampleOutput, SimConfig, SimError,
};
pub use summary::{CaseSummary, Num, Summary};
pub use system::{
    load_file, lookup, LawError, Plants, Predicted, PredictionsError, Rig, System, SYSTEMS,
};
pub use trajectory::Trajectory;
