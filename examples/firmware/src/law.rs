//! The one place that touches the generated API of `uips_f32.rs`: it makes the standalone
//! file's `Model` a [`controller::Law`], so that [`controller::IIdaPbc`] (saturation,
//! conditional-integration anti-windup, domain guard, non-finite checks) runs on it unchanged.
//!
//! Only plumbing: every number comes from the generated methods `iida_step`, `iida_diag` and
//! `dv_dzeta`. It mirrors `controller/src/law.rs`, which does the same for the models that
//! `controller` expands at compile time.

use controller::{Diagnostics, Law, ParamError, Raw};

use crate::uips_f32::{Model, Params};

impl Law for Model {
    type T = f32;
    type Params = Params;

    fn validate(p: &Params) -> Result<(), ParamError> {
        p.validate().map_err(|e| ParamError {
            name: e.name,
            value: f64::from(e.value),
            requirement: e.requirement,
        })
    }

    fn without_integral(p: &Params) -> Params {
        Params {
            c1: 0.0,
            c2: 0.0,
            c3: 0.0,
            ..*p
        }
    }

    fn build(p: &Params) -> Self {
        Model::new(p)
    }

    #[inline]
    fn step(&self, s: [f32; 4], zeta: f32) -> Raw<f32> {
        let o = self.iida_step(s[0], s[1], s[2], s[3], zeta);
        Raw {
            v: o.v,
            zeta_dot: o.zeta_dot,
            u1: o.u1,
            h_d: o.H_d,
        }
    }

    #[inline]
    fn diag(&self, s: [f32; 4], zeta: f32) -> Diagnostics<f32> {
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
    fn dv_dzeta(&self) -> f32 {
        Model::dv_dzeta(self)
    }
}
