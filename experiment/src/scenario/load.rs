//! Reading a scenario: parsing the TOML, resolving a `model` file relative to the scenario,
//! taking `name` and `system` from `scenarios/<system>/<name>.toml`, validating, and writing
//! the model's default gains into each case. Also the restatement of a scenario through a
//! model file, which goes back through the same path as a user's file.

use std::collections::BTreeMap;
use std::path::Path;

use plant::PlantSpec;

use super::{ActuatorSpec, Scenario, ScenarioError};
use crate::sim::SimError;
use crate::system;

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
            for p in &system.meta().params {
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
            .meta()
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
}
