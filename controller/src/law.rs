//! [`Law`]: what the controllers need of a generated model, and [`impl_law!`](crate::impl_law),
//! which implements it for any model with the standard interface of `idapbc_codegen` (the
//! only place that touches the generated API).

use core::fmt::Debug;

use crate::error::ParamError;
use crate::real::Real;

/// One evaluation of the fused per-step function `iida_step`: v, ζ̇ (25), u1 (37), H_d (17).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Raw<T> {
    pub v: T,
    pub zeta_dot: T,
    pub u1: T,
    pub h_d: T,
}

/// Diagnostics for logging, from `iida_diag`: u_es (13), u_di (5), u (24), H_d (17), ε (26).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Diagnostics<T> {
    pub u_es: T,
    pub u_di: T,
    pub u_c: T,
    pub h_d: T,
    pub eps: T,
}

/// One evaluation of the swing-up (docs/math/swingup.md): the voltage (S4) and the unactuated
/// coordinate's energy E_u (S1).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SwingUp<T> {
    pub v: T,
    pub e: T,
}

/// A generated model the controllers can run on. The state's size, names and guard are the
/// model's: `State` is `[T; STATE.len()]`, in the order of [`Law::STATE`].
pub trait Law: Sized {
    type T: Real;
    type Params: Clone + Debug;
    type State: Copy + Debug + PartialEq + Default + AsRef<[Self::T]> + AsMut<[Self::T]>;
    /// The state inputs, in order: the configuration coordinates, then their rates.
    const STATE: &'static [&'static str];
    /// The closed interval of each state input inside which the law is certified (the
    /// design's domain of a guarded input; ±∞ for the others).
    const GUARD: &'static [[Self::T; 2]];
    /// The parameter names, in the JSON's order.
    const PARAMS: &'static [&'static str];
    /// Checks every parameter against the constraint the design script declares for it
    /// (generated `Params::validate`).
    fn validate(p: &Self::Params) -> Result<(), ParamError>;
    /// The same parameters with the integral gains (c1, c2, c3) zero: plain IDA-PBC.
    fn without_integral(p: &Self::Params) -> Self::Params;
    /// The JSON's defaults.
    fn default_params() -> Self::Params;
    /// The parameter of that name, if the model has one.
    fn param(p: &Self::Params, name: &str) -> Option<Self::T>;
    /// Sets the parameter of that name; false if the model has none.
    fn set_param(p: &mut Self::Params, name: &str, value: Self::T) -> bool;
    fn build(p: &Self::Params) -> Self;
    fn step(&self, s: &Self::State, zeta: Self::T) -> Raw<Self::T>;
    fn diag(&self, s: &Self::State, zeta: Self::T) -> Diagnostics<Self::T>;
    /// ∂v/∂ζ, parameter-only (hoisted): its sign tells anti-windup which way ζ pushes v.
    fn dv_dzeta(&self) -> Self::T;
    /// The swing-up at a state (`swingup`), `None` for a model without one.
    fn swingup(&self, s: &Self::State) -> Option<SwingUp<Self::T>>;
}

