//! The one place that touches the generated API: [`Law`] adapts the f64 and
//! f32 models of [`crate::model`] to the controllers, which are written once.

use crate::error::ParamError;
use crate::real::Real;

/// One evaluation of the fused per-step function `iida_step` (10), (17), (25), (37).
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

/// A generated model the controllers can run on.
pub trait Law: Sized {
    type T: Real;
    type Params: Clone;
    /// Checks every parameter against the constraint the design script declares for it
    /// (generated `Params::validate`): k, P > 0; K_v, K̂_v ≥ 0; c1, c2, c3 ≥ 0; masses,
    /// lengths, g, r, R, kt > 0; frictions and J ≥ 0; everything finite.
    fn validate(p: &Self::Params) -> Result<(), ParamError>;
    /// The same parameters with c1 = c2 = c3 = 0: plain IDA-PBC (spec section 4).
    fn without_integral(p: &Self::Params) -> Self::Params;
    fn build(p: &Self::Params) -> Self;
    fn step(&self, s: [Self::T; 4], zeta: Self::T) -> Raw<Self::T>;
    fn diag(&self, s: [Self::T; 4], zeta: Self::T) -> Diagnostics<Self::T>;
    /// ∂v/∂ζ, parameter-only (hoisted): its sign tells anti-windup which way ζ pushes v.
    fn dv_dzeta(&self) -> Self::T;
}

macro_rules! impl_law {
    ($t:ty, $m:path) => {
        impl Law for $m {
            type T = $t;
            type Params = <$m as ModelParams>::P;

            fn validate(p: &Self::Params) -> Result<(), ParamError> {
                p.validate().map_err(|e| ParamError {
                    name: e.name,
                    value: e.value as f64,
                    requirement: e.requirement,
                })
            }

            fn without_integral(p: &Self::Params) -> Self::Params {
                let mut q = p.clone();
                q.c1 = 0.0;
                q.c2 = 0.0;
                q.c3 = 0.0;
                q
            }

            fn build(p: &Self::Params) -> Self {
                <$m>::new(p)
            }

            #[inline]
            fn step(&self, s: [$t; 4], zeta: $t) -> Raw<$t> {
                let o = self.iida_step(s[0], s[1], s[2], s[3], zeta);
                Raw {
                    v: o.v,
                    zeta_dot: o.zeta_dot,
                    u1: o.u1,
                    h_d: o.H_d,
                }
            }

            #[inline]
            fn diag(&self, s: [$t; 4], zeta: $t) -> Diagnostics<$t> {
                let o = self.iida_diag(s[0], s[1], s[2], s[3], zeta);
                Diagnostics {
                    u_es: o.u_es,
                    u_di: o.u_di,
                    u_c: o.u_c,
                    h_d: o.H_d,
                    eps: o.eps,
                }
            }

            #[inline]
            fn dv_dzeta(&self) -> $t {
                <$m>::dv_dzeta(self)
            }
        }
    };
}

/// Ties each generated `Model` to its `Params`.
pub trait ModelParams {
    type P: Clone;
}
impl ModelParams for crate::model::f64::Model {
    type P = crate::model::f64::Params;
}
impl ModelParams for crate::model::f32::Model {
    type P = crate::model::f32::Params;
}

impl_law!(f64, crate::model::f64::Model);
impl_law!(f32, crate::model::f32::Model);
