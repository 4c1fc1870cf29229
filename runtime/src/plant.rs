//! The plant of a model file: q̈ = f + g v + g_dist d from its `plant` function (the
//! module's M, V, D and actuator map, friction and back-EMF included), as a
//! [`plant::PlantModel`], so that the integrators, sensors, disturbances and actuators of the
//! `plant` crate drive it like a hand-written one.

use std::f64::consts::TAU;

use plant::{PlantModel, State};

use crate::error::LoadError;
use crate::load::{Params, Runtime};
use crate::regs::Image;

/// A model file's plant at one parameter set.
#[derive(Clone, Debug)]
pub struct RuntimePlant {
    params: Params,
    image: Image,
    names: [&'static str; 4],
    /// −(g·g_dist)/(g_dist·g_dist) at rest: the `k` of `d = −k v_d`.
    voltage_to_d: f64,
    per_rev: [f64; 2],
    physical: Vec<(&'static str, f64)>,
}

impl RuntimePlant {
    /// The plant at `params` (its physical ones; gains do not enter `plant`), which it does
    /// not validate. Refused for a model that is not 2-DOF, which [`plant::State`] is.
    ///
    /// An encoder revolution measures what the model file's `rig` says (`per_rev`); without
    /// one, 2π on an angle (unit `rad`) and one unit on any other coordinate: see
    /// [`RuntimePlant::with_per_rev`].
    pub fn new(params: &Params) -> Result<Self, LoadError> {
        let inner = &*params.rt.0;
        let Some(pt) = &inner.plant else {
            return Err(LoadError::NotTwoDof {
                model: inner.model.name.clone(),
                n: inner.state.len() / 2,
            });
        };
        let mut p = RuntimePlant {
            names: pt.names,
            image: params.rt.image(&params.values),
            params: params.clone(),
            voltage_to_d: f64::NAN,
            per_rev: match &inner.model.rig {
                Some(rig) => [rig.per_rev[0], rig.per_rev[1]],
                None => pt.angle.map(|a| if a { TAU } else { 1.0 }),
            },
            physical: inner
                .physical
                .iter()
                .map(|&id| (inner.param_names[id.index()], params.get_id(id)))
                .collect(),
        };
        let (_, g, g_dist) = p.terms(&[0.0; 4]);
        let gg = g_dist[0] * g_dist[0] + g_dist[1] * g_dist[1];
        p.voltage_to_d = -(g[0] * g_dist[0] + g[1] * g_dist[1]) / gg;
        Ok(p)
    }

    /// The same plant with what an encoder revolution measures on each coordinate (the
    /// cart-pole's pulley circumference on x).
    pub fn with_per_rev(mut self, per_rev: [f64; 2]) -> Self {
        self.per_rev = per_rev;
        self
    }

    /// The model it runs.
    pub fn runtime(&self) -> &Runtime {
        &self.params.rt
    }

    /// The parameters it was built from.
    pub fn params(&self) -> &Params {
        &self.params
    }

    /// `f`, `g` and `g_dist` at `s`.
    #[inline]
    pub fn terms(&self, s: &State) -> ([f64; 2], [f64; 2], [f64; 2]) {
        let mut o = [0.0; 6];
        // Always there: `new` refuses a model without one.
        if let Some(pt) = &self.params.rt.0.plant {
            pt.tape.call(&self.image, s, 0.0, &mut o);
        }
        ([o[0], o[1]], [o[2], o[3]], [o[4], o[5]])
    }
}

impl PlantModel for RuntimePlant {
    fn state_names(&self) -> [&'static str; 4] {
        self.names
    }

    #[inline]
    fn accel(&self, s: &State, v: f64, d: f64) -> [f64; 2] {
        let (f, g, g_dist) = self.terms(s);
        [0, 1].map(|i| f[i] + g[i] * v + g_dist[i] * d)
    }

    fn voltage_to_d(&self) -> f64 {
        self.voltage_to_d
    }

    fn per_rev(&self) -> [f64; 2] {
        self.per_rev
    }

    fn params(&self) -> Vec<(&'static str, f64)> {
        self.physical.clone()
    }
}
