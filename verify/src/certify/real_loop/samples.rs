//! "Samples first" (docs/math/certificate.md §8, step 4): random points of `{V ≤ c}`, half
//! of them on `{V = c}`, evaluated with point intervals before any branch and bound: a cheap
//! refutation of a level that is too large, and measurements for the level's message.

use idapbc_rng::SplitMix64;

use crate::interval::Interval;

use super::boxes::{sum_sq, vdot};
use super::level::Search;
use super::linalg::jacobi_eigenvectors;
use super::quadratic_v::Coords;
use super::sys::{Eval, Work};
use super::{uniform_in_ball, LoopWitness, DIM};

/// At the point `y` (f64 midpoints: a measurement, not a proof): `V̇/V` and the largest
/// eigenvalue of the symmetric part of `∂ẏ/∂y`. `None` where the law is not defined.
fn point_rates(e: &Eval, cs: &Coords, y: &[f64; DIM]) -> Option<(f64, f64)> {
    let yb = y.map(Interval::point);
    if !e.ok {
        return None;
    }
    let yd = cs.ydot(&e.f);
    let vv: f64 = y.iter().map(|v| v * v).sum();
    let rate = vdot(&yb, &yd).v.mid() / vv;
    let sym: [[f64; DIM]; DIM] = core::array::from_fn(|i| {
        core::array::from_fn(|j| 0.5 * (yd[i].g[j].mid() + yd[j].g[i].mid()))
    });
    let u = jacobi_eigenvectors(sym);
    let lam = (0..DIM)
        .map(|k| {
            (0..DIM)
                .map(|i| (0..DIM).map(|j| u[i][k] * sym[i][j] * u[j][k]).sum::<f64>())
                .sum::<f64>()
        })
        .fold(f64::NEG_INFINITY, f64::max);
    Some((rate, lam))
}

/// What the samples of a level measured (f64 midpoints, a diagnosis, never a claim).
pub(super) struct Sampled {
    /// The largest eigenvalue of `sym ∂ẏ/∂y` sampled in the ball: argument (a) is tried only
    /// below `−μ`.
    pub(super) lam_ball: f64,
    /// The `sampled: …` part of the level's messages.
    pub(super) text: String,
}

impl Search<'_, '_> {
    /// A point of {V ≤ c} where a condition surely fails: |v| ≥ supply anywhere, V̇ ≥ 0 in
    /// {c/2 ≤ V ≤ c} (inside every shell tried, and where the whole-ball argument implies
    /// V̇ < 0).
    fn check_point(&self, c: f64, y: &[f64; DIM], e: &Eval) -> Option<LoopWitness> {
        let (cs, supply) = (self.cs, self.supply);
        let yb = y.map(Interval::point);
        let vv = sum_sq(&yb);
        if vv.hi > c || !e.ok {
            return None;
        }
        let vd = vdot(&yb, &cs.ydot(&e.f)).v;
        let x = cs.x_of(y);
        if vd.lo >= 0.0 && vv.lo >= 0.5 * c {
            return Some(LoopWitness {
                x,
                v_level: vv.mid(),
                detail: format!("V̇ ∈ [{:.6e}, {:.6e}] ≥ 0", vd.lo, vd.hi),
            });
        }
        if e.v.v.mig() >= supply {
            return Some(LoopWitness {
                x,
                v_level: vv.mid(),
                detail: format!(
                    "|v| ∈ [{:.6e}, {:.6e}] ≥ supply {supply}",
                    e.v.v.mig(),
                    e.v.v.mag()
                ),
            });
        }
        None
    }

    /// Samples of the ball, half of them on {V = c}: a cheap refutation. Also measured
    /// there (f64 midpoints, a diagnosis, never a claim): the largest V̇/V on {V = c} and
    /// in the shell, and the largest eigenvalue of sym(∂ẏ/∂y) on {V = c}. `Err` with the
    /// first sample that is a witness: it lies in every region the level could be proved with.
    pub(super) fn sample(
        &self,
        c: f64,
        rng: &mut SplitMix64,
        w: &mut Work,
    ) -> Result<Sampled, LoopWitness> {
        let (sys, cs, opts) = (self.sys, self.cs, self.opts);
        let mut rate_top = f64::NEG_INFINITY;
        let mut rate_shell = f64::NEG_INFINITY;
        let mut lam_top = f64::NEG_INFINITY;
        let mut lam_ball = f64::NEG_INFINITY;
        for k in 0..opts.samples {
            let mut u = uniform_in_ball(rng, DIM);
            if k % 2 == 0 {
                let n = u.iter().map(|v| v * v).sum::<f64>().sqrt();
                for v in &mut u {
                    *v /= n * (1.0 + 1e-12);
                }
            }
            let y: [f64; DIM] = core::array::from_fn(|i| u[i] * c.sqrt());
            // One evaluation at the point (jets seeded in y) serves both.
            let e = sys.point(cs, &y, w);
            if let Some((rate, lam)) = point_rates(&e, cs, &y) {
                if k % 2 == 0 {
                    rate_top = rate_top.max(rate);
                    lam_top = lam_top.max(lam);
                }
                rate_shell = rate_shell.max(rate);
                lam_ball = lam_ball.max(lam);
            }
            if let Some(wit) = self.check_point(c, &y, &e) {
                return Err(wit);
            }
        }
        let text = format!(
        "sampled: max V̇/V {rate_top:.3e} on {{V = c}}, {rate_shell:.3e} in the shell; max λ(sym ∂ẏ/∂y) {lam_top:.3e} on {{V = c}}, {lam_ball:.3e} in the ball"
    );
        Ok(Sampled { lam_ball, text })
    }
}
