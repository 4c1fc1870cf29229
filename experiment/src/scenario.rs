//! Scenario files (`scenarios/<system>/*.toml`): the system, its plant, the initial state,
//! the disturbance, actuator, sensor, control mode, integrator, metrics, and the numbered
//! cases, whose gains are checked by name against the system's model. Unknown keys are
//! errors, so a typo cannot be ignored.
//!
//! A file's `name` and `system` come from its path, `scenarios/<system>/<name>.toml`: the
//! shipped files state neither. A file elsewhere states `system` (and may state `name`, else
//! its stem is the name). A case names only the gains that differ from the model's defaults.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};
use std::sync::Arc;

use plant::{Actuator, Disturbance, IntegratorConfig, PlantError, PlantSpec, Sensor};
use serde::{Deserialize, Serialize};

use crate::sim::{ControlMode, SimConfig, SimError};
use crate::system::{self, LawError, System};
use crate::trajectory::{LAW_COLUMNS, TIME, V_MOTOR};

/// One scenario file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scenario {
    /// Short id, e.g. `cs2`; it names the CSV files. From the file's stem unless stated.
    #[serde(default)]
    pub name: String,
    /// The registered system (`uips`, …). From the file's directory
    /// (`scenarios/<system>/`) unless stated.
    #[serde(default)]
    pub system: String,
    /// A model file whose law and plant the scenario runs (`model = "rig.json"`, relative to
    /// the scenario file), instead of a shipped `system`; the system's name is then the
    /// file's `model`. Absolute once loaded.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub model: Option<PathBuf>,
    #[serde(default)]
    pub description: String,
    /// What the report should say of this scenario (assumptions, values not printed in the
    /// source it reproduces).
    #[serde(default)]
    pub notes: String,
    /// `T` (s).
    pub duration: f64,
    /// `(q, q̇)` at `t = 0`, in the system's state order.
    pub initial_state: [f64; 4],
    #[serde(default)]
    pub zeta0: f64,
    #[serde(default = "default_output_dt")]
    pub output_dt: f64,
    #[serde(default)]
    pub plant: PlantSpec,
    #[serde(default)]
    pub disturbance: Disturbance,
    #[serde(default)]
    pub actuator: ActuatorSpec,
    #[serde(default)]
    pub sensor: SensorSpec,
    #[serde(default)]
    pub control: ControlMode,
    #[serde(default)]
    pub controller: ControllerSpec,
    #[serde(default)]
    pub integrator: IntegratorConfig,
    #[serde(default)]
    pub metrics: MetricsSpec,
    #[serde(default)]
    pub reproduce: ReproduceSpec,
    /// `[swingup]`: start in the model's swing-up and hand over to the law inside the
    /// certified region of the real loop (crate::swingup). The initial state may then lie
    /// outside the law's domain (hanging).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub swingup: Option<crate::swingup::SwingUpSpec>,
    pub cases: Vec<Case>,
}

fn default_output_dt() -> f64 {
    1e-3
}

/// `[actuator]`: a preset of the system (`ideal`, or a rig's, such as the cart-pole's `rig`),
/// then `v_max` / `v_dz` overrides (`v_max = inf` or `v_dz = 0.0` switches that part off).
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ActuatorSpec {
    #[serde(default)]
    pub preset: Option<String>,
    pub v_max: Option<f64>,
    pub v_dz: Option<f64>,
}

/// `[controller]`: what the controller does around the law ([`controller::Config`]). Off by
/// default: the paper's controller applies the law's voltage as it is.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ControllerSpec {
    /// Saturate the voltage in the controller at ±v_max (V), with conditional-integration
    /// anti-windup of ζ (the firmware's behaviour).
    pub v_max: Option<f64>,
    /// Dead-zone compensation: `dead_zone = { v_dz = 2.0, band = 0.2 }` (V), with
    /// `centre = "integral"` to centre it on the integral action's offset estimate.
    pub dead_zone: Option<DeadZoneSpec>,
    /// The plant the controller's physical parameters come from, when it is not the simulated
    /// one (a model mismatch, e.g. a Monte Carlo run's replay): `model = { preset = "paper" }`
    /// with any `overrides`. Default: the simulated plant.
    pub model: Option<PlantSpec>,
}

