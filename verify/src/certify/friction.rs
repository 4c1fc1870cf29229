//! The friction case (docs/math/certificate.md §5): when the plant's friction makes
//! `R_d = K G Gᵀ + F` indefinite (`F = sym(D M⁻¹ M_d)`), can any damping gain `K` restore
//! `R_d ⪰ 0`?
//!
//! For a symmetric 2×2 `F` and `g⊥ = (−G₂, G₁)`, `det(K G Gᵀ + F) = det F + K n` with
//! `n = g⊥ᵀ F g⊥`, and `g⊥ᵀ R_d g⊥ = n` whatever `K`. So at a point `q`:
//!
//! * `n < 0`: no `K` helps (structural);
//! * `n > 0`: `R_d ⪰ 0` exactly when `K ≥ −det F / n`;
//! * `n = 0` (matched friction, `G⊥ D = 0`, makes it identically 0): only when `det F ≥ 0`,
//!   which for `n = 0` means `F`'s cross term in the basis `(G, g⊥)` vanishes.
//!
//! Over the domain the smallest gain is `K_min = max(0, sup −det F / n)`, bounded here by
//! branch and bound: its upper end is certified, its lower end is attained.

use std::time::Instant;

use serde::Serialize;

use crate::bnb::{self, Proof, Step};
use crate::interval::Interval;

use super::common::*;
use super::dissipation::{Gain, Parts};
use super::*;

/// Which case holds.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum FrictionKind {
    /// `D = 0` on the domain.
    Frictionless,
    /// No damping gain restores `R_d ⪰ 0`: the point is named.
    Structural,
    /// Every gain at or above `k_v_min` does.
    Gain,
    /// Not decided within the limits.
    Unknown,
}

/// The friction case of a certificate.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct FrictionCase {
    pub case: FrictionKind,
    /// `G⊥ D = 0` on the domain.
    pub matched: bool,
    /// Where no gain helps (structural).
    pub point: Option<Named>,
    /// The smallest damping gain that restores `R_d ⪰ 0`: `[attained, certified upper]`.
    pub k_v_min: Option<[f64; 2]>,
    /// The file's damping gain.
    pub k_v: f64,
    pub message: String,
    pub boxes: u64,
    pub seconds: f64,
}

/// `F`'s `n = g⊥ᵀ F g⊥` and `det F` over `b`.
fn n_det(parts: &Parts, b: &[Interval]) -> (Q, Q) {
    let rd = parts.rd(b, Gain::Plain(0.0));
    let [f00, f01, f11] = rd.f;
    let [g1, g2] = rd.g;
    let n = f00
        .mul(&g2.sq())
        .sub(&f01.mul(&g1.mul(&g2)).scale(2.0))
        .add(&f11.mul(&g1.sq()));
    let det = f00.mul(&f11).sub(&f01.sq());
    (n, det)
}

