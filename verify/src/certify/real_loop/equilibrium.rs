//! Steps 1–2 of docs/math/certificate.md §8: the equilibrium `x*` (Remark 6) by Newton on
//! `F = 0`, `F(x*)` enclosed, and the linearisation `A = ∂F/∂x(x*)`.

use idapbc_codegen::ir::Model;

use super::linalg::solve;
use super::sys::{Eval, Sys, Work};
use super::{RealLoop, Status, Stop, DIM};

/// The equilibrium and what the rest of the construction needs of the loop there.
pub(super) struct Equilibrium {
    /// `x*`.
    pub(super) x: Vec<f64>,
    /// The loop at `x*` (`F(x*)` enclosed, its jets' gradients `A`).
    pub(super) e: Eval,
    /// `A = ∂F/∂x(x*)` (midpoints).
    pub(super) a: [[f64; DIM]; DIM],
    /// `max |F(x*)|`, enclosed upwards: how far `x*` is from the loop's own equilibrium.
    pub(super) fmax: f64,
}

/// `A` from the jets of an evaluation at a point (the midpoints of their gradients).
fn jac(e: &Eval) -> [[f64; DIM]; DIM] {
    core::array::from_fn(|i| core::array::from_fn(|j| e.f[i].g[j].mid()))
}

/// `x*`, `F(x*)` and `A` (into `out`): the point the quadratic `V` is centred at and the
/// linearisation its Lyapunov equation is of (§8, steps 1–2). No equilibrium inside the domain
/// is a result (`unknown`), not an error.
pub(super) fn equilibrium(
    model: &Model,
    params: &[f64],
    sys: &Sys,
    dom: &[[f64; 2]],
    w: &mut Work,
    out: &mut RealLoop,
) -> Result<Equilibrium, Stop> {
    let qs = crate::sampled::q_star(model, params);
    let mut x = vec![0.0; DIM];
    for (k, (_, v)) in qs.iter().enumerate().take(2) {
        x[k] = *v;
    }
    for _ in 0..50 {
        let e = sys.at_point(&x, w);
        if !e.ok {
            break;
        }
        let fx: Vec<f64> = e.f.iter().map(|j| j.v.mid()).collect();
        let a = jac(&e);
        let Some(dx) = solve(a.iter().map(|r| r.to_vec()).collect(), fx.clone()) else {
            break;
        };
        for (xi, di) in x.iter_mut().zip(&dx) {
            *xi -= di;
        }
        let small = dx
            .iter()
            .zip(&x)
            .all(|(d, xi)| d.abs() <= 1e-15 * (1.0 + xi.abs()));
        if small {
            break;
        }
    }
    out.x_star = x.clone();
    let e = sys.at_point(&x, w);
    if !e.ok || x.iter().zip(dom).any(|(v, d)| !(*v >= d[0] && *v <= d[1])) {
        return Err((
            Status::Unknown,
            "unknown: no equilibrium found inside the domain (the law is not defined at Newton's point, or it left the domain)".into(),
        ));
    }
    out.f_star = e.f.iter().map(|j| [j.v.lo, j.v.hi]).collect();
    let a = jac(&e);
    out.a = a.iter().map(|r| r.to_vec()).collect();
    let fmax = e.f.iter().fold(0.0f64, |m, j| m.max(j.v.mag()));
    Ok(Equilibrium { x, e, a, fmax })
}