/// `[controller] dead_zone`: see [`controller::DeadZone`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DeadZoneSpec {
    /// The motor's dead zone the voltage is pushed past (V).
    pub v_dz: f64,
    /// The half-width of the continuous ramp around the centre (V).
    pub band: f64,
    /// `zero` (default: `v + sign(v) v_dz`) or `integral` (see [`controller::Centre`]).
    #[serde(default)]
    pub centre: CentreSpec,
}

/// `[controller] dead_zone.centre`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum CentreSpec {
    #[default]
    Zero,
    Integral,
}

impl Scenario {
    /// The physical parameters of the controller's model: those of `[controller] model` if
    /// given, else the simulated plant's (`simulated`).
    pub fn nominal_params(
        &self,
        simulated: &dyn plant::PlantModel,
    ) -> Result<Vec<(&'static str, f64)>, ScenarioError> {
        match &self.controller.model {
            None => Ok(simulated.params()),
            Some(spec) => Ok(self.build_plant(spec)?.params()),
        }
    }
}

impl ControllerSpec {
    /// The controller crate's config.
    pub fn config(&self) -> controller::Config<f64> {
        controller::Config {
            v_max: self.v_max,
            dead_zone: self.dead_zone.map(|d| controller::DeadZone {
                v_dz: d.v_dz,
                band: d.band,
                centre: match d.centre {
                    CentreSpec::Zero => controller::Centre::Zero,
                    CentreSpec::Integral => controller::Centre::Integral,
                },
            }),
        }
    }
}

/// `[sensor]`: encoders on configuration coordinates and noise on state channels, by name.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SensorSpec {
    /// Counts per revolution of the encoder on a configuration coordinate, e.g. `theta = 4096`.
    #[serde(default)]
    pub counts_per_rev: BTreeMap<String, u32>,
    /// Standard deviation (SI units) of Gaussian noise on a state channel.
    #[serde(default)]
    pub noise_std: BTreeMap<String, f64>,
    #[serde(default)]
    pub seed: u64,
}

/// `[metrics]`: what to report (see [`crate::metrics`]).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct MetricsSpec {
    /// Trajectory columns to score; the configuration coordinates if empty.
    pub signals: Vec<String>,
    /// Steady-state value: mean over the last this many seconds.
    pub steady_state_window: f64,
    /// Settling band as a fraction of the largest deviation.
    pub settling_band: f64,
    /// If set, report `(max − min)/2` over the last this many seconds (CS4).
    pub oscillation_window: Option<f64>,
}

impl Default for MetricsSpec {
    fn default() -> Self {
        Self {
            signals: Vec::new(),
            steady_state_window: 1.0,
            settling_band: 0.02,
            oscillation_window: None,
        }
    }
}

/// `[reproduce]`: whether `idapbc reproduce` runs this (shipped) scenario, and with which
/// other actuators, each as a variant `<name>-<actuator>`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ReproduceSpec {
    pub include: bool,
    pub actuators: Vec<String>,
    /// Another reproduced scenario (or variant) whose cases the report shows beside this one's,
    /// case by case (EXP-COMPENSATED beside EXP).
    pub side_by_side: Option<String>,
}

impl Default for ReproduceSpec {
    fn default() -> Self {
        Self {
            include: true,
            actuators: Vec::new(),
            side_by_side: None,
        }
    }
}

/// One numbered case: any of the model's gains by name (the rest keep the model's
/// defaults).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Case {
    /// The case number (1-based).
    pub number: u32,
    /// Figure legend.
    pub label: String,
    /// Case number whose trajectory is this case's reference (CS3); without it the
    /// reference is the design's equilibrium q*.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub compare_to: Option<u32>,
    /// Gains by name: `k = 5.0`, `c1 = 0.2`, …
    #[serde(flatten)]
    pub gains: BTreeMap<String, f64>,
}

impl Case {
    /// All the integral gains 0: plain IDA-PBC.
    pub fn is_plain_ida_pbc(&self, system: &System) -> bool {
        system
            .integral_gains()
            .iter()
            .all(|g| self.gain(system, g) == 0.0)
    }

