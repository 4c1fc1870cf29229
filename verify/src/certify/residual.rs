//! The residual checks: a design proof taken for the graphs it covers, or a bound.

use std::time::Instant;

use idapbc_codegen::ir::Function;

use crate::bnb::{self, Boxn, Limits};
use crate::error::VerifyError;
use crate::interval::Interval;
use crate::jet::taylor;
use crate::sampled::{residual_outputs, REL_TOL};
use crate::tape::{self, Tape};

use super::common::*;
use super::*;

/// A residual function's check.
pub(crate) fn check_residual(ctx: &Ctx, f: &Function) -> Result<Check, VerifyError> {
    let timer = Timer(Instant::now());
    let (kr, ks) = residual_outputs(f)?;
    let statement = format!(
        "{} ({}): every entry of `residual` is identically 0 on the domain",
        f.name, f.equation
    );
    let begun = Begun::new(f.name.clone(), statement, timer);
    let mk = |status, margin, witness, message: String, boxes| {
        begun.end(status, margin, witness, message, boxes)
    };
    let t = ctx.tape(f)?;
    let root: Boxn = f
        .inputs
        .iter()
        .map(|&i| {
            let [lo, hi] = ctx.model.input(i).domain;
            Interval::new(lo, hi)
        })
        .collect();
    let rnodes: Vec<usize> = f.outputs[kr].nodes.iter().map(|i| i.index()).collect();
    let snodes: Vec<usize> = f.outputs[ks].nodes.iter().map(|i| i.index()).collect();
    // A proof at the defaults holds only there (the friction's parameters, which the design
    // kept symbolic, excepted): with other parameters the residual is bounded like one the
    // design did not prove.
    let friction = friction_parameters(ctx.model);
    let at_defaults = ctx
        .model
        .params
        .iter()
        .zip(ctx.params.iter().zip(ctx.model.default_params()))
        .all(|(p, (v, d))| *v == d || friction.contains(&p.name));
    let claim = match f.identically_zero {
        Some(idapbc_codegen::ir::ZeroProof::SympyAtDefaults) if !at_defaults => None,
        other => other,
    };
    // The proof is taken only for the exact graphs it covers (their hashes recomputed).
    let rejected = claim.and_then(|_| super::ties::proof_accepted(ctx.model, f).err());
    let claim = if rejected.is_some() { None } else { claim };
    let not_taken = rejected.map_or(String::new(), |why| {
        format!("; the design's proof is not taken: {why}")
    });
    if let Some(p) = claim {
        // The design's proof is of the graph it wrote: a graph changed since (by hand, or by
        // a tool) must not keep the claim. A grid of points, each enclosed, checks it.
        let found = contradicted(ctx, f, &t, &root, &rnodes, &snodes);
        if let Some(Err(at)) = found {
            return Ok(mk(
                Status::Unknown,
                None,
                None,
                format!("unknown: the file claims `identically_zero`, but the residual is not defined (enclosed) at {}, a point of the domain: the claim is not taken", show(&at)),
                0,
            ));
        }
        if let Some(Ok(w)) = found {
            let at = show(&w.point);
            let rel = w.value[0];
            return Ok(mk(
                Status::Refuted,
                Some(rel),
                None,
                format!(
                    "refuted: the file claims `identically_zero`, but the relative residual is ≥ {rel:.3e} > {REL_TOL:e} at {at}: the graph is not the one the design engine proved"
                ),
                0,
            )
            .with_witness(w));
        }
        return Ok(mk(
            Status::Proved,
            None,
            None,
            format!(
                "proved by the design: every entry is identically 0 ({}; consistent at every point of a grid and at 96 pseudo-random points)",
                match p {
                    idapbc_codegen::ir::ZeroProof::Structural =>
                        "a structural zero of CasADi's graph",
                    idapbc_codegen::ir::ZeroProof::Sympy => "sympy simplified it to 0",
                    idapbc_codegen::ir::ZeroProof::SympyAtDefaults =>
                        "sympy simplified it to 0 with every parameter at its default, the parameters here",
                }
            ),
            0,
        ));
    }
    let mut s = Vec::new();
    t.eval::<0>(&root, &mut s);
    if rnodes.iter().all(|&i| s[i].ok && s[i].j.v.is_zero()) {
        return Ok(mk(
            Status::Proved,
            Some(0.0),
            None,
            "proved: every entry of `residual` is the constant 0 in the graph".into(),
            1,
        ));
    }
    let lim = ctx.limits(ctx.opts.residual_boxes.min(ctx.opts.max_boxes));
    let n = f.inputs.len();
    let r = match n {
        1 => bound_residual::<1>(ctx, f, &t, root, &rnodes, &snodes, lim),
        2 => bound_residual::<2>(ctx, f, &t, root, &rnodes, &snodes, lim),
        3 => bound_residual::<3>(ctx, f, &t, root, &rnodes, &snodes, lim),
        4 => bound_residual::<4>(ctx, f, &t, root, &rnodes, &snodes, lim),
        _ => bound_residual::<0>(ctx, f, &t, root, &rnodes, &snodes, lim),
    };
    Ok(match r {
        Bound::Refuted(w, boxes) => mk(Status::Refuted, Some(w.value[0]), None, format!("refuted: the relative residual is ≥ {:.3e} > {REL_TOL:e} at {}{not_taken}", w.value[0], show(&w.point)), boxes).with_witness(w),
        Bound::Bounded { upper, attained, scale, boxes, converged } => mk(
            Status::Unknown,
            Some(upper),
            None,
            format!(
                "bounded, not proved: |residual| ≤ {upper:.3e} on the whole domain (≥ {attained:.3e} attained; the terms that cancel reach {scale:.3e}){}; interval arithmetic cannot prove an identity: the design engine's `identically_zero` does",
                if converged { "" } else { ", the bound at the box limit" }
            ) + &not_taken,
            boxes,
        ),
        Bound::Undefined(boxes) => mk(Status::Unknown, None, None, format!("unknown: the residual could not be evaluated on the whole domain{not_taken}"), boxes),
    })
}

