//! From the file's names to the simulator's values: the system, the plant of a spec, the
//! actuator of a preset, the sensor by coordinate name, and the [`SimConfig`] every case of
//! the scenario shares.

use std::sync::Arc;

use plant::{Actuator, PlantSpec, Sensor};

use super::{Case, Scenario, ScenarioError};
use crate::sim::SimConfig;
use crate::system::{self, System};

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

    /// The plant of `spec` for this scenario's system, a refusal named by the scenario.
    pub(super) fn build_plant(
        &self,
        spec: &PlantSpec,
    ) -> Result<Box<dyn plant::PlantModel>, ScenarioError> {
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
}
