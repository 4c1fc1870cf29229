//! Scenario files (`scenarios/*.toml`): plant, initial state, disturbance,
//! actuator, sensor, control mode, integrator, metrics and the numbered
//! cases of spec §5. Unknown keys are errors, so a typo cannot be ignored.

use crate::actuator::Actuator;
use crate::disturbance::Disturbance;
use crate::integrate::IntegratorConfig;
use crate::params::{Convention, PlantParams};
use crate::sensor::Sensor;
use crate::sim::{ControlMode, SimConfig, SimError};
use serde::{Deserialize, Serialize};
use std::collections::BTreeSet;
use std::f64::consts::FRAC_PI_2;
use std::path::{Path, PathBuf};

/// One scenario file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scenario {
    /// Short id, e.g. `cs2`.
    pub name: String,
    #[serde(default)]
    pub description: String,
    /// `T` (s).
    pub duration: f64,
    /// `(x, θ, ẋ, θ̇)` at `t = 0`.
    pub initial_state: [f64; 4],
    #[serde(default)]
    pub zeta0: f64,
    #[serde(default = "default_output_dt")]
    pub output_dt: f64,
    pub plant: PlantSpec,
    #[serde(default)]
    pub disturbance: Disturbance,
    #[serde(default)]
    pub actuator: ActuatorSpec,
    #[serde(default)]
    pub sensor: Sensor,
    #[serde(default)]
    pub control: ControlMode,
    #[serde(default)]
    pub integrator: IntegratorConfig,
    #[serde(default)]
    pub metrics: MetricsSpec,
    pub cases: Vec<Case>,
}

fn default_output_dt() -> f64 {
    1e-3
}

/// Parameter preset.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ParamPreset {
    /// [`PlantParams::paper`].
    Paper,
    /// [`PlantParams::rig`].
    Rig,
}

/// `[plant]`: a preset, the convention, and per-field overrides.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PlantSpec {
    pub preset: ParamPreset,
    #[serde(default)]
    pub convention: Convention,
    #[serde(default)]
    pub overrides: ParamOverrides,
}

/// `[plant.overrides]`: any of the fields of [`PlantParams`].
#[allow(non_snake_case)]
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ParamOverrides {
    pub g: Option<f64>,
    pub r: Option<f64>,
    pub R: Option<f64>,
    pub B: Option<f64>,
    pub kt: Option<f64>,
    pub l: Option<f64>,
    pub b1: Option<f64>,
    pub b2: Option<f64>,
    pub J: Option<f64>,
    pub m: Option<f64>,
    pub M: Option<f64>,
}

impl PlantSpec {
    /// The preset with the overrides applied (not yet validated).
    pub fn params(&self) -> PlantParams {
        let mut p = match self.preset {
            ParamPreset::Paper => PlantParams::paper(),
            ParamPreset::Rig => PlantParams::rig(),
        };
        let o = &self.overrides;
        let pairs = [
            (&mut p.g, o.g),
            (&mut p.r, o.r),
            (&mut p.R, o.R),
            (&mut p.B, o.B),
            (&mut p.kt, o.kt),
            (&mut p.l, o.l),
            (&mut p.b1, o.b1),
            (&mut p.b2, o.b2),
            (&mut p.J, o.J),
            (&mut p.m, o.m),
            (&mut p.M, o.M),
        ];
        for (field, value) in pairs {
            if let Some(v) = value {
                *field = v;
            }
        }
        p
    }
}

/// Actuator preset.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ActuatorPreset {
    /// [`Actuator::ideal`].
    #[default]
    Ideal,
    /// [`Actuator::rig`]: 12 V saturation, 2 V dead zone.
    Rig,
}

/// `[actuator]`: a preset, then `v_max` / `v_dz` overrides (`v_max = inf`
/// or `v_dz = 0.0` switches that part off).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ActuatorSpec {
    #[serde(default)]
    pub preset: ActuatorPreset,
    pub v_max: Option<f64>,
    pub v_dz: Option<f64>,
}

impl ActuatorSpec {
    pub fn actuator(&self) -> Actuator {
        let mut a = match self.preset {
            ActuatorPreset::Ideal => Actuator::ideal(),
            ActuatorPreset::Rig => Actuator::rig(),
        };
        if let Some(v) = self.v_max {
            a.v_max = Some(v);
        }
        if let Some(v) = self.v_dz {
            a.v_dz = Some(v);
        }
        a
    }
}

/// `[metrics]`: what to report (see `metrics`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct MetricsSpec {
    /// Trajectory columns to score, e.g. `["x", "theta"]`.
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
            signals: vec!["x".into(), "theta".into()],
            steady_state_window: 1.0,
            settling_band: 0.02,
            oscillation_window: None,
        }
    }
}

/// The columns a metric may name.
pub const SIGNALS: [&str; 10] = [
    "x",
    "theta",
    "x_dot",
    "theta_dot",
    "zeta",
    "u1",
    "v",
    "d",
    "v_motor",
    "t",
];

