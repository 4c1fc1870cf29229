//! `potential_minimum`: `q*` is the strict minimum of `V_d` on the domain.

use std::time::Instant;

use crate::bnb::{self, Boxn, Proof, Step};
use crate::error::VerifyError;
use crate::interval::Interval;

use super::common::*;
use super::*;

/// What `potential_minimum` established about the neighbourhood of `q*`.
pub(crate) struct Ball {
    /// The box `B` around `q*` on which `∇²V_d > 0`.
    pub(crate) b: Boxn,
    /// `V_d(q*)`, enclosed.
    pub(crate) vstar: Interval,
}

/// `potential_minimum`.
pub(crate) fn check_potential(
    ctx: &Ctx,
    qstar: &[f64],
) -> Result<(Check, Option<Ball>), VerifyError> {
    let timer = Timer(Instant::now());
    let f = ctx.q_function(V_D, "potential_minimum checks it")?;
    let t = ctx.tape(f)?;
    let k = output(&t, V_D, 1, 1)?;
    let id = f.outputs[k].nodes[0].index();
    let deps = t.output_deps(k);
    let statement = "q* is the strict minimum of V_d on the domain: ∇V_d(q*) = 0, ∇²V_d > 0 on a box B around q* (so V_d is strictly convex there) and V_d(q) > V_d(q*) on the rest of the domain".to_string();
    let names = q_names(ctx);
    let begun = Begun::new("potential_minimum", statement, timer);
    let mk = |status, margin, witness, message: String, boxes| {
        begun.end(status, margin, witness, message, boxes)
    };
    if !inside(&point_box(qstar), &ctx.qdom) {
        return Ok((
            mk(
                Status::Refuted,
                None,
                None,
                "refuted: q* is outside the domain".into(),
                0,
            ),
            None,
        ));
    }
    let mut s = Vec::new();
    t.eval::<2>(&point_box(qstar), &mut s);
    let at = s[id];
    let wit = |v: Interval, detail: &str| Witness {
        point: ctx.named(f, qstar),
        direction: None,
        function: None,
        node: None,
        value: iv(v),
        detail: detail.into(),
    };
    if !at.ok {
        return Ok((
            mk(
                Status::Unknown,
                None,
                None,
                "unknown: V_d could not be evaluated at q*".into(),
                1,
            ),
            None,
        ));
    }
    for g in at.j.g {
        if !g.contains_zero() {
            return Ok((
                mk(
                    Status::Refuted,
                    None,
                    Some(wit(g, "a component of ∇V_d(q*)")),
                    format!(
                        "refuted: ∇V_d(q*) has a component in [{:.3e}, {:.3e}]",
                        g.lo, g.hi
                    ),
                    1,
                ),
                None,
            ));
        }
    }
    let h = at.j.h;
    let hdet = h[0][0].mul(h[1][1]).sub(h[0][1].sq());
    if h[0][0].hi <= 0.0 || hdet.hi <= 0.0 {
        return Ok((
            mk(
                Status::Refuted,
                None,
                Some(wit(hdet, "det ∇²V_d(q*)")),
                "refuted: ∇²V_d(q*) is not positive definite".into(),
                1,
            ),
            None,
        ));
    }
    let budget = Budget::new(ctx.opts.max_boxes.saturating_sub(1));
    let grad_exact = at.j.g.iter().all(|g| g.is_zero());
    let mut boxes = 1;
    // The largest box around q* on which the Hessian is certified positive definite.
    let widths: Vec<f64> = ctx.qdom.iter().map(|x| x.width()).collect();
    let mut ball = None;
    for shift in [4, 6, 8, 10, 12, 14, 16] {
        let rho = f64::from(1u32 << shift).recip();
        let b: Boxn = ctx
            .qdom
            .iter()
            .zip(qstar)
            .zip(&widths)
            .map(|((d, &q), &w)| Interval::new((q - rho * w).max(d.lo), (q + rho * w).min(d.hi)))
            .collect();
        let (p, n) = bnb::prove::<()>(b.clone(), ctx.limits(budget.take(4096)), |x| {
            let mut s = Vec::new();
            t.eval::<2>(x, &mut s);
            let v = s[id];
            if !v.ok || !v.smooth {
                return Step::Split(deps);
            }
            let h = v.j.h;
            let d = h[0][0].mul(h[1][1]).sub(h[0][1].sq());
            if h[0][0].lo > 0.0 && d.lo > 0.0 {
                Step::Done(lambda_min_lo(h[0][0].add(h[1][1]).hi, d.lo))
            } else {
                Step::Split(deps)
            }
        });
        boxes += n;
        budget.spend(n);
        if let Proof::Proved(l) = p {
            ball = Some((b, rho, l));
            break;
        }
    }
    let Some((bball, rho, curv)) = ball else {
        return Ok((
            mk(
                Status::Unknown,
                None,
                None,
                "unknown: ∇²V_d > 0 could not be proved on any box around q*".into(),
                boxes,
            ),
            None,
        ));
    };
    let vstar = at.j.v;
    let (proof, n) = bnb::prove(
        ctx.qdom.clone(),
        ctx.limits(budget.take(ctx.opts.max_boxes)),
        |b| {
            if inside(b, &bball) {
                return Step::Done(f64::INFINITY);
            }
            let (sx, sc, c) = eval_xc(&t, b);
            let v = Q::of(&sx[id], &sc[id]);
            let e = v.enclose(b, &c);
            if e.lo > vstar.hi {
                return Step::Done(Interval::point(e.lo).sub(Interval::point(vstar.hi)).lo);
            }
            let cb = point_box(&c);
            if v.ok_c && v.c.v.hi < vstar.lo && !inside(&cb, &bball) {
                return Step::Refuted(Witness {
                    point: ctx.named(f, &c),
                    direction: None,
                    function: None,
                    node: None,
                    value: iv(v.c.v),
                    detail: "V_d here, below V_d(q*)".into(),
                });
            }
            Step::Split(deps)
        },
    );
    boxes += n;
    let ball_desc = format!(
        "B = q* ± {rho} × the domain's widths, on which λ_min(∇²V_d) ≥ {curv:.3e}; ∇V_d(q*) {}",
        if grad_exact {
            "= 0 exactly"
        } else {
            "∋ 0 (enclosed)"
        }
    );
    Ok(match proof {
        // With ∇V_d(q*) only enclosed around 0, V_d's minimum is in B but not proved at q*.
        Proof::Proved(m) if !grad_exact => (
            mk(
                Status::Unknown,
                Some(m),
                None,
                format!("unknown: V_d − V_d(q*) ≥ {m:.6e} outside B and V_d is strictly convex on B, but ∇V_d(q*) is not proved 0, so the minimum in B may be beside q*; {ball_desc}"),
                boxes,
            ),
            None,
        ),
        Proof::Proved(m) => (
            mk(
                Status::Proved,
                Some(m),
                None,
                format!("proved: V_d − V_d(q*) ≥ {m:.6e} outside B; {ball_desc}"),
                boxes,
            ),
            Some(Ball { b: bball, vstar }),
        ),
        Proof::Refuted(w) => (
            mk(
                Status::Refuted,
                Some(w.value[1] - vstar.lo),
                None,
                format!(
                    "refuted: V_d ∈ [{:.6e}, {:.6e}] < V_d(q*) at {}",
                    w.value[0],
                    w.value[1],
                    show(&w.point)
                ),
                boxes,
            ),
            None,
        )
            .map_witness(w),
        Proof::Unknown(why, b) => (
            mk(
                Status::Unknown,
                None,
                None,
                unknown_message(&why, &b, &names),
                boxes,
            ),
            None,
        ),
    })
}

pub(crate) trait MapWitness {
    fn map_witness(self, w: Witness) -> Self;
}
impl MapWitness for (Check, Option<Ball>) {
    fn map_witness(mut self, w: Witness) -> Self {
        self.0.witness = Some(w);
        self
    }
}
