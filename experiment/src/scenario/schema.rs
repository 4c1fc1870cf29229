//! The TOML schema: one struct per table of a scenario file, `deny_unknown_fields` on each so
//! that a misspelt key is a parse error rather than a silently ignored setting.

use std::collections::BTreeMap;
use std::path::PathBuf;

use plant::{Disturbance, IntegratorConfig, PlantSpec};
use serde::{Deserialize, Serialize};

use super::Case;
use crate::sim::ControlMode;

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