/// One numbered case: the gains of (13), (24), (25).
#[allow(non_snake_case)]
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Case {
    /// The paper's case number (1-based).
    pub number: u32,
    /// Figure legend.
    pub label: String,
    /// `φ(θ) = k sin θ` (Table II step 2).
    pub k: f64,
    /// Potential gain `P` (Table II step 4).
    pub P: f64,
    /// Damping injection gain in `u_di` (13).
    pub K_v: f64,
    /// Damping gain of the model `ξ̂` in (25).
    pub K_v_hat: f64,
    pub c1: f64,
    pub c2: f64,
    pub c3: f64,
    /// Case number whose trajectory is this case's reference (CS3); without
    /// it the reference is the set point 0.
    #[serde(default)]
    pub compare_to: Option<u32>,
}

impl Case {
    /// `c1 = c2 = c3 = 0`: plain IDA-PBC.
    pub fn is_plain_ida_pbc(&self) -> bool {
        self.c1 == 0.0 && self.c2 == 0.0 && self.c3 == 0.0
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
    Sim { name: String, source: SimError },
    #[error("scenario {0}: no cases")]
    NoCases(String),
    #[error("scenario {name}: case number {number} is used twice or is 0")]
    BadCaseNumber { name: String, number: u32 },
    #[error("scenario {name}, case {case}: empty label")]
    EmptyLabel { name: String, case: u32 },
    #[error("scenario {name}, case {case}: gain {gain} = {value} {why}")]
    BadGain {
        name: String,
        case: u32,
        gain: &'static str,
        value: f64,
        why: &'static str,
    },
    #[error(
        "scenario {name}, case {case}: c1, c2, c3 must be all 0 (IDA-PBC) or all > 0 (iIDA-PBC)"
    )]
    MixedIntegralGains { name: String, case: u32 },
    #[error("scenario {name}, case {case}: compare_to {target} is not another case")]
    BadCompareTo {
        name: String,
        case: u32,
        target: u32,
    },
    #[error("scenario {name}: initial theta {theta} is outside (-pi/2, pi/2), where M_d is not positive definite (Remark 3)")]
    ThetaOutOfDomain { name: String, theta: f64 },
    #[error("scenario {name}: bad metrics: {what}")]
    BadMetrics { name: String, what: String },
}

impl Scenario {
    /// Parses and validates TOML text.
    pub fn from_toml_str(s: &str) -> Result<Self, ScenarioError> {
        let sc: Self =
            toml::from_str(s).map_err(|source| ScenarioError::Parse { path: None, source })?;
        sc.validate()?;
        Ok(sc)
    }

    /// Reads, parses and validates a scenario file.
    pub fn load(path: impl AsRef<Path>) -> Result<Self, ScenarioError> {
        let path = path.as_ref();
        let text = std::fs::read_to_string(path).map_err(|source| ScenarioError::Io {
            path: path.to_owned(),
            source,
        })?;
        let sc: Self = toml::from_str(&text).map_err(|source| ScenarioError::Parse {
            path: Some(path.to_owned()),
            source,
        })?;
        sc.validate()?;
        Ok(sc)
    }

    pub fn params(&self) -> PlantParams {
        self.plant.params()
    }

    /// The simulation settings shared by every case.
    pub fn sim_config(&self) -> Result<SimConfig, ScenarioError> {
        let cfg = SimConfig {
            params: self.params(),
            convention: self.plant.convention,
            initial_state: self.initial_state,
            zeta0: self.zeta0,
            duration: self.duration,
            output_dt: self.output_dt,
            disturbance: self.disturbance,
            actuator: self.actuator.actuator(),
            sensor: self.sensor,
            mode: self.control,
            integrator: self.integrator,
        };
        cfg.validate().map_err(|source| ScenarioError::Sim {
            name: self.name.clone(),
            source,
        })?;
        Ok(cfg)
    }

    pub fn case(&self, number: u32) -> Option<&Case> {
        self.cases.iter().find(|c| c.number == number)
    }

