//! The shell `{r ≤ V ≤ c}` of argument (b) (docs/math/certificate.md §8, step 4): branch and
//! bound of `V̇ < 0` and `|v| < supply` over the cube of `y`, `V̇` bounded by the smaller of its
//! Taylor form and the quadratic split (C6), undecided boxes bisected where it pays most.

use std::cell::Cell;

use crate::bnb::{self, Limits, Proof, Step};
use crate::interval::Interval;
use crate::jet::taylor;

use super::boxes::{abandon, cube, enclose, sum_sq, vdot, volume};
use super::level::Search;
use super::quadratic_v::Coords;
use super::sys::{Sys, Work};
use super::{LoopWitness, DIM, J5};

/// The quadratic part of `V̇` at `x*`, `q(y) = Σᵢ sᵢ yᵢ²` (`sᵢ` the diagonal of
/// `∂ẏ/∂y + ∂ẏ/∂yᵀ` at `y = 0`, f64 numbers taken exactly), and `s_max = maxᵢ sᵢ`.
pub(super) struct Quad {
    s: [f64; DIM],
    s_max: f64,
}

impl Quad {
    /// The `sᵢ` of (C6), from the loop's jets at `y = 0`: the part of `V̇` that is known
    /// exactly, so that the Taylor forms over a box need only bound the rest (§8, step 4 (b)).
    pub(super) fn at_rest(sys: &Sys, cs: &Coords, w: &mut Work) -> Quad {
        // The quadratic part of V̇ at x*: the diagonal of ∂ẏ/∂y + ∂ẏ/∂yᵀ at y = 0.
        let z = [0.0; DIM];
        let (_, e0) = sys.centered(cs, &z.map(Interval::point), &z, w, false);
        let yd = cs.ydot(&e0.f);
        let s: [f64; DIM] = core::array::from_fn(|i| 2.0 * yd[i].g[i].mid());
        let s_max = if s.iter().all(|v| v.is_finite()) {
            s.iter().copied().fold(f64::NEG_INFINITY, f64::max)
        } else {
            0.0
        };
        Quad {
            s: s.map(|v| if v.is_finite() { v } else { 0.0 }),
            s_max,
        }
    }

    /// `q` as a jet over `yb` (value, gradient `2 sᵢ yᵢ`, Hessian `2 diag(s)`), exact up to
    /// outward rounding: the value is `Σ sᵢ yᵢ²` with `yᵢ²` the exact range of a square.
    fn jet(&self, yb: &[Interval; DIM]) -> J5 {
        let mut a = J5::constant(Interval::ZERO);
        for i in 0..DIM {
            a = a.add(&J5::var(yb[i], i).sq().scale(Interval::point(self.s[i])));
        }
        a
    }
}

/// An upper bound of `V̇` on the part of the box `yb` where `|y|² ≥ r` (docs §8, the
/// quadratic split): `V̇ = q + N` with `q` the quadratic part at `x*` ([`Quad`]) and `N = V̇ − q`
/// the rest. `q` is bounded exactly (by `Σ sᵢ min yᵢ²`, and, when every `sᵢ < 0`, by
/// `s_max |y|² ≤ s_max max(r, min |y|²)`), `N` by the Taylor forms of its jets (those of `V̇`
/// less `q`'s), whose errors shrink with the nonlinearity and not with the distance to `x*`.
/// Also bounded by the plain Taylor form of `V̇`; the smaller bound is returned.
#[allow(clippy::too_many_arguments)]
fn split_vdot(
    vdx: &J5,
    vdc: &J5,
    yb: &[Interval; DIM],
    yc: &[f64; DIM],
    smooth: bool,
    quad: &Quad,
    vq: Interval,
    r: f64,
) -> f64 {
    let plain = enclose(vdx, vdc, yb, yc, smooth).hi;
    if !smooth {
        return plain;
    }
    let qx = quad.jet(yb);
    let qc = quad.jet(&yc.map(Interval::point));
    let n = taylor(&vdx.sub(&qx), &vdc.sub(&qc), yb, yc);
    let mut qhi = qx.v.hi;
    if quad.s_max < 0.0 {
        let least = Interval::point(vq.lo.max(r));
        qhi = qhi.min(Interval::point(quad.s_max).mul(least).hi);
    }
    plain.min(n.add(Interval::point(qhi)).hi)
}

