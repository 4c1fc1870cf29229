//! The region of attraction of plain IDA-PBC, and `critical_points`.

use std::time::Instant;

use crate::bnb::{self, Boxn, Proof, Step};
use crate::error::VerifyError;
use crate::interval::Interval;

use super::common::*;
use super::dissipation::Dissipation;
use super::potential::Ball;
use super::*;

/// The region of attraction and `critical_points`.
pub(crate) struct RoaResult {
    pub(crate) level: Option<f64>,
    pub(crate) rest: Option<RestBound>,
    pub(crate) roa: Option<Roa>,
    pub(crate) critical: Check,
}

pub(crate) fn region_of_attraction(
    ctx: &Ctx,
    qstar: &[f64],
    ball: Option<&Ball>,
    preconditions: Result<Dissipation, String>,
) -> Result<RoaResult, VerifyError> {
    let timer = Timer(Instant::now());
    let statement = "∇V_d ≠ 0 on the region of attraction's sublevel set {V_d < c} outside B: q* is the only critical point of V_d there".to_string();
    let names = q_names(ctx);
    let begun = Begun::new("critical_points", statement, timer);
    let mk =
        |status, margin, message: String, boxes| begun.end(status, margin, None, message, boxes);
    let none = |why: String| RoaResult {
        level: None,
        rest: None,
        roa: None,
        critical: mk(Status::Unknown, None, format!("not computed: {why}"), 0),
    };
    let (diss, ball) = match (preconditions, ball) {
        (Ok(d), Some(b)) => (d, b),
        (Err(why), _) => return Ok(none(why)),
        (Ok(_), None) => return Ok(none("potential_minimum is not proved".into())),
    };
    let f = ctx.q_function(V_D, "the region of attraction")?;
    let t = ctx.tape(f)?;
    let k = output(&t, V_D, 1, 1)?;
    let id = f.outputs[k].nodes[0].index();
    let deps = t.output_deps(k);
    let vstar = ball.vstar;
    // The level: a certified lower bound of min V_d over the boundary of the domain.
    let mut faces = Vec::new();
    for i in 0..ctx.qdom.len() {
        for end in [ctx.qdom[i].lo, ctx.qdom[i].hi] {
            let mut b = ctx.qdom.clone();
            b[i] = Interval::point(end);
            faces.push(b);
        }
    }
    let enclose = |b: &[Interval]| -> Option<(Interval, Interval, Vec<f64>)> {
        let (sx, sc, c) = eval_xc(&t, b);
        let v = Q::of(&sx[id], &sc[id]);
        (v.ok_x && v.ok_c).then(|| (v.enclose(b, &c), v.c.v, c))
    };
    let min = bnb::minimize(
        faces,
        ctx.limits(ctx.opts.max_boxes),
        |lo, up| up - lo <= 1e-6 * (up - vstar.hi).abs().max(1e-300),
        |b| match enclose(b) {
            Some((e, at_c, c)) => (e.lo, at_c.hi, c, deps),
            None => (f64::NEG_INFINITY, f64::INFINITY, bnb::center(b), deps),
        },
    );
    let mut boxes = min.boxes;
    let c = min.lower;
    if c.partial_cmp(&vstar.hi) != Some(std::cmp::Ordering::Greater) {
        return Ok(RoaResult {
            critical: mk(Status::Unknown, None, format!("not computed: V_d on the domain's boundary is not certified above V_d(q*) (certified ≥ {c:.6e}, V_d(q*) ≤ {:.6e})", vstar.hi), boxes),
            ..none(String::new())
        });
    }
    // critical_points over {V_d < c} outside the ball.
    let (proof, n) = bnb::prove::<()>(
        ctx.qdom.clone(),
        ctx.limits(ctx.opts.max_boxes.saturating_sub(min.boxes)),
        |b| {
            if inside(b, &ball.b) {
                return Step::Done(f64::INFINITY);
            }
            let (sx, sc, cc) = eval_xc(&t, b);
            let v = Q::of(&sx[id], &sc[id]);
            if v.enclose(b, &cc).lo >= c {
                return Step::Done(f64::INFINITY);
            }
            if v.ok_x && v.ok_c {
                let mut best: f64 = 0.0;
                for i in 0..2 {
                    let mut g = v.x.g[i];
                    if v.smooth {
                        let mut mv = v.c.g[i];
                        for j in 0..2 {
                            mv = mv.add(v.x.h[i][j].mul(b[j].sub(Interval::point(cc[j]))));
                        }
                        g = g.intersect(mv).unwrap_or(g);
                    }
                    best = best.max(g.mig());
                }
                if best > 0.0 {
                    return Step::Done(best);
                }
            }
            Step::Split(deps)
        },
    );
    boxes += n;
    let critical = match proof {
        Proof::Proved(m) => mk(Status::Proved, Some(m), format!("proved: on {{V_d < {c:.6e}}} outside B, some component of ∇V_d stays ≥ {m:.3e} in magnitude"), boxes),
        Proof::Refuted(()) => unreachable!("critical_points has no refutation"),
        Proof::Unknown(why, b) => mk(Status::Unknown, None, unknown_message(&why, &b, &names), boxes),
    };
    // rest_bound along the first guarded q input.
    let guarded = ctx.q.iter().position(|&i| ctx.model.input(i).guarded);
    let rest = guarded.map(|g| {
        let mut reach = f64::INFINITY;
        for dir in [1.0f64, -1.0] {
            let len = if dir > 0.0 {
                ctx.qdom[g].hi - qstar[g]
            } else {
                qstar[g] - ctx.qdom[g].lo
            };
            let mut certified = 0.0;
            let mut stack = vec![(0.0, len)];
            let mut evals = 0u64;
            while let Some((s0, s1)) = stack.pop() {
                evals += 1;
                let off = Interval::new(s0, s1);
                let mut b = point_box(qstar);
                b[g] = if dir > 0.0 {
                    Interval::point(qstar[g]).add(off)
                } else {
                    Interval::point(qstar[g]).sub(off)
                };
                let b: Boxn = b
                    .iter()
                    .zip(&ctx.qdom)
                    .map(|(x, d)| x.intersect(*d).unwrap_or(*x))
                    .collect();
                match enclose(&b) {
                    Some((e, _, _)) if e.hi < c => {
                        certified = s1;
                        continue;
                    }
                    Some((e, _, _)) if e.lo >= c => break,
                    _ => {}
                }
                if s1 - s0 <= 1e-9 * len || evals > 100_000 {
                    break;
                }
                let m = 0.5 * (s0 + s1);
                stack.push((m, s1));
                stack.push((s0, m));
            }
            reach = reach.min(certified);
        }
        RestBound {
            input: ctx.model.input(ctx.q[g]).name.clone(),
            value: reach,
        }
    });
    let convergence = match (diss, critical.status) {
        (Dissipation::Definite, Status::Proved) => "proved: Ḣ_d < 0 unless p = 0, and q* is V_d's only critical point in the set, so by LaSalle every solution that starts in it converges to (q*, 0)".to_string(),
        (Dissipation::RankOne, Status::Proved) => "LaSalle: every solution that starts in the set stays in it and converges to the largest invariant set in {Gᵀ M_d⁻¹ p = 0}; that this set is {(q*, 0)} (the detectability of the passive output Gᵀ M_d⁻¹ p) is assumed, not proved".to_string(),
        _ => "the set is positively invariant (H_d does not increase in it); convergence is not proved: critical_points is not proved".to_string(),
    };
    Ok(RoaResult {
        level: Some(c),
        rest,
        roa: Some(Roa {
            v_d_star: iv(vstar),
            boundary_min_upper: min.upper,
            boundary_min_at: ctx.named(f, &min.at),
            lyapunov: "H_d".into(),
            convergence,
            matching: String::new(),
        }),
        critical,
    })
}
