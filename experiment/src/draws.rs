//! Plants drawn around the nominal: every physical parameter of the simulated plant (but those
//! kept) as `nominal · (1 + spread · u)`, `u` uniform in [−1, 1] from the seed, the draw's
//! index and the parameter's position alone. One source for the Monte Carlo and the robust
//! tuner, so that a robust tune's draws are the Monte Carlo's of the same seed.

use std::sync::Arc;

use plant::{PlantError, PlantModel, PlantSpec};

use crate::error::{Error, Result};
use crate::run::Prepared;

/// How plants are drawn.
#[derive(Debug, Clone, PartialEq)]
pub struct DrawSpec {
    /// Each parameter is `nominal · (1 + spread · u)`, `u` uniform in [−1, 1].
    pub spread: f64,
    pub seed: u64,
    /// Parameters kept at their nominal values (e.g. `g`); the rest are drawn.
    pub keep: Vec<String>,
}

/// One drawn plant.
#[derive(Debug, Clone)]
pub struct Drawn {
    pub index: usize,
    /// The parameters, by name, and each one's draw `u` in [−1, 1].
    pub params: Vec<(String, f64, f64)>,
    /// The plant, or why it cannot be built (a failed run, not an error of the request).
    pub plant: Result<Arc<dyn PlantModel>, PlantError>,
}

/// The draw of index `index`, parameter `k`: uniform in [−1, 1], from the seed alone.
fn draw(seed: u64, index: usize, k: usize) -> f64 {
    let s = seed
        ^ (index as u64).wrapping_mul(idapbc_rng::GAMMA)
        ^ (k as u64).wrapping_mul(0xC2B2_AE3D_27D4_EB4F);
    2.0 * idapbc_rng::SplitMix64::new(s).next_f64() - 1.0
}

impl DrawSpec {
    /// The drawn parameters and their nominal values (the simulated plant's), checked: the
    /// spread keeps every sign, every kept name is a parameter.
    pub fn nominal(&self, v: &Prepared) -> Result<Vec<(String, f64)>> {
        if !(self.spread.is_finite() && self.spread >= 0.0 && self.spread < 1.0) {
            return Err(Error::Draws(format!(
                "spread {} must be in [0, 1): a parameter must keep its sign",
                self.spread
            )));
        }
        let all = v.config.plant.params();
        for k in &self.keep {
            if !all.iter().any(|(n, _)| n == k) {
                return Err(Error::Draws(format!(
                    "keep {k:?}: not a physical parameter of the {} plant ({})",
                    v.system.name,
                    all.iter().map(|(n, _)| *n).collect::<Vec<_>>().join(", ")
                )));
            }
        }
        Ok(all
            .iter()
            .filter(|(n, _)| !self.keep.iter().any(|k| k == n))
            .map(|(n, x)| (n.to_string(), *x))
            .collect())
    }

    /// The parameters of draw `index`.
    pub fn params(&self, nominal: &[(String, f64)], index: usize) -> Vec<(String, f64, f64)> {
        nominal
            .iter()
            .enumerate()
            .map(|(k, (n, x))| {
                let u = draw(self.seed, index, k);
                (n.clone(), x * (1.0 + self.spread * u), u)
            })
            .collect()
    }

    /// Draw `index`, its plant built.
    pub fn plant(&self, v: &Prepared, nominal: &[(String, f64)], index: usize) -> Drawn {
        let params = self.params(nominal, index);
        let plant = v
            .system
            .plant
            .build(&perturbed_spec(v, &params))
            .map(Arc::from);
        Drawn {
            index,
            params,
            plant,
        }
    }
}

/// The plant spec of a draw: the scenario's, every drawn parameter as an override.
pub fn perturbed_spec(v: &Prepared, params: &[(String, f64, f64)]) -> PlantSpec {
    let mut spec = v.scenario.plant.clone();
    for (n, val, _) in params {
        spec.overrides.insert(n.clone(), *val);
    }
    spec
}
