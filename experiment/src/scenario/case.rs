//! One numbered case: the gains it sets by name, read against the system's model.

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};

use crate::system::System;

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