/// The friction case at the file's parameters, `kv` the damping gain it runs with.
pub(crate) fn friction_case(ctx: &Ctx, kv: f64) -> Option<FrictionCase> {
    let timer = Timer(Instant::now());
    let parts = Parts::new(ctx).ok()?;
    let deps = parts.deps();
    let budget = Budget::new(ctx.opts.max_boxes);
    let (frictionless, matched, b0) = parts.friction_kind(ctx, &budget);
    let mk = |case, point, k_v_min, message: String, boxes| FrictionCase {
        case,
        matched,
        point,
        k_v_min,
        k_v: kv,
        message,
        boxes,
        seconds: timer.secs(),
    };
    if frictionless {
        return Some(mk(
            FrictionKind::Frictionless,
            None,
            None,
            "the plant has no friction (D = 0 on the domain)".into(),
            b0,
        ));
    }
    let at = |c: &[f64]| {
        let pb = point_box(c);
        let (n, det) = n_det(&parts, &pb);
        (n.c.v, det.c.v, n.ok_c && det.ok_c)
    };
    if matched {
        // n ≡ 0: structural wherever det F < 0 (F's cross term between G and g⊥).
        let (p, boxes) = bnb::prove(
            ctx.qdom.clone(),
            ctx.limits(budget.take(ctx.opts.max_boxes)),
            |b| {
                let c = bnb::center(b);
                let (_, det) = n_det(&parts, b);
                if det.enclose(b, &c).lo >= 0.0 {
                    return Step::Done(0.0);
                }
                let (_, d, ok) = at(&c);
                if ok && d.hi < 0.0 {
                    return Step::Refuted(c);
                }
                Step::Split(deps)
            },
        );
        let boxes = boxes + b0;
        return Some(match p {
            Proof::Refuted(c) => mk(
                FrictionKind::Structural,
                Some(ctx.named_q(&c)),
                None,
                format!("structural: the friction is matched (G⊥ D = 0), so g⊥ᵀ R_d g⊥ = 0 for every K_v, and det F < 0 at {} (F's cross term between G and g⊥): no damping gain gives R_d ⪰ 0; the law could cancel the friction with G⁺ D M⁻¹ p instead", show(&ctx.named_q(&c))),
                boxes,
            ),
            Proof::Proved(_) => mk(FrictionKind::Gain, None, Some([0.0, 0.0]), "the matched friction is positive semidefinite: every K_v ≥ 0 gives R_d ⪰ 0".into(), boxes),
            Proof::Unknown(why, _) => mk(FrictionKind::Unknown, None, None, format!("unknown: {why}"), boxes),
        });
    }
    // n > 0 on the domain, or a point where it is certainly < 0.
    let (p, b1) = bnb::prove(
        ctx.qdom.clone(),
        ctx.limits(budget.take(ctx.opts.max_boxes)),
        |b| {
            let c = bnb::center(b);
            let (n, _) = n_det(&parts, b);
            let e = n.enclose(b, &c);
            if e.lo > 0.0 {
                return Step::Done(e.lo);
            }
            let (nc, _, ok) = at(&c);
            if ok && nc.hi < 0.0 {
                return Step::Refuted(c);
            }
            Step::Split(deps)
        },
    );
    let boxes = b0 + b1;
    match p {
        Proof::Refuted(c) => {
            let (nc, _, _) = at(&c);
            return Some(mk(
                FrictionKind::Structural,
                Some(ctx.named_q(&c)),
                None,
                format!("structural: g⊥ᵀ F g⊥ ∈ [{:.6e}, {:.6e}] < 0 at {} (F = sym(D M⁻¹ M_d), g⊥ ⟂ G): the damping gain cannot reach the direction g⊥, so no K_v gives R_d ⪰ 0 there", nc.lo, nc.hi, show(&ctx.named_q(&c))),
                boxes,
            ));
        }
        Proof::Unknown(why, _) => {
            return Some(mk(
                FrictionKind::Unknown,
                None,
                None,
                format!("unknown: g⊥ᵀ F g⊥ > 0 not decided ({why})"),
                boxes,
            ))
        }
        Proof::Proved(_) => {}
    }
    // K_min = max(0, sup ρ), ρ = −det F / n: minimise −ρ.
    let m = bnb::minimize(
        vec![ctx.qdom.clone()],
        ctx.limits(budget.take(ctx.opts.max_boxes)),
        |lo, up| up - lo <= 1e-6 * up.abs().max(1e-300),
        |b| {
            let c = bnb::center(b);
            let (n, det) = n_det(&parts, b);
            let rho = det.scale(-1.0).div(&n);
            let lower = if rho.ok_x {
                -rho.enclose(b, &c).hi
            } else {
                f64::NEG_INFINITY
            };
            let pb = point_box(&c);
            let (n, det) = n_det(&parts, &pb);
            let rc = det.scale(-1.0).div(&n);
            let upper = if rc.ok_c { -rc.c.v.lo } else { f64::INFINITY };
            (lower, upper, c, deps)
        },
    );
    let boxes = boxes + m.boxes;
    if !m.lower.is_finite() {
        return Some(mk(
            FrictionKind::Unknown,
            None,
            None,
            "unknown: −det F / g⊥ᵀ F g⊥ not bounded on the domain".into(),
            boxes,
        ));
    }
    let k = [(-m.upper).max(0.0), (-m.lower).max(0.0)];
    let restored = kv >= k[1];
    Some(mk(
        FrictionKind::Gain,
        None,
        Some(k),
        format!(
            "a gain restores it: g⊥ᵀ F g⊥ > 0 on the domain, so R_d ⪰ 0 exactly when K_v ≥ sup −det F / g⊥ᵀ F g⊥ ∈ [{:.6e}, {:.6e}] (attained at {}; the upper end certified{}); the file's K_v = {kv} is {}",
            k[0],
            k[1],
            show(&ctx.named_q(&m.at)),
            if m.converged { "" } else { ", the gap at the box limit" },
            if restored { "enough" } else if kv < k[0] { "below it" } else { "within the bracket" }
        ),
        boxes,
    ))
}