    /// The value of a gain in this case: its own, else the model's default.
    pub fn gain(&self, system: &System, name: &str) -> f64 {
        self.gains.get(name).copied().unwrap_or_else(|| {
            system
                .model()
                .params
                .iter()
                .find(|p| p.name == name)
                .map(|p| p.default)
                .unwrap_or(f64::NAN)
        })
    }
}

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

impl Scenario {
    /// Parses and validates TOML text, which must state `name` and `system`.
    pub fn from_toml_str(s: &str) -> Result<Self, ScenarioError> {
        Self::parse(s, None)
    }

    /// Parses and validates a shipped file's text; `rel` is its path under `scenarios/`
    /// (`iwp/iwp-cs2.toml`), which gives its name and system.
    pub fn from_shipped(rel: &str, s: &str) -> Result<Self, ScenarioError> {
        Self::parse(s, Some(&Path::new("scenarios").join(rel)))
    }

    /// Fills `name` and `system` from `scenarios/<system>/<name>.toml`. The directory gives
    /// the system only if it is a registered system's name (a file elsewhere states its
    /// system), and a stated system it contradicts is refused (a copied file). A stated name
    /// is kept (`tuned.toml` replays its scenario under its own name); the shipped files
    /// state none (a test checks it).
    fn name_from_path(&mut self, path: &Path) -> Result<(), ScenarioError> {
        let part = |p: Option<&std::ffi::OsStr>| p.and_then(|s| s.to_str()).map(str::to_string);
        let dir = part(path.parent().and_then(Path::file_name))
            .filter(|d| system::names().contains(&d.as_str()));
        match dir {
            Some(d) if self.system.is_empty() => self.system = d,
            Some(d) if self.system != d => {
                return Err(ScenarioError::PathMismatch {
                    path: path.to_owned(),
                    key: "system",
                    stated: self.system.clone(),
                    from_path: d,
                })
            }
            _ => {}
        }
        if self.name.is_empty() {
            self.name = part(path.file_stem()).unwrap_or_default();
        }
        Ok(())
    }

    /// Reads, parses and validates a scenario file.
    pub fn load(path: impl AsRef<Path>) -> Result<Self, ScenarioError> {
        let path = path.as_ref();
        let text = std::fs::read_to_string(path).map_err(|source| ScenarioError::Io {
            path: path.to_owned(),
            source,
        })?;
        Self::parse(&text, Some(path))
    }

    fn parse(text: &str, path: Option<&Path>) -> Result<Self, ScenarioError> {
        let mut sc: Self = toml::from_str(text).map_err(|source| ScenarioError::Parse {
            path: path.map(Path::to_owned),
            source,
        })?;
        if let Some(model) = sc.model.take() {
            // Relative to the scenario file (to the working directory for text).
            let model = match path.and_then(Path::parent) {
                Some(dir) if model.is_relative() => dir.join(model),
                _ => model,
            };
            let system = system::load_file(&model).map_err(|source| ScenarioError::System {
                name: sc.name.clone(),
                source,
            })?;
            // A stated system (a tuned copy writes both) must be the file's.
            if !sc.system.is_empty() && sc.system != system.name {
                return Err(ScenarioError::SystemAndModel {
                    path: path.map(Path::to_owned),
                    system: sc.system,
                    model,
                });
            }
            sc.system = system.name.to_string();
            sc.model = Some(system.file().map_or(model, Path::to_owned));
        } else if let Some(p) = path {
            sc.name_from_path(p)?;
        }
        if sc.name.is_empty() {
            if let Some(p) = path {
                sc.name = p
                    .file_stem()
                    .and_then(|s| s.to_str())
                    .unwrap_or_default()
                    .to_string();
            }
        }
        for (key, v) in [("system", &sc.system), ("name", &sc.name)] {
            if v.is_empty() {
                return Err(ScenarioError::Unnamed {
                    path: path.map(Path::to_owned),
                    key,
                });
            }
        }
        sc.validate()?;
        sc.inherit_default_gains()?;
        Ok(sc)
    }

