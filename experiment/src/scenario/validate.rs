//! The checks a scenario passes before anything runs: everything it names exists in its
//! system, and its cases, domain and metrics make sense, so that a bad file fails at load
//! with a named error rather than part-way through a batch of runs.

use std::collections::BTreeSet;

use super::{Scenario, ScenarioError};
use crate::sim::ControlMode;
use crate::trajectory::{LAW_COLUMNS, TIME, V_MOTOR};

impl Scenario {
    pub fn validate(&self) -> Result<(), ScenarioError> {
        let name = || self.name.clone();
        let system = self.system()?;
        let cfg = self.sim_config()?;
        if self.swingup.is_some() {
            if system
                .meta()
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
            let params = system
                .controller_params(&nominal, &c.gains)
                .map_err(|source| ScenarioError::Gain {
                    name: name(),
                    case: c.number,
                    source,
                })?;
            // The `[controller]` settings, on every case's own parameters: a setting the law
            // refuses is the file's error, whatever the case.
            system
                .law(&params, self.controller.config())
                .map_err(|source| ScenarioError::Controller {
                    name: name(),
                    source,
                })?;
            let positive = system
                .integral_decls()
                .filter(|p| c.gain_of(p) > 0.0)
                .count();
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
