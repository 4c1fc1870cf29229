//! One numbered case: the gains it sets by name, read against the system's model.

use std::collections::BTreeMap;

use idapbc_codegen::ir::{ParamDecl, ParamKind};
use serde::{Deserialize, Serialize};

use crate::system::{LawError, System};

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
        system.integral_decls().all(|p| self.gain_of(p) == 0.0)
    }

    /// The value of the gain `name` in this case: its own, else the model's default. A name
    /// the model does not declare as a gain is an error naming it and the model's gains (a
    /// value for it would be made up, and a NaN would only surface as a failed run).
    pub fn gain(&self, system: &System, name: &str) -> Result<f64, LawError> {
        match system.meta().params.iter().find(|p| p.name == name) {
            Some(p) if p.kind == ParamKind::Gain => Ok(self.gain_of(p)),
            Some(_) => Err(LawError::PhysicalAsGain {
                system: system.name,
                name: name.to_string(),
            }),
            None => Err(LawError::UnknownGain {
                system: system.name,
                name: name.to_string(),
                known: system.gains().join(", "),
            }),
        }
    }

    /// The value in this case of a gain the model declares ([`System::gain_decls`],
    /// [`System::integral_decls`]): its own, else the declared default. Taking the
    /// declaration rather than a name is what makes it infallible.
    pub fn gain_of(&self, gain: &ParamDecl) -> f64 {
        debug_assert_eq!(gain.kind, ParamKind::Gain, "{} is not a gain", gain.name);
        self.gains.get(&gain.name).copied().unwrap_or(gain.default)
    }
}