    /// Writes the model's default into every case for each gain the case does not name, so
    /// that a loaded case lists all its gains (what `tune` shows and writes back), while the
    /// file names only those that differ.
    fn inherit_default_gains(&mut self) -> Result<(), ScenarioError> {
        let system = self.system()?;
        for c in &mut self.cases {
            for p in &system.model().params {
                if p.kind == idapbc_codegen::ir::ParamKind::Gain {
                    c.gains.entry(p.name.clone()).or_insert(p.default);
                }
            }
        }
        Ok(())
    }

    /// This scenario restated to run the model file at `json` instead of its shipped system
    /// (the runtime path, checked against the compiled one): `model` = the file; the plant's
    /// preset and options as the shipped plant's parameters by name (a model file's plant has
    /// one preset, its defaults); the actuator as its values; no `[reproduce]` actuators.
    /// Loaded through its TOML text, as a user's file is.
    pub fn through_model_file(&self, json: &Path) -> Result<Scenario, ScenarioError> {
        let file = system::load_file(json).map_err(|source| ScenarioError::System {
            name: self.name.clone(),
            source,
        })?;
        let physical: Vec<&str> = file
            .model()
            .params
            .iter()
            .filter(|p| p.kind == idapbc_codegen::ir::ParamKind::Physical)
            .map(|p| p.name.as_str())
            .collect();
        let as_overrides = |spec: &PlantSpec| -> Result<PlantSpec, ScenarioError> {
            let hand = self.build_plant(spec)?;
            Ok(PlantSpec {
                preset: None,
                overrides: hand
                    .params()
                    .into_iter()
                    .filter(|(n, _)| physical.contains(n))
                    .map(|(n, v)| (n.to_string(), v))
                    .collect(),
                options: BTreeMap::new(),
            })
        };
        let mut out = self.clone();
        out.plant = as_overrides(&self.plant)?;
        out.controller.model = self
            .controller
            .model
            .as_ref()
            .map(as_overrides)
            .transpose()?;
        let a = self.actuator(None)?;
        out.actuator = ActuatorSpec {
            preset: None,
            v_max: a.v_max,
            v_dz: a.v_dz,
        };
        out.reproduce.actuators.clear();
        out.system = String::new();
        out.model = Some(json.to_owned());
        let text = toml::to_string(&out).map_err(|e| ScenarioError::Sim {
            name: self.name.clone(),
            source: SimError::BadConfig(format!("cannot restate the scenario as TOML: {e}")),
        })?;
        Scenario::from_toml_str(&text)
    }

    /// The plant of `spec` for this scenario's system, a refusal named by the scenario.
    fn build_plant(&self, spec: &PlantSpec) -> Result<Box<dyn plant::PlantModel>, ScenarioError> {
        self.system()?
            .plant
            .build(spec)
            .map_err(|source| ScenarioError::Plant {
                name: self.name.clone(),
                source,
            })
    }