/// What the controllers run: a law at one parameter set, whose state's names and guard are
/// read from the value. Every compiled [`Law`] is one (its names are its constants); so is a
/// law loaded from a model file at run time (`idapbc-runtime`), whose names are known only
/// once it is loaded. The methods are prefixed `raw` so that they never shadow [`Law`]'s.
pub trait Kernel {
    type T: Real;
    type State: Copy + Debug + AsRef<[Self::T]>;
    /// The state inputs, in order ([`Law::STATE`]).
    fn state_names(&self) -> &[&'static str];
    /// The certified interval of each state input ([`Law::GUARD`]).
    fn guard(&self) -> &[[Self::T; 2]];
    /// `iida_step` ([`Law::step`]).
    fn raw(&self, s: &Self::State, zeta: Self::T) -> Raw<Self::T>;
    /// `iida_diag` ([`Law::diag`]).
    fn raw_diag(&self, s: &Self::State, zeta: Self::T) -> Diagnostics<Self::T>;
    /// ∂v/∂ζ ([`Law::dv_dzeta`]).
    fn raw_dv_dzeta(&self) -> Self::T;
    /// The swing-up ([`Law::swingup`]), `None` for a model without one.
    fn raw_swingup(&self, s: &Self::State) -> Option<SwingUp<Self::T>>;
}

impl<M: Law> Kernel for M {
    type T = <M as Law>::T;
    type State = <M as Law>::State;
    #[inline]
    fn state_names(&self) -> &[&'static str] {
        M::STATE
    }
    #[inline]
    fn guard(&self) -> &[[Self::T; 2]] {
        M::GUARD
    }
    #[inline]
    fn raw(&self, s: &Self::State, zeta: Self::T) -> Raw<Self::T> {
        Law::step(self, s, zeta)
    }
    #[inline]
    fn raw_diag(&self, s: &Self::State, zeta: Self::T) -> Diagnostics<Self::T> {
        Law::diag(self, s, zeta)
    }
    #[inline]
    fn raw_dv_dzeta(&self) -> Self::T {
        Law::dv_dzeta(self)
    }
    #[inline]
    fn raw_swingup(&self, s: &Self::State) -> Option<SwingUp<Self::T>> {
        Law::swingup(self, s)
    }
}

/// Implements [`Law`] for the generated `Model` of the module it is invoked in, through the
/// standard interface the code generator emits (`Scalar`, `STATE`, `STATE_LEN`, `GUARD`,
/// `Params::{NAMES, validate, without_integral, get, set}`, `Model::{law_step, law_diag,
/// law_swingup, dv_dzeta}`). Invoke it right after `idapbc_derive::model!`, or beside an `include!` or
/// `mod` of a standalone file from `idapbc codegen`:
///
/// ```ignore
/// mod uips_f32;            // idapbc codegen --float f32
/// mod law { use super::uips_f32::*; controller::impl_law!(); }
/// ```
#[macro_export]
macro_rules! impl_law {
    () => {
        impl $crate::Law for Model {
            type T = Scalar;
            type Params = Params;
            type State = [Scalar; STATE_LEN];
            const STATE: &'static [&'static str] = &STATE;
            const GUARD: &'static [[Scalar; 2]] = &GUARD;
            const PARAMS: &'static [&'static str] = &Params::NAMES;

            fn validate(p: &Params) -> ::core::result::Result<(), $crate::ParamError> {
                p.validate().map_err(|e| $crate::ParamError {
                    name: e.name,
                    value: $crate::Real::to_f64(e.value),
                    requirement: e.requirement,
                })
            }

            fn without_integral(p: &Params) -> Params {
                p.without_integral()
            }

            fn default_params() -> Params {
                Params::DEFAULT
            }

            fn param(p: &Params, name: &str) -> ::core::option::Option<Scalar> {
                p.get(name)
            }

            fn set_param(p: &mut Params, name: &str, value: Scalar) -> bool {
                p.set(name, value).is_ok()
            }

            fn build(p: &Params) -> Self {
                Model::new(p)
            }

            #[inline]
            fn step(&self, s: &[Scalar; STATE_LEN], zeta: Scalar) -> $crate::Raw<Scalar> {
                let o = self.law_step(s, zeta);
                $crate::Raw {
                    v: o.v,
                    zeta_dot: o.zeta_dot,
                    u1: o.u1,
                    h_d: o.H_d,
                }
            }

            #[inline]
            fn diag(&self, s: &[Scalar; STATE_LEN], zeta: Scalar) -> $crate::Diagnostics<Scalar> {
                let o = self.law_diag(s, zeta);
                $crate::Diagnostics {
                    u_es: o.u_es,
                    u_di: o.u_di,
                    u_c: o.u_c,
                    h_d: o.H_d,
                    eps: o.eps,
                }
            }

            #[inline]
            fn dv_dzeta(&self) -> Scalar {
                Model::dv_dzeta(self)
            }

            #[inline]
            fn swingup(
                &self,
                s: &[Scalar; STATE_LEN],
            ) -> ::core::option::Option<$crate::SwingUp<Scalar>> {
                self.law_swingup(s).map(|[v, e]| $crate::SwingUp { v, e })
            }
        }
    };
}

/// The model's defaults with `values` set by name (no field-by-field glue); the error is the
/// first name the model does not have.
pub fn params_by_name<'a, M: Law>(
    values: impl IntoIterator<Item = (&'a str, M::T)>,
) -> Result<M::Params, &'a str> {
    let mut p = M::default_params();
    for (name, v) in values {
        if !M::set_param(&mut p, name, v) {
            return Err(name);
        }
    }
    Ok(p)
}