/// The coordinate whose width contributes most to the second-order Taylor form of `f` over
/// `yb` around `yc` (`|∂ᵢf(c)| hᵢ + ½ Σⱼ |∂ᵢⱼf(Y)| hᵢ hⱼ`, `hᵢ` the half-widths).
fn widest_term(fx: &J5, fc: &J5, yb: &[Interval; DIM], yc: &[f64; DIM]) -> Option<usize> {
    let h: [f64; DIM] = core::array::from_fn(|i| (yb[i].hi - yc[i]).max(yc[i] - yb[i].lo));
    let mut best = None;
    let mut best_t = 0.0;
    for i in 0..DIM {
        let mut t = fc.g[i].mag() * h[i];
        for j in 0..DIM {
            t += 0.5 * fx.h[i][j].mag() * h[i] * h[j];
        }
        if t.is_finite() && t > best_t && h[i] > 0.0 {
            best_t = t;
            best = Some(i);
        }
    }
    best
}

impl Search<'_, '_> {
    /// Argument (b)'s shell at the level `c` with the inner level `r` already proved (its
    /// bound of `|v|` is `inner_v`): `V̇ ≤ −m < 0` and `|v| < supply` on every box that meets
    /// `{r ≤ V ≤ c}`, so that every solution in `{V < c}` reaches `{V ≤ r}`; a box centre where a
    /// condition fails is a witness. Returns the proof, the boxes and `|v|`'s bound.
    pub(super) fn shell(
        &self,
        c: f64,
        r: f64,
        inner_v: f64,
        w: &mut Work,
    ) -> (Proof<LoopWitness>, u64, f64) {
        let mut vmax = inner_v;
        let limits = Limits {
            max_boxes: self.opts.max_boxes,
            deadline: self.deadline,
        };
        let vol = Cell::new(0.0);
        let cube_volume = (2.0 * c.sqrt()).powi(DIM as i32);
        let (proof, boxes) = bnb::prove_until::<LoopWitness>(
            cube(c).to_vec(),
            limits,
            |b| {
                let yb: [Interval; DIM] = core::array::from_fn(|i| b[i]);
                let vq = sum_sq(b);
                if vq.hi < r || vq.lo > c {
                    vol.set(vol.get() + volume(b));
                    return Step::Done(f64::INFINITY);
                }
                let yc: [f64; DIM] = core::array::from_fn(|i| b[i].mid());
                let (ex, ec) = self
                    .sys
                    .centered(self.cs, &yb, &yc, w, self.opts.node_taylor);
                let ycp = yc.map(Interval::point);
                let vdc = if ec.ok {
                    Some(vdot(&ycp, &self.cs.ydot(&ec.f)))
                } else {
                    None
                };
                if ex.ok {
                    let smooth = ex.smooth && ec.ok;
                    let vdx = vdot(&yb, &self.cs.ydot(&ex.f));
                    let vdc = vdc.unwrap_or_else(J5::entire);
                    let vd = if self.opts.quadratic_split {
                        split_vdot(&vdx, &vdc, &yb, &yc, smooth, self.quad, vq, r)
                    } else {
                        enclose(&vdx, &vdc, &yb, &yc, smooth).hi
                    };
                    let vv = enclose(&ex.v, &ec.v, &yb, &yc, smooth);
                    if vd < 0.0 && vv.mag() < self.supply {
                        vmax = vmax.max(vv.mag());
                        vol.set(vol.get() + volume(b));
                        return Step::Done(-vd);
                    }
                    if self.opts.smart_split && smooth {
                        // Bisect the coordinate whose width contributes most to the Taylor form
                        // of the condition that failed.
                        let (fx, fc) = if vd < 0.0 {
                            (&ex.v, &ec.v)
                        } else {
                            (&vdx, &vdc)
                        };
                        if let Some(i) = widest_term(fx, fc, &yb, &yc) {
                            return Step::Split(1 << i);
                        }
                    }
                }
                // The centre's evaluation is the point's (the same tapes at a point box).
                let vc = sum_sq(&ycp);
                if let (Some(vdc), true) = (vdc, vc.lo >= r && vc.hi <= c) {
                    let x = self.cs.x_of(&yc);
                    if vdc.v.lo >= 0.0 {
                        return Step::Refuted(LoopWitness {
                            x,
                            v_level: vc.mid(),
                            detail: format!("V̇ ∈ [{:.6e}, {:.6e}] ≥ 0", vdc.v.lo, vdc.v.hi),
                        });
                    }
                    if ec.v.v.mig() >= self.supply {
                        return Step::Refuted(LoopWitness {
                            x,
                            v_level: vc.mid(),
                            detail: format!(
                                "|v| ∈ [{:.6e}, {:.6e}] ≥ supply {}",
                                ec.v.v.mig(),
                                ec.v.v.mag(),
                                self.supply
                            ),
                        });
                    }
                }
                Step::Split((1 << DIM) - 1)
            },
            |n| abandon(n, vol.get() / cube_volume, self.opts),
        );
        (proof, boxes, vmax)
    }
}
