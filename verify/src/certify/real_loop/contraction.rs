//! The contraction argument (docs/math/certificate.md §8, step 4 (a) and the inner set of
//! (b)): `−(J_y + J_yᵀ) − 2μI ≻ 0` (C4) over every box of a cover of a ball `{V ≤ r}`, and the
//! margin `|ẏ(0)|` that (C5) needs of `μ`.

use std::cell::Cell;

use crate::bnb::{self, Limits, Proof, Step};
use crate::interval::{next_up, Interval};

use super::boxes::{abandon, cube, enclose, sum_sq, volume};
use super::level::Search;
use super::linalg::interval_cholesky;
use super::quadratic_v::Coords;
use super::sys::{Eval, Work};
use super::DIM;

/// |ẏ(0)| = |M F(x*)|, certified: the margin the inner argument needs to make {V ≤ r}
/// invariant by itself (docs §8, (C5)); `e` is the loop at `x*`.
pub(super) fn ydot_at_rest(cs: &Coords, e: &Eval) -> f64 {
    let mm = &cs.m;
    let f0: [Interval; DIM] = core::array::from_fn(|j| e.f[j].v);
    let n2 = (0..DIM).fold(Interval::ZERO, |a, i| {
        let yi = (0..DIM).fold(Interval::ZERO, |b, j| {
            b.add(Interval::point(mm[i][j]).mul(f0[j]))
        });
        a.add(yi.sq())
    });
    next_up(n2.sqrt().hi)
}

impl Search<'_, '_> {
    /// The inner set: contraction in |y| on every box of a cover of {|y|² ≤ r} (branch and
    /// bound: a box of the cube [−√r, √r]⁵ outside the ball is discarded, one where the
    /// conditions are undecided is split). Returns |v|'s bound and the boxes.
    ///
    /// With `μ > 0` and `r = c` it is argument (a) on the whole ball, with `μ = 0` the inner
    /// set of (b): either way it proves that the loop contracts in `|·|_P` on `{V ≤ r}`.
    pub(super) fn contraction(
        &self,
        r: f64,
        mu: f64,
        max_boxes: u64,
        w: &mut Work,
    ) -> (Result<f64, String>, u64) {
        let mut vmax: f64 = 0.0;
        let limits = Limits {
            max_boxes,
            deadline: self.deadline,
        };
        // −(J_y + J_yᵀ) − 2μI ≻ 0 on every box: 2μ enclosed upwards.
        let two_mu = Interval::point(mu).twice().hi;
        let vol = Cell::new(0.0);
        let cube_volume = (2.0 * r.sqrt()).powi(DIM as i32);
        let (proof, boxes) = bnb::prove_until::<String>(
            cube(r).to_vec(),
            limits,
            |b| {
                if sum_sq(b).lo > r {
                    vol.set(vol.get() + volume(b));
                    return Step::Done(f64::INFINITY);
                }
                let yb: [Interval; DIM] = core::array::from_fn(|i| b[i]);
                let yc: [f64; DIM] = core::array::from_fn(|i| b[i].mid());
                let (ex, ec) = self.sys.centered(self.cs, &yb, &yc, w, true);
                if !(ex.ok && ex.smooth && ec.ok) {
                    return Step::Split((1 << DIM) - 1);
                }
                let vm = enclose(&ex.v, &ec.v, &yb, &yc, true).mag();
                if !(vm < self.supply) {
                    return Step::Split((1 << DIM) - 1);
                }
                let yd = self.cs.ydot(&ex.f);
                let mut m = [[Interval::ZERO; DIM]; DIM];
                for i in 0..DIM {
                    for j in 0..DIM {
                        m[i][j] = yd[i].g[j].add(yd[j].g[i]).neg();
                    }
                    m[i][i] = m[i][i].sub(Interval::point(two_mu));
                }
                match interval_cholesky(&m) {
                    Ok(least) => {
                        vmax = vmax.max(vm);
                        vol.set(vol.get() + volume(b));
                        Step::Done(least)
                    }
                    Err(_) if self.opts.smart_split => {
                        // Bisect the coordinate whose width widens J_y's entries most:
                        // Σᵢⱼ |∂ⱼₖẏᵢ(Y)| hₖ.
                        let mut best = (0.0, None);
                        for k in 0..DIM {
                            let h = 0.5 * yb[k].width();
                            let t: f64 = (0..DIM)
                                .map(|i| (0..DIM).map(|j| yd[i].h[j][k].mag()).sum::<f64>())
                                .sum::<f64>()
                                * h;
                            if t.is_finite() && t > best.0 && h > 0.0 {
                                best = (t, Some(k));
                            }
                        }
                        Step::Split(best.1.map_or((1 << DIM) - 1, |k| 1 << k))
                    }
                    Err(_) => Step::Split((1 << DIM) - 1),
                }
            },
            |n| abandon(n, vol.get() / cube_volume, self.opts),
        );
        let res = match proof {
            Proof::Proved(_) => Ok(vmax),
            Proof::Refuted(w) => Err(w),
            Proof::Unknown(why, _) => Err(format!(
                "−(J_y + J_yᵀ) ≻ 0 and |v| < supply not proved on {{V ≤ {r:.3e}}}: {why}"
            )),
        };
        (res, boxes)
    }
}
