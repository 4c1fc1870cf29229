//! `dissipation`: `R_d ⪰ 0` on the domain (docs/math/certificate.md §2).

use std::time::Instant;

use crate::bnb::{self, Proof, Step};
use crate::error::VerifyError;
use crate::interval::Interval;
use crate::tape::Slot;

use super::common::*;
use super::*;

/// What `dissipation` established.
#[derive(Clone, Copy, PartialEq, Debug)]
pub(crate) enum Dissipation {
    /// `R_d > 0`: `Ḣ_d < 0` unless `p = 0`.
    Definite,
    /// `R_d = K_v G Gᵀ ⪰ 0`, rank one: `Ḣ_d = 0` along `Gᵀ y = 0`.
    RankOne,
    /// Not proved.
    No,
}

/// `dissipation`.
pub(crate) fn check_dissipation(ctx: &Ctx) -> Result<(Check, Dissipation), VerifyError> {
    let timer = Timer(Instant::now());
    let statement = "R_d(q) = K_v G Gᵀ + sym(D M⁻¹ M_d) ⪰ 0 at every q of the domain, so that Ḣ_d = −yᵀ R_d y ≤ 0 (y = M_d⁻¹ p) along the closed loop (16) of plain IDA-PBC".to_string();
    let names = q_names(ctx);
    let mk = |status, margin, witness, message: String, boxes| Check {
        name: "dissipation".into(),
        statement: statement.clone(),
        status,
        margin,
        witness,
        message,
        boxes,
        seconds: timer.secs(),
    };
    let Some(f) = ctx.model.function(R_D) else {
        return Ok((
            mk(Status::Unknown, None, None, format!("unknown: the model file has no function `{R_D}` (written by the design engine since it exports the dissipation of (16)): regenerate it"), 0),
            Dissipation::No,
        ));
    };
    let f = ctx.q_function(&f.name, "dissipation")?;
    let t = ctx.tape(f)?;
    let kg = output(&t, "damping_gain", 1, 1)?;
    let kgv = output(&t, "G", 2, 1)?;
    let kf = output(&t, "friction", 2, 2)?;
    let kp = output(&t, "G_perp_D", 1, 2)?;
    let deps = t.output_deps(kg) | t.output_deps(kgv) | t.output_deps(kf);
    // Is the friction exactly 0 on the whole domain, is it matched (G⊥ D = 0)? Decided on
    // boxes, since a single enclosure of the whole domain may not be defined.
    let val = |k: usize, i: usize, s: &[Slot<0>]| s[t.f.outputs[k].nodes[i].index()].j.v;
    let zero_everywhere = |k: usize, n: usize| -> (bool, u64) {
        let (p, boxes) = bnb::prove::<()>(
            ctx.qdom.clone(),
            ctx.limits(ctx.opts.max_boxes.min(4096)),
            |b| {
                let mut s = Vec::new();
                t.eval::<0>(b, &mut s);
                let ok = t.f.outputs[k].nodes.iter().all(|id| s[id.index()].ok);
                if ok && (0..n).all(|i| val(k, i, &s).is_zero()) {
                    Step::Done(0.0)
                } else if ok {
                    Step::Refuted(())
                } else {
                    Step::Split(t.culprit_mask(&s).unwrap_or(u32::MAX))
                }
            },
        );
        (matches!(p, Proof::Proved(_)), boxes)
    };
    let (frictionless, b1) = zero_everywhere(kf, 4);
    let (matched, b2) = zero_everywhere(kp, 2);
    let mut s0 = Vec::new();
    t.eval::<0>(&point_box(&bnb::center(&ctx.qdom)), &mut s0);
    let gain = val(kg, 0, &s0);
    // K_v is a parameter: one value, wherever it is read.
    if frictionless && t.output_deps(kg) == 0 {
        return Ok(if gain.lo >= 0.0 {
            (
                mk(Status::Proved, Some(0.0), None, format!("proved: the friction is 0, so R_d = K_v G Gᵀ ⪰ 0 with K_v ∈ [{:.6e}, {:.6e}]: Ḣ_d = −K_v (Gᵀ y)² ≤ 0 (rank one: no decrease along Gᵀ y = 0)", gain.lo, gain.hi), b1 + b2),
                Dissipation::RankOne,
            )
        } else {
            (
                mk(Status::Refuted, None, None, "refuted: K_v < 0".into(), 1),
                Dissipation::No,
            )
        });
    }
    let friction_note = if matched {
        "the friction is matched (G⊥ D = 0: along G), so the law could cancel it with G⁺ D M⁻¹ p; the law is the design's and is not changed".to_string()
    } else {
        "the plant's friction is not matched (G⊥ D ≠ 0): it acts in the coordinate the actuator cannot reach, where damping injection adds nothing (a known obstacle of IDA-PBC, docs/math/certificate.md); `--damping none` certifies the frictionless plant".to_string()
    };
    let (proof, boxes) = bnb::prove(ctx.qdom.clone(), ctx.limits(ctx.opts.max_boxes), |b| {
        let (sx, sc, c) = eval_xc(&t, b);
        let e = |k, i| entry(&t, k, i, &sx, &sc);
        let (g, g1, g2) = (e(kg, 0), e(kgv, 0), e(kgv, 1));
        let f01 = e(kf, 1).add(&e(kf, 2)).scale(0.5);
        let r00 = g.mul(&g1.sq()).add(&e(kf, 0));
        let r01 = g.mul(&g1.mul(&g2)).add(&f01);
        let r11 = g.mul(&g2.sq()).add(&e(kf, 3));
        let tr = r00.add(&r11);
        let det = r00.mul(&r11).sub(&r01.sq());
        let (te, de) = (tr.enclose(b, &c), det.enclose(b, &c));
        if te.lo > 0.0 && de.lo > 0.0 {
            return Step::Done(lambda_min_lo(te.hi, de.lo));
        }
        if r00.ok_c && r01.ok_c && r11.ok_c {
            // Candidate directions: the f64 eigenvector of the smaller eigenvalue, and G⊥ᵀ.
            let (a, bb, d) = (r00.c.v.mid(), r01.c.v.mid(), r11.c.v.mid());
            let (gm1, gm2) = (g1.c.v.mid(), g2.c.v.mid());
            let lmin = 0.5 * (a + d) - (0.25 * (a - d) * (a - d) + bb * bb).sqrt();
            let eig = if bb.abs() > 0.0 {
                [bb, lmin - a]
            } else if a <= d {
                [1.0, 0.0]
            } else {
                [0.0, 1.0]
            };
            for y in [eig, [-gm2, gm1]] {
                let n = (y[0] * y[0] + y[1] * y[1]).sqrt();
                if !(n > 0.0 && n.is_finite()) {
                    continue;
                }
                let y = [y[0] / n, y[1] / n];
                let (y0, y1) = (Interval::point(y[0]), Interval::point(y[1]));
                let quad = y0
                    .sq()
                    .mul(r00.c.v)
                    .add(y0.mul(y1).mul(r01.c.v).twice())
                    .add(y1.sq().mul(r11.c.v));
                if quad.hi < 0.0 {
                    let mut sp = Vec::new();
                    t.eval::<0>(&point_box(&c), &mut sp);
                    let gpd: Vec<String> = (0..2)
                        .map(|i| {
                            let v = val(kp, i, &sp);
                            format!("{:.3e}", v.mid())
                        })
                        .collect();
                    return Step::Refuted(Witness {
                        point: ctx.named(f, &c),
                        direction: Some(y.to_vec()),
                        function: None,
                        node: None,
                        value: iv(quad),
                        detail: format!("yᵀ R_d y for |y| = 1 (< 0: Ḣ_d > 0 for p = M_d y); Gᵀ y = {:.3e}, G⊥ D = ({})", gm1 * y[0] + gm2 * y[1], gpd.join(", ")),
                    });
                }
            }
        }
        Step::Split(deps)
    });
    Ok(match proof {
        Proof::Proved(m) => (
            mk(Status::Proved, Some(m), None, format!("proved: λ_min(R_d) ≥ {m:.6e} > 0 on the whole domain: Ḣ_d < 0 unless p = 0; {friction_note}"), boxes + b1 + b2),
            Dissipation::Definite,
        ),
        Proof::Refuted(w) => (
            mk(
                Status::Refuted,
                Some(w.value[1]),
                None,
                format!("refuted: yᵀ R_d y ∈ [{:.6e}, {:.6e}] at {} with y = ({:.6}, {:.6}); {}", w.value[0], w.value[1], show(&w.point), w.direction.as_ref().map_or(0.0, |d| d[0]), w.direction.as_ref().map_or(0.0, |d| d[1]), friction_note),
                boxes + b1 + b2,
            )
            .with_witness(w),
            Dissipation::No,
        ),
        Proof::Unknown(why, b) => (mk(Status::Unknown, None, None, format!("{}; {friction_note}", unknown_message(&why, &b, &names)), boxes + b1 + b2), Dissipation::No),
    })
}
