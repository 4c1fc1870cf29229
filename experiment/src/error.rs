//! The experiment layer's one error type. A failed run is matched by its cause (a
//! [`SimError`] and the time it stopped at, [`Error::sim`]) rather than downcast. A variant
//! that adds context to another error (`ScenarioFile`, `Run`, …) writes that error's message
//! after its own, as `SimError::Controller` does, and is not its `source`: `{}` shows the whole
//! message, and a printer of the chain (the command line's) shows each part once.

use crate::metrics::MetricError;
use crate::scenario::ScenarioError;
use crate::sim::SimError;
use crate::system::LawError;

/// Everything the experiment layer's functions return on failure.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// An empty scenario argument.
    #[error("empty scenario name")]
    EmptyScenarioName,
    /// A scenario argument that looks like a path, with no file there.
    #[error("scenario file {0} does not exist")]
    NoScenarioFile(String),
    /// A scenario argument that is a directory (not a shipped scenario's name); `hint` names
    /// the `.toml` files in it, or says it has none.
    #[error("scenario {path} is a directory, not a scenario file{hint}")]
    ScenarioIsDirectory { path: String, hint: String },
    /// A scenario name that no shipped scenario has.
    #[error("no scenario named `{name}`; shipped scenarios: {shipped} (or give a .toml path)")]
    UnknownScenario { name: String, shipped: String },
    /// A scenario file (or a shipped one) that does not load; `what` names it.
    #[error("{what}: {cause}")]
    ScenarioFile {
        what: String,
        cause: Box<ScenarioError>,
    },
    #[error(transparent)]
    Scenario(Box<ScenarioError>),
    /// A scenario (or variant) name that cannot be a file name.
    #[error(
        "scenario name {0:?} cannot be used in a file name (letters, digits, '-', '_', '.' only)"
    )]
    BadName(String),
    /// A case number the scenario does not have.
    #[error("scenario {scenario} has no case {case}; its cases are {known}")]
    NoCase {
        scenario: String,
        case: u32,
        known: String,
    },
    #[error(transparent)]
    Law(#[from] LawError),
    #[error(transparent)]
    Sim(#[from] SimError),
    #[error(transparent)]
    Plant(#[from] plant::PlantError),
    #[error(transparent)]
    Metric(#[from] MetricError),
    #[error(transparent)]
    Model(#[from] idapbc_codegen::Error),
    /// A swing-up run that cannot start: no swing-up in the model, or no certified region to
    /// hand over into (`why`).
    #[error("{system}: the swing-up cannot run: {why}")]
    SwingUp { system: &'static str, why: String },
    /// A case's run that failed, with which case of which variant.
    #[error("{variant} case {case} ({label}): simulation failed: {cause}")]
    Run {
        variant: String,
        case: u32,
        label: String,
        cause: Box<Error>,
    },
    /// The model's `predictions` cannot be evaluated.
    #[error(transparent)]
    Predictions(#[from] crate::system::PredictionsError),
    /// A plant whose `observe` gives fewer values than it declares observables.
    #[error("{system}: observe gave no value for {name}")]
    Observe { system: &'static str, name: String },
    /// The settings of a run refused (e.g. a Monte Carlo's output grid); `what` names them.
    #[error("{what}: {cause}")]
    Config { what: String, cause: SimError },
    /// A tuner's objective refused (a weight, the voltage limit, a criterion).
    #[error("{0}")]
    Objective(String),
    /// A tuner's search space refused (the gains, their start values, bounds and ties).
    #[error("{0}")]
    Space(String),
    /// A tuner's search settings refused (the budget, the population, the step budget), or
    /// CMA-ES refused its options.
    #[error("{0}")]
    Search(String),
    /// A tuner's candidate whose evaluation failed for a reason other than its response (a
    /// broken invariant; a failed run is a score, not an error).
    #[error("an evaluation failed: {0}")]
    Evaluation(Box<Error>),
    /// Drawn plants refused (the spread, the kept parameters, the number of draws, the risk).
    #[error("{0}")]
    Draws(String),
    /// A Monte Carlo's settings refused (the number of runs).
    #[error("{0}")]
    MonteCarlo(String),
    /// The catch test cannot be set up for this system or case.
    #[error("{0}")]
    Catch(String),
    /// A set of scenarios that refer to each other wrongly (`[reproduce] side_by_side`).
    #[error("scenario {scenario}: [reproduce] side_by_side = {partner:?} is {why}")]
    SideBySide {
        scenario: String,
        partner: String,
        why: &'static str,
    },
    /// A system's certificate over the whole domain failed (a model the verifier refuses).
    #[error("certificate of {what}")]
    Certificate {
        what: String,
        #[source]
        source: idapbc_verify::VerifyError,
    },
    /// Two scenarios of one `reproduce` plan with the same name: their CSVs and figures
    /// would overwrite each other.
    #[error("scenario {name} is given twice to reproduce (by name or in two files); each needs its own name")]
    PlanDuplicate { name: String },
    /// A scenario the tools wrote that does not serialise (a bug).
    #[error("cannot serialise {what}: {cause}")]
    ScenarioToml {
        what: &'static str,
        cause: toml::ser::Error,
    },
    /// A scenario the tools wrote that does not parse back (a bug).
    #[error("internal: {what} does not parse back: {cause}")]
    ScenarioRoundTrip {
        what: &'static str,
        cause: Box<ScenarioError>,
    },
    /// A broken invariant of the experiment layer itself (a missing trajectory column).
    #[error("internal: {0}")]
    Internal(String),
}

impl From<ScenarioError> for Error {
    fn from(e: ScenarioError) -> Self {
        Error::Scenario(Box::new(e))
    }
}

/// The experiment layer's results.
pub type Result<T, E = Error> = std::result::Result<T, E>;

impl Error {
    /// The simulation error a failed run ended with, through the case it names.
    pub fn sim(&self) -> Option<&SimError> {
        match self {
            Error::Sim(e) => Some(e),
            Error::Run { cause, .. } => cause.sim(),
            _ => None,
        }
    }

    /// The message with its causes, `outer: cause: …` (as a chain printer shows it), for a
    /// failed run's record.
    pub fn chain(&self) -> String {
        let mut s = self.to_string();
        let mut cause = std::error::Error::source(self);
        while let Some(c) = cause {
            s.push_str(": ");
            s.push_str(&c.to_string());
            cause = c.source();
        }
        s
    }
}
