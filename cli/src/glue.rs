//! The generated controller, seen by the plant's simulator.
//!
//! The controller runs on its own nominal parameters: the scenario's plant
//! parameters (as the paper does, (37)) and the case's gains. The plant may use
//! another convention; the controller is always the generated (paper) model.

use anyhow::{Context, Result};
use controller::model::f64::Params;
use controller::{Config, State, StepError};
use plant::{
    Case, ContinuousController, ControlError, ControlOutput, DiscreteController, SampleOutput,
};

/// The generated parameters for a plant preset and a case's gains.
pub fn params_for(p: &plant::PlantParams, case: &Case) -> Params {
    Params {
        g: p.g,
        r: p.r,
        R: p.R,
        B: p.B,
        kt: p.kt,
        l: p.l,
        b1: p.b1,
        b2: p.b2,
        J: p.J,
        m: p.m,
        M: p.M,
        k: case.k,
        P: case.P,
        K_v: case.K_v,
        K_v_hat: case.K_v_hat,
        c1: case.c1,
        c2: case.c2,
        c3: case.c3,
    }
}

/// iIDA-PBC (plain IDA-PBC when c1 = c2 = c3 = 0, where u = 0 and ζ̇ is ignored by the law).
pub struct GeneratedLaw {
    law: controller::f64::IIdaPbc,
}

impl GeneratedLaw {
    pub fn new(p: &plant::PlantParams, case: &Case, config: Config<f64>) -> Result<Self> {
        let params = params_for(p, case);
        let law = controller::f64::IIdaPbc::new(&params, config)
            .map_err(anyhow::Error::msg)
            .with_context(|| format!("case {} ({})", case.number, case.label))?;
        Ok(GeneratedLaw { law })
    }
}

fn control_error(e: StepError) -> ControlError {
    match e {
        StepError::OutOfDomain { .. } => ControlError::OutOfDomain(e.to_string()),
        StepError::NonFiniteInput { .. } | StepError::NonFiniteOutput { .. } => {
            ControlError::NonFinite(e.to_string())
        }
        StepError::BadTimeStep { .. } => ControlError::Other(e.to_string()),
    }
}

fn state(s: plant::State) -> State<f64> {
    State::new(s[0], s[1], s[2], s[3])
}

impl ContinuousController for GeneratedLaw {
    fn eval(
        &mut self,
        _t: f64,
        meas: plant::State,
        zeta: f64,
    ) -> Result<ControlOutput, ControlError> {
        let o = self.law.eval(&state(meas), zeta).map_err(control_error)?;
        Ok(ControlOutput {
            v: o.v,
            zeta_dot: o.zeta_dot,
            u1: o.u1,
        })
    }
}

impl DiscreteController for GeneratedLaw {
    fn reset(&mut self, zeta0: f64) {
        self.law.reset(zeta0);
    }

    fn step(&mut self, _t: f64, meas: plant::State, dt: f64) -> Result<SampleOutput, ControlError> {
        let s = self.law.step(&state(meas), dt).map_err(control_error)?;
        Ok(SampleOutput {
            v: s.v,
            zeta: s.zeta,
            u1: s.u1,
        })
    }
}
