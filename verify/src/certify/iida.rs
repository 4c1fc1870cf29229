//! Proposition 2 for the integral law (docs/math/certificate.md §7): `--law iida`.
//!
//! Along the closed loop (16) with the integral term (24)–(25), `L = H_d + ½ c3 ε̃²` has
//! (docs/math/general.md §4, y = M_d⁻¹ p, s = Gᵀ y, Δ = K̂_v − K_v)
//!
//! `L̇ = −yᵀ (K_v G Gᵀ + F) y + c2 c3 Δ (GᵀG) s ε̃ − c1 c2 c3² g_d (GᵀG) ε̃²`,
//!
//! a quadratic form in `(y, ε̃)`. Its `ε̃ ε̃` entry is negative when c1, c2, c3, g_d > 0, so
//! by the Schur complement `L̇ ≤ 0` exactly when `(K_v − κ) G Gᵀ + F ⪰ 0` with
//! `κ = c2 Δ² GᵀG / (4 c1 g_d)` (c3 cancels). Without friction that is `4 K_v c1 g_d >
//! c2 Δ² GᵀG`, the spec's (55)–(56) with `λ = |Δ| GᵀG` and `λ₁ = K_v GᵀG`. The check itself is
//! `dissipation`'s with the gain `K_v − κ(q)`.

use std::time::Instant;

use crate::bnb;
use crate::error::VerifyError;

use super::common::*;
use super::dissipation::{check_dissipation, Dissipation, Gain, Parts};
use super::*;

/// The integral law's gains, read once.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Gains {
    pub(crate) kv: f64,
    pub(crate) kv_hat: f64,
    pub(crate) c: [f64; 3],
}

impl Gains {
    pub(crate) fn of(ctx: &Ctx) -> Result<Gains, VerifyError> {
        let need = |name: &str| {
            ctx.param(name).ok_or_else(|| VerifyError::Unsupported {
                reason: format!("the model has no parameter `{name}`, which the integral law's certificate needs"),
            })
        };
        let iface = ctx.model.interface.as_ref().expect("checked by certify");
        let c: Vec<f64> = iface
            .integral
            .iter()
            .map(|&i| ctx.params[i.index()])
            .collect();
        let [c1, c2, c3] = c[..] else {
            return Err(VerifyError::Unsupported {
                reason: format!(
                    "{} integral gains; iIDA-PBC has three (c1, c2, c3)",
                    c.len()
                ),
            });
        };
        if !(c1 > 0.0 && c2 > 0.0 && c3 > 0.0) {
            return Err(VerifyError::Unsupported {
                reason: format!(
                    "--law iida needs c1, c2, c3 > 0 (Proposition 2); the parameters here are c1 = {c1}, c2 = {c2}, c3 = {c3}: with a zero the law is plain IDA-PBC, which --law ida certifies"
                ),
            });
        }
        Ok(Gains {
            kv: need(interface::K_V)?,
            kv_hat: need(interface::K_V_HAT)?,
            c: [c1, c2, c3],
        })
    }

    fn delta(&self) -> f64 {
        self.kv_hat - self.kv
    }
}

/// `sup_q f(G, g_d)` over the domain: `[attained, certified upper]`, where, and the boxes.
fn sup(
    ctx: &Ctx,
    parts: &Parts,
    f: impl Fn(&[Q; 2], &Q) -> Q,
) -> Option<([f64; 2], Named, u64, bool)> {
    let m = bnb::minimize(
        vec![ctx.qdom.clone()],
        ctx.limits(ctx.opts.max_boxes),
        |lo, up| up - lo <= 1e-9 * up.abs().max(1e-300),
        |b| {
            let c = bnb::center(b);
            let (g, gd, deps) = parts.g_and_gd(b);
            let x = f(&g, &gd);
            let lower = if x.ok_x {
                -x.enclose(b, &c).hi
            } else {
                f64::NEG_INFINITY
            };
            let (g, gd, _) = parts.g_and_gd(&point_box(&c));
            let x = f(&g, &gd);
            let upper = if x.ok_c { -x.c.v.lo } else { f64::INFINITY };
            (lower, upper, c, deps)
        },
    );
    (m.lower.is_finite() && m.upper.is_finite()).then(|| {
        (
            [-m.upper, -m.lower],
            ctx.named_q(&m.at),
            m.boxes,
            m.converged,
        )
    })
}

