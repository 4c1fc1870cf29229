//! The law of a model file: the API of a compiled law ([`controller::Law`]), with the model's
//! names and sizes known at load time instead of compile time.
//!
//! `controller::Law` itself cannot be implemented: its `STATE`, `GUARD` and `PARAMS` are
//! associated constants, and `default_params` and `build` take no model, so the trait
//! describes a model known when the workspace is compiled. [`DynLaw`] is its object-safe
//! sibling, implemented by [`RuntimeLaw`] and, through [`Compiled`], by every compiled law,
//! so that a caller written against it runs either.

use controller::{Diagnostics, Law, Raw};

use crate::load::{Params, Runtime};
use crate::regs::Image;

/// The law of a loaded model at one parameter set: `iida_step`, `iida_diag` and `dv_dzeta`
/// on tapes, the parameter-only part computed once, in [`RuntimeLaw::build`].
#[derive(Clone, Debug)]
pub struct RuntimeLaw {
    params: Params,
    image: Image,
}

impl RuntimeLaw {
    /// The law at `params`, which it does not validate (as `Law::build`; the controllers
    /// validate): the hoisted values are computed here.
    pub fn build(params: &Params) -> Self {
        RuntimeLaw {
            image: params.rt.image(&params.values),
            params: params.clone(),
        }
    }

    /// The parameters it was built from.
    pub fn params(&self) -> &Params {
        &self.params
    }

    /// The model it runs.
    pub fn runtime(&self) -> &Runtime {
        &self.params.rt
    }

    /// The state inputs, in order (`Law::STATE`).
    pub fn state(&self) -> &[&'static str] {
        self.params.rt.state()
    }

    /// The certified interval of each state input (`Law::GUARD`).
    pub fn guard(&self) -> &[[f64; 2]] {
        self.params.rt.guard()
    }

    /// The parameter names (`Law::PARAMS`).
    pub fn param_names(&self) -> &[&'static str] {
        self.params.rt.param_names()
    }

    /// v, ζ̇, u1 and H_d at a state (in [`RuntimeLaw::state`] order, as long) and ζ
    /// (`Law::step`).
    #[inline]
    pub fn step(&self, s: &[f64], zeta: f64) -> Raw<f64> {
        let mut o = [0.0; 4];
        self.params.rt.0.step.call(&self.image, s, zeta, &mut o);
        let [v, zeta_dot, u1, h_d] = o;
        Raw {
            v,
            zeta_dot,
            u1,
            h_d,
        }
    }

    /// The swing-up at a state (`Law::swingup`): `[v, E]`, `None` for a model without one.
    pub fn swingup(&self, s: &[f64]) -> Option<[f64; 2]> {
        let tape = self.params.rt.0.swingup.as_ref()?;
        let mut o = [0.0; 2];
        tape.call(&self.image, s, 0.0, &mut o);
        Some(o)
    }

    /// u_es, u_di, u_c, H_d and ε at a state and ζ (`Law::diag`).
    pub fn diag(&self, s: &[f64], zeta: f64) -> Diagnostics<f64> {
        let mut o = [0.0; 5];
        self.params.rt.0.diag.call(&self.image, s, zeta, &mut o);
        let [u_es, u_di, u_c, h_d, eps] = o;
        Diagnostics {
            u_es,
            u_di,
            u_c,
            h_d,
            eps,
        }
    }

    /// ∂v/∂ζ, parameter-only (`Law::dv_dzeta`).
    pub fn dv_dzeta(&self) -> f64 {
        self.image.values()[self.params.rt.0.dv_dzeta.index()]
    }
}

/// What a controller needs of a law, object-safe: a compiled law ([`Compiled`]) and a
/// [`RuntimeLaw`] alike. States are slices of [`DynLaw::state`]'s length.
pub trait DynLaw: Send + Sync {
    /// The state inputs, in order.
    fn state(&self) -> &[&'static str];
    /// The certified interval of each state input.
    fn guard(&self) -> &[[f64; 2]];
    /// v, ζ̇, u1 and H_d.
    fn step(&self, s: &[f64], zeta: f64) -> Raw<f64>;
    /// u_es, u_di, u_c, H_d and ε.
    fn diag(&self, s: &[f64], zeta: f64) -> Diagnostics<f64>;
    /// ∂v/∂ζ.
    fn dv_dzeta(&self) -> f64;
}

impl DynLaw for RuntimeLaw {
    fn state(&self) -> &[&'static str] {
        RuntimeLaw::state(self)
    }
    fn guard(&self) -> &[[f64; 2]] {
        RuntimeLaw::guard(self)
    }
    #[inline]
    fn step(&self, s: &[f64], zeta: f64) -> Raw<f64> {
        RuntimeLaw::step(self, s, zeta)
    }
    fn diag(&self, s: &[f64], zeta: f64) -> Diagnostics<f64> {
        RuntimeLaw::diag(self, s, zeta)
    }
    fn dv_dzeta(&self) -> f64 {
        RuntimeLaw::dv_dzeta(self)
    }
}

/// A compiled law seen as a [`DynLaw`].
#[derive(Clone, Debug)]
pub struct Compiled<M>(pub M);

/// The state array of `M` holding `s` (entries past either length are left 0).
#[inline]
fn array<M: Law<T = f64>>(s: &[f64]) -> M::State {
    let mut a = M::State::default();
    for (d, &x) in a.as_mut().iter_mut().zip(s) {
        *d = x;
    }
    a
}

impl<M: Law<T = f64> + Send + Sync> DynLaw for Compiled<M> {
    fn state(&self) -> &[&'static str] {
        M::STATE
    }
    fn guard(&self) -> &[[f64; 2]] {
        M::GUARD
    }
    #[inline]
    fn step(&self, s: &[f64], zeta: f64) -> Raw<f64> {
        self.0.step(&array::<M>(s), zeta)
    }
    fn diag(&self, s: &[f64], zeta: f64) -> Diagnostics<f64> {
        self.0.diag(&array::<M>(s), zeta)
    }
    fn dv_dzeta(&self) -> f64 {
        self.0.dv_dzeta()
    }
}

/// The controllers' view (`controller::IIdaPbc::with_kernel`): a loaded law runs inside the
/// same saturation, anti-windup, dead-zone and guard code as a compiled one. The state is the
/// 2-DOF state of the experiment layer (`plant::State`); a caller builds a controller only for
/// a model whose state has four inputs ([`RuntimeLaw::state`]), which it checks once, when it
/// loads the file.
impl controller::Kernel for RuntimeLaw {
    type T = f64;
    type State = [f64; 4];
    fn state_names(&self) -> &[&'static str] {
        RuntimeLaw::state(self)
    }
    fn guard(&self) -> &[[f64; 2]] {
        RuntimeLaw::guard(self)
    }
    #[inline]
    fn raw(&self, s: &[f64; 4], zeta: f64) -> Raw<f64> {
        RuntimeLaw::step(self, s, zeta)
    }
    fn raw_diag(&self, s: &[f64; 4], zeta: f64) -> Diagnostics<f64> {
        RuntimeLaw::diag(self, s, zeta)
    }
    fn raw_dv_dzeta(&self) -> f64 {
        RuntimeLaw::dv_dzeta(self)
    }
    fn raw_swingup(&self, s: &[f64; 4]) -> Option<controller::SwingUp<f64>> {
        RuntimeLaw::swingup(self, s).map(|[v, e]| controller::SwingUp { v, e })
    }
}
