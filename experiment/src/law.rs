//! The generated controller, seen by the closed loop: any system's f64 law behind one type.

use controller::{params_by_name, Config, IIdaPbc, Kernel, Law, StepError};
use plant::State;

use crate::sim::{
    ContinuousController, ControlError, ControlOutput, DiscreteController, SampleOutput,
};

/// What the closed loop calls, for any generated model whose state is a 2-DOF state.
trait DynLaw: Send + Sync {
    fn eval(&self, s: &State, zeta: f64) -> Result<controller::Output<f64>, StepError>;
    fn step(&mut self, s: &State, dt: f64) -> Result<controller::Step<f64>, StepError>;
    fn reset(&mut self, zeta0: f64);
    fn swingup(&self, s: &State) -> Result<Option<controller::SwingUp<f64>>, StepError>;
}

impl<L> DynLaw for IIdaPbc<L>
where
    L: Kernel<T = f64, State = [f64; 4]> + Send + Sync,
{
    fn eval(&self, s: &State, zeta: f64) -> Result<controller::Output<f64>, StepError> {
        IIdaPbc::eval(self, s, zeta)
    }
    fn step(&mut self, s: &State, dt: f64) -> Result<controller::Step<f64>, StepError> {
        IIdaPbc::step(self, s, dt)
    }
    fn reset(&mut self, zeta0: f64) {
        IIdaPbc::reset(self, zeta0)
    }
    fn swingup(&self, s: &State) -> Result<Option<controller::SwingUp<f64>>, StepError> {
        IIdaPbc::swingup(self, s)
    }
}

/// The iIDA-PBC of a system (plain IDA-PBC when its integral gains are 0, where u = 0 and the
/// law ignores ζ̇), built from parameters by name.
pub struct GeneratedLaw {
    law: Box<dyn DynLaw>,
}

impl GeneratedLaw {
    /// The controller of any law with a 2-DOF state: a compiled one or a model file's.
    pub(crate) fn new<L>(law: IIdaPbc<L>) -> Self
    where
        L: Kernel<T = f64, State = [f64; 4]> + Send + Sync + 'static,
    {
        GeneratedLaw { law: Box::new(law) }
    }
}

/// The registry's constructor for the model `L`: a value per parameter in the model file's
/// order ([`crate::params::ControllerParams::values`]), which is `L::PARAMS`'s (the same
/// file generated both), validated by the generated `Params::validate`.
pub(crate) fn build_law<L>(
    values: &[f64],
    config: Config<f64>,
) -> Result<GeneratedLaw, controller::ParamError>
where
    L: Law<T = f64, State = [f64; 4]> + Send + Sync + 'static,
{
    debug_assert_eq!(values.len(), L::PARAMS.len(), "one value per parameter");
    // `L::PARAMS` are the names of the model `values` is in the order of: each is found.
    let p = params_by_name::<L>(L::PARAMS.iter().copied().zip(values.iter().copied()))
        .unwrap_or_else(|name| panic!("{name} is a name of L::PARAMS, so of the model"));
    Ok(GeneratedLaw {
        law: Box::new(IIdaPbc::<L>::new(&p, config)?),
    })
}

impl GeneratedLaw {
    /// The model's swing-up at a measured state (docs/math/swingup.md): `(v, E_u)`, `None`
    /// for a model without one; compiled for a shipped system, on the model file's tapes
    /// otherwise, as the law is.
    pub fn swingup(&self, meas: &State) -> Result<Option<(f64, f64)>, ControlError> {
        Ok(self
            .law
            .swingup(meas)
            .map_err(control_error)?
            .map(|o| (o.v, o.e)))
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

impl ContinuousController for GeneratedLaw {
    fn eval(&mut self, _t: f64, meas: State, zeta: f64) -> Result<ControlOutput, ControlError> {
        let o = self.law.eval(&meas, zeta).map_err(control_error)?;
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

    fn step(&mut self, _t: f64, meas: State, dt: f64) -> Result<SampleOutput, ControlError> {
        let s = self.law.step(&meas, dt).map_err(control_error)?;
        Ok(SampleOutput {
            v: s.v,
            zeta: s.zeta,
            u1: s.u1,
        })
    }
}