/// `mismatch_bound`: Assumption 1 (b), `‖ξ̃‖ ≤ λ` with `ξ̃ = G (K_v − K̂_v) Gᵀ` (38), whose norm
/// is `|Δ| GᵀG`: λ is its supremum over the domain.
pub(crate) fn check_mismatch(ctx: &Ctx, g: &Gains) -> Result<(Check, Option<f64>), VerifyError> {
    let timer = Timer(Instant::now());
    let statement = "Assumption 1 (b), (39): ‖ξ̃(q)‖ = |K̂_v − K_v| GᵀG ≤ λ at every q of the domain, ξ̃ of (38) the damping gain's mismatch".to_string();
    let begun = Begun::new("mismatch_bound", statement, timer);
    let mk =
        |status, margin, message: String, boxes| begun.end(status, margin, None, message, boxes);
    let parts = Parts::new(ctx)?;
    let d = g.delta().abs();
    let Some(([lo, hi], at, boxes, conv)) = sup(ctx, &parts, |g, _| g[0].sq().add(&g[1].sq()))
    else {
        return Ok((
            mk(
                Status::Unknown,
                None,
                "unknown: GᵀG could not be bounded on the domain".into(),
                0,
            ),
            None,
        ));
    };
    let lambda = Interval::point(d).mul(Interval::point(hi)).hi;
    let msg = if d == 0.0 {
        format!("proved: λ = 0: K̂_v = K_v = {}, so ξ̃ = 0 and Proposition 2 (b) applies (any c1, c2 > 0); sup GᵀG ≤ {hi:.6e}", g.kv)
    } else {
        format!(
            "proved: λ = |K̂_v − K_v| sup GᵀG ≤ {lambda:.6e} (|K̂_v − K_v| = {d}; sup GᵀG ∈ [{lo:.6e}, {hi:.6e}], attained near {}{})",
            show(&at),
            if conv { "" } else { "; the gap at the box limit" }
        )
    };
    Ok((mk(Status::Proved, Some(lambda), msg, boxes), Some(lambda)))
}

/// `iida_condition`: Proposition 2's `L̇ ≤ 0`, with the smallest c1/c2 for which (56) holds.
pub(crate) fn check_condition(
    ctx: &Ctx,
    g: &Gains,
) -> Result<(Check, Dissipation, Option<[f64; 2]>), VerifyError> {
    let [c1, c2, _] = g.c;
    let statement = "Proposition 2: L̇ ≤ 0 along the integral closed loop, L = H_d + ½ c3 ε̃²; by the Schur complement of L̇'s quadratic form in (M_d⁻¹ p, ε̃), (K_v − κ) G Gᵀ + sym(D M⁻¹ M_d) ⪰ 0 with κ = c2 (K̂_v − K_v)² GᵀG / (4 c1 g_d) at every q of the domain (without friction, (56): 4 K_v c1 g_d > c2 (K̂_v − K_v)² GᵀG)".to_string();
    let (mut check, kind) = check_dissipation(
        ctx,
        "iida_condition",
        statement,
        Gain::Iida {
            kv: g.kv,
            c1,
            c2,
            delta: g.delta(),
        },
    )?;
    let parts = Parts::new(ctx)?;
    let d2 = g.delta() * g.delta();
    // (56): c1/c2 > sup Δ² GᵀG / (4 K_v g_d).
    let ratio = if d2 == 0.0 {
        Some([0.0, 0.0])
    } else {
        sup(ctx, &parts, |gv, gd| {
            gv[0].sq().add(&gv[1].sq()).scale(d2 / (4.0 * g.kv)).div(gd)
        })
        .map(|(r, _, b, _)| {
            check.boxes += b;
            r
        })
    };
    let file = c1 / c2;
    let tail = match ratio {
        Some([_, 0.0]) => "; K̂_v = K_v: (56) holds for every c1, c2 > 0".to_string(),
        Some([lo, hi]) => format!(
            "; (56) without friction needs c1/c2 > sup (K̂_v − K_v)² GᵀG / (4 K_v g_d) ∈ [{lo:.6e}, {hi:.6e}] (the upper end certified): the smallest c1/c2 that holds; the file's c1/c2 = {file:.6e}"
        ),
        None => "; the smallest c1/c2 of (56) could not be bounded (g_d not bounded away from 0)".to_string(),
    };
    check.message.push_str(&tail);
    Ok((check, kind, ratio))
}