pub(crate) enum Bound {
    Refuted(Witness, u64),
    Bounded {
        upper: f64,
        attained: f64,
        scale: f64,
        boxes: u64,
        converged: bool,
    },
    Undefined(u64),
}

/// Pseudo-random points after the grid of [`contradicted`].
const CONTRADICTION_RANDOM_POINTS: usize = 96;

/// A point of a grid over the function's box (5 per input for up to 2 inputs, else 3: the
/// ends and the middle), or of [`CONTRADICTION_RANDOM_POINTS`] pseudo-random points, where the residual's enclosure is certainly not 0 relative to its
/// scale, as `bound_residual` refutes: the witness against a stale `identically_zero`.
pub(crate) fn contradicted(
    ctx: &Ctx,
    f: &Function,
    t: &Tape,
    root: &Boxn,
    rnodes: &[usize],
    snodes: &[usize],
) -> Option<Result<Witness, Named>> {
    let per: usize = if root.len() <= 2 { 5 } else { 3 };
    let total = per.pow(root.len() as u32);
    // The grid's points are special (q = 0, where sines vanish): pseudo-random ones follow.
    let mut rng = idapbc_rng::SplitMix64::new(0x7265_7369);
    let mut s = Vec::new();
    for k in 0..total + CONTRADICTION_RANDOM_POINTS {
        let mut rest = k;
        let point: Vec<f64> = root
            .iter()
            .map(|iv| {
                if k >= total {
                    return iv.lo + (iv.hi - iv.lo) * rng.next_f64();
                }
                let j = rest % per;
                rest /= per;
                iv.lo + (iv.hi - iv.lo) * j as f64 / (per - 1) as f64
            })
            .collect();
        let b: Boxn = point.iter().map(|&x| Interval::point(x)).collect();
        t.eval::<0>(&b, &mut s);
        for (&ri, &si) in rnodes.iter().zip(snodes) {
            let (r, sc) = (&s[ri], &s[si]);
            if !r.ok {
                return Some(Err(ctx.named(f, &point)));
            }
            if r.ok && sc.ok && r.j.v.mig() > REL_TOL * sc.j.v.mag() {
                let rel = Interval::point(r.j.v.mig())
                    .div(Interval::point(sc.j.v.mag()))
                    .lo;
                return Some(Ok(Witness {
                    point: ctx.named(f, &point),
                    direction: None,
                    function: None,
                    node: Some(ri),
                    value: [rel, f64::MAX],
                    detail: "relative residual |residual| / scale, enclosed (lower bound)".into(),
                }));
            }
        }
    }
    None
}

