//! The one error type of scenario files: each refusal is its own variant, naming the
//! scenario (or file) and what to change, so that a message can be acted on without reading
//! the code.

use std::path::PathBuf;

use plant::PlantError;

use crate::sim::SimError;
use crate::system::LawError;

/// Why a scenario cannot be used.
#[derive(Debug, thiserror::Error)]
pub enum ScenarioError {
    #[error("cannot read {path}: {source}")]
    Io {
        path: PathBuf,
        source: std::io::Error,
    },
    #[error("{}parse error: {source}", path.as_ref().map(|p| format!("{}: ", p.display())).unwrap_or_default())]
    Parse {
        path: Option<PathBuf>,
        source: toml::de::Error,
    },
    #[error("scenario {name}: {source}")]
    System { name: String, source: LawError },
    #[error("scenario {name}: plant: {source}")]
    Plant { name: String, source: PlantError },
    #[error("scenario {name}: {source}")]
    Sim { name: String, source: SimError },
    #[error("scenario {0}: no cases")]
    NoCases(String),
    #[error("scenario {name}: case number {number} is used twice or is 0")]
    BadCaseNumber { name: String, number: u32 },
    #[error("scenario {name}, case {case}: empty label")]
    EmptyLabel { name: String, case: u32 },
    #[error("scenario {name}: [controller]: {source}")]
    Controller { name: String, source: LawError },
    #[error("scenario {name}, case {case}: {source}")]
    Gain {
        name: String,
        case: u32,
        source: LawError,
    },
    #[error("scenario {name}, case {case}: the integral gains {gains} must be all 0 (IDA-PBC) or all > 0 (iIDA-PBC)")]
    MixedIntegralGains {
        name: String,
        case: u32,
        gains: String,
    },
    #[error("scenario {name}, case {case}: compare_to {target} is not another case")]
    BadCompareTo {
        name: String,
        case: u32,
        target: u32,
    },
    #[error("scenario {name}: [swingup], but {system}'s model file has no function `swingup` (its design module declares no swing-up gains, core.swingup_gains)")]
    NoSwingUp { name: String, system: &'static str },
    #[error("scenario {name}: [swingup] runs the supervisor as the firmware does, sampled: give control = {{ mode = \"sampled\", fs = … }}")]
    SwingUpNotSampled { name: String },
    #[error("scenario {name}: [swingup] {why}")]
    SwingUpFree { name: String, why: String },
    #[error("scenario {name}: initial {input} = {value} is outside the law's certified domain [{lo}, {hi}]")]
    InitialOutOfDomain {
        name: String,
        input: &'static str,
        value: f64,
        lo: f64,
        hi: f64,
    },
    #[error("scenario {name}: unknown actuator {preset:?}; {system} has {known}")]
    UnknownActuator {
        name: String,
        system: &'static str,
        preset: String,
        known: String,
    },
    #[error("scenario {name}: sensor: {what}")]
    BadSensor { name: String, what: String },
    #[error("scenario {name}: bad metrics: {what}")]
    BadMetrics { name: String, what: String },
    #[error("{path}: `{key} = {stated:?}` but its directory says {from_path:?} (scenarios/<system>/<name>.toml): leave the key out")]
    PathMismatch {
        path: PathBuf,
        key: &'static str,
        stated: String,
        from_path: String,
    },
    #[error("{}a scenario must state `{key}` when {}{}", path.as_ref().map(|p| format!("{}: ", p.display())).unwrap_or_default(), if path.is_some() { "its directory is not a system's (scenarios/<system>/<name>.toml)" } else { "it is not read from a file" }, if *key == "system" { ": `system = \"<a shipped system>\"`, or `model = \"<a model file>.json\"` (relative to the scenario)" } else { "" })]
    Unnamed {
        path: Option<PathBuf>,
        key: &'static str,
    },
    #[error("{}`system` ({system:?}) is not the system of `model` ({}); a scenario with a model file need not state it", path.as_ref().map(|p| format!("{}: ", p.display())).unwrap_or_default(), model.display())]
    SystemAndModel {
        path: Option<PathBuf>,
        system: String,
        model: PathBuf,
    },
    #[error("scenario {name}: the plant's state {plant:?} is not the law's {law:?}")]
    StateMismatch {
        name: String,
        plant: [&'static str; 4],
        law: Vec<&'static str>,
    },
}
