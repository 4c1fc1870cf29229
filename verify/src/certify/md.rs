//! `M_d_positive`: trace and determinant of `M_d(q)` with certified positive lower bounds.

use std::time::Instant;

use idapbc_codegen::interface;

use crate::bnb::{self, Proof, Step};
use crate::error::VerifyError;

use super::common::*;
use super::*;

/// `M_d_positive`.
pub(crate) fn check_md(ctx: &Ctx) -> Result<Check, VerifyError> {
    let timer = Timer(Instant::now());
    let f = ctx.q_function(interface::M_D, "M_d_positive checks it")?;
    let t = ctx.tape(f)?;
    let k = output(&t, interface::M_D, 2, 2)?;
    let deps = t.output_deps(k);
    let names = q_names(ctx);
    let (proof, boxes) = bnb::prove(ctx.qdom.clone(), ctx.limits(ctx.opts.max_boxes), |b| {
        let (sx, sc, c) = eval_xc(&t, b);
        let m = |i| entry(&t, k, i, &sx, &sc);
        let (a, d) = (m(0), m(3));
        let off = m(1).add(&m(2)).scale(0.5);
        let tr = a.add(&d);
        let det = a.mul(&d).sub(&off.sq());
        let (te, de) = (tr.enclose(b, &c), det.enclose(b, &c));
        if te.lo > 0.0 && de.lo > 0.0 {
            return Step::Done(lambda_min_lo(te.hi, de.lo));
        }
        if det.ok_c && tr.ok_c && (det.c.v.hi <= 0.0 || tr.c.v.hi <= 0.0) {
            return Step::Refuted(Witness {
                point: ctx.named(f, &c),
                direction: None,
                function: None,
                node: None,
                value: iv(det.c.v),
                detail: "det M_d (≤ 0: M_d is not positive definite here)".into(),
            });
        }
        Step::Split(deps)
    });
    let statement = "M_d(q) > 0 at every q of the domain: trace and determinant have certified positive lower bounds".to_string();
    Ok(match proof {
        Proof::Proved(m) => Check {
            name: "M_d_positive".into(),
            statement,
            status: Status::Proved,
            margin: Some(m),
            witness: None,
            message: format!("proved: λ_min(M_d) ≥ {m:.6e} on the whole domain"),
            boxes,
            seconds: timer.secs(),
        },
        Proof::Refuted(w) => Check {
            name: "M_d_positive".into(),
            statement,
            status: Status::Refuted,
            margin: Some(w.value[1]),
            message: format!(
                "refuted: det M_d ∈ [{:.6e}, {:.6e}] at {}",
                w.value[0],
                w.value[1],
                show(&w.point)
            ),
            witness: Some(w),
            boxes,
            seconds: timer.secs(),
        },
        Proof::Unknown(why, b) => Check {
            name: "M_d_positive".into(),
            statement,
            status: Status::Unknown,
            margin: None,
            witness: None,
            message: unknown_message(&why, &b, &names),
            boxes,
            seconds: timer.secs(),
        },
    })
}