#[allow(clippy::too_many_arguments)]
pub(crate) fn bound_residual<const N: usize>(
    ctx: &Ctx,
    f: &Function,
    t: &Tape,
    root: Boxn,
    rnodes: &[usize],
    snodes: &[usize],
    lim: Limits,
) -> Bound {
    let deps = rnodes.iter().fold(0u32, |m, &i| m | t.deps[i]);
    let mut refuted: Option<Witness> = None;
    let mut scale: f64 = 0.0;
    let result = bnb::minimize(
        vec![root],
        lim,
        |lower, upper| -lower <= 2.0 * -upper || -lower <= 1e-300,
        |b| {
            let c = bnb::center(b);
            let (mut sx, mut sc) = (Vec::new(), Vec::new());
            t.eval::<N>(&tape::center_box(b, &c, N), &mut sc);
            t.eval_centered::<N>(b, &c, &sc, &mut sx);
            let mut ub: f64 = 0.0;
            let mut lb: f64 = 0.0;
            for (&ri, &si) in rnodes.iter().zip(snodes) {
                let (x, p) = (&sx[ri], &sc[ri]);
                if !x.ok || !p.ok {
                    let mask = t.culprit_mask(&sx).filter(|&m| m != 0).unwrap_or(deps);
                    return (f64::NEG_INFINITY, f64::INFINITY, c, mask);
                }
                let e = if N > 0 && x.smooth {
                    let bx: [Interval; N] = core::array::from_fn(|i| b[i]);
                    let cx: [f64; N] = core::array::from_fn(|i| c[i]);
                    taylor(&x.j, &p.j, &bx, &cx)
                } else {
                    x.j.v
                };
                ub = ub.max(e.mag());
                lb = lb.max(p.j.v.mig());
                scale = scale.max(sx[si].j.v.mag().min(f64::MAX));
                let sp = sc[si].j.v;
                if sc[si].ok && p.j.v.mig() > REL_TOL * sp.mag() && refuted.is_none() {
                    let rel = Interval::point(p.j.v.mig())
                        .div(Interval::point(sp.mag()))
                        .lo;
                    refuted = Some(Witness {
                        point: ctx.named(f, &c),
                        direction: None,
                        function: None,
                        node: Some(ri),
                        value: [
                            rel,
                            if sp.mig() > 0.0 {
                                Interval::point(p.j.v.mag())
                                    .div(Interval::point(sp.mig()))
                                    .hi
                            } else {
                                f64::MAX
                            },
                        ],
                        detail: "relative residual |residual| / scale, enclosed".into(),
                    });
                    return (f64::NEG_INFINITY, f64::INFINITY, c, 0);
                }
            }
            (-ub, -lb, c, deps)
        },
    );
    if let Some(w) = refuted {
        return Bound::Refuted(w, result.boxes);
    }
    if result.lower == f64::NEG_INFINITY {
        return Bound::Undefined(result.boxes);
    }
    Bound::Bounded {
        upper: -result.lower,
        attained: -result.upper,
        scale,
        boxes: result.boxes,
        converged: result.converged,
    }
}