    pub fn validate(&self) -> Result<(), ScenarioError> {
        let name = || self.name.clone();
        self.sim_config()?;
        let theta = self.initial_state[1];
        if theta.abs() >= FRAC_PI_2 {
            return Err(ScenarioError::ThetaOutOfDomain {
                name: name(),
                theta,
            });
        }
        if self.cases.is_empty() {
            return Err(ScenarioError::NoCases(name()));
        }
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
            let gains = [
                ("k", c.k, true),
                ("P", c.P, true),
                ("K_v", c.K_v, false),
                ("K_v_hat", c.K_v_hat, false),
                ("c1", c.c1, false),
                ("c2", c.c2, false),
                ("c3", c.c3, false),
            ];
            for (gain, value, strict) in gains {
                let why = if !value.is_finite() {
                    Some("is not finite")
                } else if strict && value <= 0.0 {
                    Some("must be > 0")
                } else if value < 0.0 {
                    Some("must be >= 0")
                } else {
                    None
                };
                if let Some(why) = why {
                    return Err(ScenarioError::BadGain {
                        name: name(),
                        case: c.number,
                        gain,
                        value,
                        why,
                    });
                }
            }
            let positive = [c.c1, c.c2, c.c3].iter().filter(|&&v| v > 0.0).count();
            if positive != 0 && positive != 3 {
                return Err(ScenarioError::MixedIntegralGains {
                    name: name(),
                    case: c.number,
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
        if let Some(s) = m.signals.iter().find(|s| !SIGNALS.contains(&s.as_str())) {
            return bad(format!("unknown signal {s:?} (known: {SIGNALS:?})"));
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
        assert_eq!(s.plant.convention, Convention::Paper);
        assert!(s.actuator.actuator().is_ideal());
        assert_eq!(s.params(), PlantParams::paper());
        assert!(s.cases[0].is_plain_ida_pbc());
    }

    fn err_of(text: &str) -> ScenarioError {
        Scenario::from_toml_str(text).unwrap_err()
    }

    #[test]
    fn unknown_keys_are_errors_everywhere() {
        for (from, to) in [
            ("duration = 1.0", "duration = 1.0\ndurration = 2.0"),
            ("preset = \"paper\"", "preset = \"paper\"\nmass = 1.0"),
            ("c3 = 0.0", "c3 = 0.0\nc4 = 0.0"),
            (
                "preset = \"paper\"",
                "preset = \"paper\"\n[plant.overrides]\nMM = 1.0",
            ),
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
        ] {
            let text = MINIMAL.replacen(from, to, 1);
            assert!(
                matches!(err_of(&text), ScenarioError::Parse { .. }),
                "accepted: {to}"
            );
        }
    }

    #[test]
    fn overrides_and_presets_apply() {
        let text = MINIMAL.replacen(
            "preset = \"paper\"",
            "preset = \"rig\"\nconvention = \"first_principles\"\n[plant.overrides]\nM = 0.2\nb1 = 0.5",
            1,
        );
        let text = text.replacen(
            "[plant]",
            "[actuator]\npreset = \"rig\"\nv_dz = 0.0\n[plant]",
            1,
        );
        let s = Scenario::from_toml_str(&text).unwrap();
        let p = s.params();
        assert_eq!((p.M, p.b1, p.J), (0.2, 0.5, PlantParams::rig().J));
        assert_eq!(s.plant.convention, Convention::FirstPrinciples);
        let a = s.actuator.actuator();
        assert_eq!((a.v_max, a.v_dz), (Some(12.0), Some(0.0)));
        let cfg = s.sim_config().unwrap();
        assert_eq!(cfg.params, p);
    }

    #[test]
    fn semantic_errors_are_named() {
        let e = err_of(&MINIMAL.replacen("K_v = 1.0", "K_v = -1.0", 1));
        assert!(
            matches!(e, ScenarioError::BadGain { gain: "K_v", .. }),
            "{e}"
        );
        let e = err_of(&MINIMAL.replacen("k = 1.0", "k = 0.0", 1));
        assert!(matches!(e, ScenarioError::BadGain { gain: "k", .. }), "{e}");
        let e = err_of(&MINIMAL.replacen("c1 = 0.0", "c1 = 0.1", 1));
        assert!(matches!(e, ScenarioError::MixedIntegralGains { .. }), "{e}");
        let e = err_of(&MINIMAL.replacen("c3 = 0.0", "c3 = 0.0\ncompare_to = 1", 1));
        assert!(matches!(e, ScenarioError::BadCompareTo { .. }), "{e}");
        let e = err_of(&MINIMAL.replacen("[0.1, 0.3,", "[0.1, 1.6,", 1));
        assert!(matches!(e, ScenarioError::ThetaOutOfDomain { .. }), "{e}");
        let e = err_of(&MINIMAL.replacen("duration = 1.0", "duration = 1.0005", 1));
        assert!(matches!(e, ScenarioError::Sim { .. }), "{e}");
        let e = err_of(&MINIMAL.replacen("[plant]", "[plant.overrides]\nl = -1.0\n[plant]", 1));
        // `[plant.overrides]` before `[plant]` is legal TOML; the value is bad.
        assert!(matches!(e, ScenarioError::Sim { .. }), "{e}");
        let e = err_of(&MINIMAL.replacen("[plant]", "[metrics]\nsignals = [\"xx\"]\n[plant]", 1));
        assert!(matches!(e, ScenarioError::BadMetrics { .. }), "{e}");
        let dup = format!(
            "{MINIMAL}{}",
            &MINIMAL[MINIMAL.find("[[cases]]").unwrap()..]
        );
        assert!(matches!(
            err_of(&dup),
            ScenarioError::BadCaseNumber { number: 1, .. }
        ));
    }
}