    /// The system: the model file's, or the shipped system of that name.
    pub fn system(&self) -> Result<&'static System, ScenarioError> {
        match &self.model {
            Some(path) => system::load_file(path),
            None => system::lookup(&self.system),
        }
        .map_err(|source| ScenarioError::System {
            name: self.name.clone(),
            source,
        })
    }

    /// The actuator of a preset name of this scenario's system, with the file's overrides.
    pub fn actuator(&self, preset: Option<&str>) -> Result<Actuator, ScenarioError> {
        let system = self.system()?;
        let name = preset
            .or(self.actuator.preset.as_deref())
            .unwrap_or("ideal");
        let mut a = system
            .plant
            .actuator(name)
            .ok_or_else(|| ScenarioError::UnknownActuator {
                name: self.name.clone(),
                system: system.name,
                preset: name.to_string(),
                known: system.plant.actuator_names().join(", "),
            })?;
        if preset.is_none() {
            if let Some(v) = self.actuator.v_max {
                a.v_max = Some(v);
            }
            if let Some(v) = self.actuator.v_dz {
                a.v_dz = Some(v);
            }
        }
        Ok(a)
    }

    fn sensor(&self, state: [&'static str; 4]) -> Result<Sensor, ScenarioError> {
        let bad = |what: String| ScenarioError::BadSensor {
            name: self.name.clone(),
            what,
        };
        let mut s = Sensor {
            seed: self.sensor.seed,
            ..Sensor::ideal()
        };
        for (coord, &n) in &self.sensor.counts_per_rev {
            let i = state[..2].iter().position(|q| q == coord).ok_or_else(|| {
                bad(format!(
                    "counts_per_rev of {coord:?}: not a configuration coordinate ({}, {})",
                    state[0], state[1]
                ))
            })?;
            s.counts_per_rev[i] = Some(n);
        }
        for (channel, &sd) in &self.sensor.noise_std {
            let i = state.iter().position(|q| q == channel).ok_or_else(|| {
                bad(format!(
                    "noise_std of {channel:?}: not a state ({})",
                    state.join(", ")
                ))
            })?;
            s.noise_std[i] = sd;
        }
        Ok(s)
    }

    /// The simulation settings shared by every case, on the scenario's own plant (or on
    /// `plant` instead, for a perturbed one), with its actuator or the named preset.
    pub fn sim_config_with(
        &self,
        plant: Option<Arc<dyn plant::PlantModel>>,
        actuator: Option<&str>,
    ) -> Result<SimConfig, ScenarioError> {
        let system = self.system()?;
        let plant = match plant {
            Some(p) => p,
            None => Arc::from(self.build_plant(&self.plant)?),
        };
        let state = plant.state_names();
        if state.as_slice() != system.state {
            return Err(ScenarioError::StateMismatch {
                name: self.name.clone(),
                plant: state,
                law: system.state.to_vec(),
            });
        }
        let cfg = SimConfig {
            sensor: self.sensor(state)?,
            initial_state: self.initial_state,
            zeta0: self.zeta0,
            duration: self.duration,
            output_dt: self.output_dt,
            disturbance: self.disturbance,
            actuator: self.actuator(actuator)?,
            mode: self.control,
            integrator: self.integrator,
            plant,
        };
        cfg.validate().map_err(|source| ScenarioError::Sim {
            name: self.name.clone(),
            source,
        })?;
        Ok(cfg)
    }

    /// [`Scenario::sim_config_with`] on the scenario's plant and actuator.
    pub fn sim_config(&self) -> Result<SimConfig, ScenarioError> {
        self.sim_config_with(None, None)
    }

    pub fn case(&self, number: u32) -> Option<&Case> {
        self.cases.iter().find(|c| c.number == number)
    }

    /// The signals the metrics score: the file's, or the configuration coordinates.
    pub fn signals(&self, system: &System) -> Vec<String> {
        if self.metrics.signals.is_empty() {
            system.state[..2].iter().map(|s| s.to_string()).collect()
        } else {
            self.metrics.signals.clone()
        }
    }

    pub fn validate(&self) -> Result<(), ScenarioError> {
        let name = || self.name.clone();
        let system = self.system()?;
        let cfg = self.sim_config()?;
        if self.swingup.is_some() {
            if system
                .model()
                .function(idapbc_codegen::interface::swingup::FUNCTION)
                .is_none()
            {
                return Err(ScenarioError::NoSwingUp {
                    name: name(),
                    system: system.name,
                });
            }
            if !matches!(self.control, ControlMode::Sampled { .. }) {
                return Err(ScenarioError::SwingUpNotSampled { name: name() });
            }
            if let Some(spec) = &self.swingup {
                spec.free_index(system)
                    .map_err(|why| ScenarioError::SwingUpFree { name: name(), why })?;
            }
        }
        for (i, &v) in self.initial_state.iter().enumerate() {
            let [lo, hi] = system.guard[i];
            if self.swingup.is_none() && !(lo <= v && v <= hi) {
                return Err(ScenarioError::InitialOutOfDomain {
                    name: name(),
                    input: system.state[i],
                    value: v,
                    lo,
                    hi,
                });
            }
        }
        for a in &self.reproduce.actuators {
            self.actuator(Some(a))?;
        }
        if self.cases.is_empty() {
            return Err(ScenarioError::NoCases(name()));
        }
        let nominal = self.nominal_params(&*cfg.plant)?;
        let defaults = system.controller_params(&nominal, &BTreeMap::new());
        if let Ok(params) = defaults {
            system
                .law(&params, self.controller.config())
                .map_err(|source| ScenarioError::Controller {
                    name: name(),
                    source,
                })?;
        }
        let integral = system.integral_gains();
        let mut seen = BTreeSet::new();
        for c in &self.cases {
            if c.number == 0 || !seen.insert(c.number) {
                return Err(ScenarioError::BadCaseNumber {
                    name: name(),
                    number: c.number,
                });
            }
            if c.label.trim().is_empty() {
                return Err(ScenarioError::EmptyLabel {
                    name: name(),
                    case: c.number,
                });
            }
            system
                .controller_params(&nominal, &c.gains)
                .map_err(|source| ScenarioError::Gain {
                    name: name(),
                    case: c.number,
                    source,
                })?;
            let positive = integral.iter().filter(|g| c.gain(system, g) > 0.0).count();
            if positive != 0 && positive != integral.len() {
                return Err(ScenarioError::MixedIntegralGains {
                    name: name(),
                    case: c.number,
                    gains: integral.join(", "),
                });
            }
        }
        for c in &self.cases {
            if let Some(target) = c.compare_to {
                if target == c.number || !seen.contains(&target) {
                    return Err(ScenarioError::BadCompareTo {
                        name: name(),
                        case: c.number,
                        target,
                    });
                }
            }
        }
        let m = &self.metrics;
        let bad = |what: String| Err(ScenarioError::BadMetrics { name: name(), what });
        let mut known: Vec<&str> = vec![TIME];
        known.extend(system.state);
        known.extend(LAW_COLUMNS);
        known.push(V_MOTOR);
        if let Some(s) = m.signals.iter().find(|s| !known.contains(&s.as_str())) {
            return bad(format!(
                "unknown signal {s:?} (known: {})",
                known.join(", ")
            ));
        }
        if !(m.steady_state_window > 0.0 && m.steady_state_window <= self.duration) {
            return bad(format!(
                "steady_state_window {} must be in (0, duration]",
                m.steady_state_window
            ));
        }
        if !(m.settling_band > 0.0 && m.settling_band < 1.0) {
            return bad(format!(
                "settling_band {} must be in (0, 1)",
                m.settling_band
            ));
        }
        if let Some(w) = m.oscillation_window {
            if !(w > 0.0 && w <= self.duration) {
                return bad(format!("oscillation_window {w} must be in (0, duration]"));
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const MINIMAL: &str = r#"
name = "t"
system = "uips"
duration = 1.0
initial_state = [0.1, 0.3, 0.0, 0.0]
[plant]
preset = "paper"
[[cases]]
number = 1
label = "a"
k = 1.0
P = 1.0
K_v = 1.0
K_v_hat = 1.0
c1 = 0.0
c2 = 0.0
c3 = 0.0
"#;

    #[test]
    fn minimal_parses_with_defaults() {
        let s = Scenario::from_toml_str(MINIMAL).unwrap();
        assert_eq!(s.output_dt, 1e-3);
        assert_eq!(s.disturbance, Disturbance::None);
        assert_eq!(s.control, ControlMode::Continuous);
        assert!(s.actuator(None).unwrap().is_ideal());
        let system = s.system().unwrap();
        assert!(s.cases[0].is_plain_ida_pbc(system));
        assert_eq!(s.signals(system), ["x", "theta"]);
        // A gain the case does not set keeps the model's default.
        let short = MINIMAL.replacen("k = 1.0\n", "", 1);
        let s = Scenario::from_toml_str(&short).unwrap();
        assert_eq!(s.cases[0].gain(s.system().unwrap(), "k"), 5.0);
    }

    #[test]
    fn name_and_system_come_from_the_path() {
        let body = MINIMAL.replacen("name = \"t\"\nsystem = \"uips\"\n", "", 1);
        assert_ne!(body, MINIMAL);
        let s = Scenario::from_shipped("uips/cs9.toml", &body).unwrap();
        assert_eq!((s.name.as_str(), s.system.as_str()), ("cs9", "uips"));
        // A stated key the path contradicts is refused, naming the key.
        let e = Scenario::from_shipped("iwp/t.toml", MINIMAL).unwrap_err();
        assert!(
            matches!(&e, ScenarioError::PathMismatch { key: "system", stated, from_path, .. }
                if stated == "uips" && from_path == "iwp"),
            "{e}"
        );
        assert_eq!(
            Scenario::from_shipped("uips/other.toml", MINIMAL)
                .unwrap()
                .name,
            "t"
        );
        // Elsewhere (a directory that is not a system's) the file states its system.
        let dir = std::env::temp_dir().join(format!("idapbc-scn-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let f = dir.join("mine.toml");
        std::fs::write(&f, &body).unwrap();
        let e = Scenario::load(&f).unwrap_err();
        assert!(
            matches!(e, ScenarioError::Unnamed { key: "system", .. }),
            "{e}"
        );
        std::fs::write(&f, format!("system = \"uips\"\n{body}")).unwrap();
        assert_eq!(Scenario::load(&f).unwrap().name, "mine");
        std::fs::write(&f, MINIMAL).unwrap();
        assert_eq!(
            Scenario::load(&f).unwrap().name,
            "t",
            "a stated name is kept"
        );
        std::fs::remove_dir_all(&dir).unwrap();
        assert!(matches!(
            err_of(&body),
            ScenarioError::Unnamed { path: None, .. }
        ));
    }

    #[test]
    fn the_shipped_files_state_neither_name_nor_system() {
        let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../scenarios");
        let mut n = 0;
        for dir in std::fs::read_dir(&root).unwrap().flatten() {
            for f in std::fs::read_dir(dir.path()).unwrap().flatten() {
                let text = std::fs::read_to_string(f.path()).unwrap();
                let v: toml::Table = toml::from_str(&text).unwrap();
                for key in ["name", "system"] {
                    assert!(!v.contains_key(key), "{}: states {key}", f.path().display());
                }
                n += 1;
            }
        }
        assert!(n >= 13, "{n} shipped files");
    }

    fn err_of(text: &str) -> ScenarioError {
        Scenario::from_toml_str(text).unwrap_err()
    }

    #[test]
    fn unknown_keys_are_errors_everywhere() {
        for (from, to) in [
            ("duration = 1.0", "duration = 1.0\ndurration = 2.0"),
            (
                "[plant]",
                "[disturbance]\nkind = \"step\"\nd = 0.1\nt0 = 0.5\nt1 = 3.0\n[plant]",
            ),
            ("[plant]", "[disturbance]\nkind = \"ramp\"\n[plant]"),
            (
                "[plant]",
                "[control]\nmode = \"sampled\"\nfs = 1.0\nx = 1\n[plant]",
            ),
            ("[plant]", "[actuator]\nvmax = 12.0\n[plant]"),
            ("[plant]", "[integrator]\nrtoll = 1e-6\n[plant]"),
            ("[plant]", "[sensor]\ncount_per_rev = {}\n[plant]"),
            ("[plant]", "[controller]\nvmax = 12.0\n[plant]"),
            (
                "[plant]",
                "[controller]\ndead_zone = { v_dz = 2.0, width = 0.1 }\n[plant]",
            ),
            (
                "[plant]",
                "[controller]\ndead_zone = { v_dz = 2.0, band = 0.1, centre = \"middle\" }\n[plant]",
            ),
        ] {
            let text = MINIMAL.replacen(from, to, 1);
            assert!(
                matches!(err_of(&text), ScenarioError::Parse { .. }),
                "accepted: {to}"
            );
        }
        // Names checked against the system: a plant key, an override, a gain.
        let e =
            err_of(&MINIMAL.replacen("preset = \"paper\"", "preset = \"paper\"\nmass = 1.0", 1));
        assert!(matches!(e, ScenarioError::Plant { .. }), "{e}");
        let e = err_of(&MINIMAL.replacen(
            "preset = \"paper\"",
            "preset = \"paper\"\n[plant.overrides]\nMM = 1.0",
            1,
        ));
        assert!(e.to_string().contains("unknown parameter \"MM\""), "{e}");
        let e = err_of(&MINIMAL.replacen("c3 = 0.0", "c3 = 0.0\nc4 = 0.0", 1));
        assert!(e.to_string().contains("unknown gain \"c4\""), "{e}");
        let e = err_of(&MINIMAL.replacen("c3 = 0.0", "c3 = 0.0\nM = 0.1", 1));
        assert!(e.to_string().contains("M is a physical parameter"), "{e}");
        let e = err_of(&MINIMAL.replacen("system = \"uips\"", "system = \"segway\"", 1));
        assert!(e.to_string().contains("no system named \"segway\""), "{e}");
    }

    #[test]
    fn semantic_errors_are_named() {
        let e = err_of(&MINIMAL.replacen("c1 = 0.0", "c1 = 0.1", 1));
        assert!(matches!(e, ScenarioError::MixedIntegralGains { .. }), "{e}");
        let e = err_of(&MINIMAL.replacen("c3 = 0.0", "c3 = 0.0\ncompare_to = 1", 1));
        assert!(matches!(e, ScenarioError::BadCompareTo { .. }), "{e}");
        let e = err_of(&MINIMAL.replacen("[0.1, 0.3,", "[0.1, 1.6,", 1));
        assert!(
            matches!(e, ScenarioError::InitialOutOfDomain { input: "theta", .. }),
            "{e}"
        );
        let e = err_of(&MINIMAL.replacen("duration = 1.0", "duration = 1.0005", 1));
        assert!(matches!(e, ScenarioError::Sim { .. }), "{e}");
        let e = err_of(&MINIMAL.replacen("[plant]", "[metrics]\nsignals = [\"xx\"]\n[plant]", 1));
        assert!(matches!(e, ScenarioError::BadMetrics { .. }), "{e}");
        let e = err_of(&MINIMAL.replacen(
            "[plant]",
            "[controller]\ndead_zone = { v_dz = 2.0, band = 0.0 }\n[plant]",
            1,
        ));
        assert!(
            matches!(e, ScenarioError::Controller { .. }) && e.to_string().contains("`band`"),
            "{e}"
        );
        let e = err_of(&MINIMAL.replacen(
            "[plant]",
            "[controller]\nv_max = 1.0\ndead_zone = { v_dz = 2.0, band = 0.1 }\n[plant]",
            1,
        ));
        assert!(e.to_string().contains("below v_max"), "{e}");
        let e = err_of(&MINIMAL.replacen("[plant]", "[actuator]\npreset = \"lab\"\n[plant]", 1));
        assert!(matches!(e, ScenarioError::UnknownActuator { .. }), "{e}");
        let e = err_of(&MINIMAL.replacen(
            "[plant]",
            "[sensor]\ncounts_per_rev = { x_dot = 10 }\n[plant]",
            1,
        ));
        assert!(matches!(e, ScenarioError::BadSensor { .. }), "{e}");
        let dup = format!(
            "{MINIMAL}{}",
            &MINIMAL[MINIMAL.find("[[cases]]").unwrap()..]
        );
        assert!(matches!(
            err_of(&dup),
            ScenarioError::BadCaseNumber { number: 1, .. }
        ));
    }

    #[test]
    fn sensors_and_actuators_by_name() {
        let text = MINIMAL.replacen(
            "[plant]",
            "[control]\nmode = \"sampled\"\nfs = 1000.0\n[sensor]\ncounts_per_rev = { theta = 4096, x = 1000 }\nnoise_std = { theta_dot = 0.01 }\n[actuator]\npreset = \"rig\"\nv_dz = 0.0\n[plant]",
            1,
        );
        let s = Scenario::from_toml_str(&text).unwrap();
        let cfg = s.sim_config().unwrap();
        assert_eq!(cfg.sensor.counts_per_rev, [Some(1000), Some(4096)]);
        assert_eq!(cfg.sensor.noise_std, [0.0, 0.0, 0.0, 0.01]);
        assert_eq!(
            (cfg.actuator.v_max, cfg.actuator.v_dz),
            (Some(12.0), Some(0.0))
        );
        let ideal = s.sim_config_with(None, Some("ideal")).unwrap();
        assert!(ideal.actuator.is_ideal());
    }
}
