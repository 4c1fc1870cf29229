//! `denominators_nonzero`: every operation of the law's functions stays in its domain.

use std::time::Instant;

use idapbc_codegen::ir::{BinOp, Function, Node, Role, UnOp};

use crate::bnb::{self, Boxn, Proof, Step};
use crate::error::VerifyError;
use crate::interval::Interval;
use crate::tape::{self, Slot, Tape};

use super::common::*;
use super::*;

/// The arguments of a node whose op has a restricted domain, if it has one.
pub(crate) fn domain_args(n: &Node, f: &Function) -> Option<Vec<usize>> {
    match *n {
        Node::Unary(
            UnOp::Inv | UnOp::Log | UnOp::Sqrt | UnOp::Asin | UnOp::Acos | UnOp::Tan,
            a,
        ) => Some(vec![a.index()]),
        Node::Binary(op, a, b) => match op {
            BinOp::Div | BinOp::Fmod => Some(vec![b.index()]),
            BinOp::Pow | BinOp::Atan2 => Some(vec![a.index(), b.index()]),
            BinOp::ConstPow => match f.graph[b] {
                Node::Const(e) if e.value() >= 0.0 && e.value() == e.value().trunc() => None,
                _ => Some(vec![a.index()]),
            },
            _ => None,
        },
        _ => None,
    }
}

pub(crate) fn surely_undefined(n: &Node, s: &[Slot<0>]) -> bool {
    match *n {
        Node::Unary(op, a) => s[a.index()].ok && tape::surely_undefined_unary(op, s[a.index()].j.v),
        Node::Binary(op, a, b) => {
            s[a.index()].ok
                && s[b.index()].ok
                && tape::surely_undefined_binary(op, s[a.index()].j.v, s[b.index()].j.v)
        }
        _ => false,
    }
}

pub(crate) fn op_name(n: &Node) -> &'static str {
    match *n {
        Node::Unary(op, _) => op.name(),
        Node::Binary(op, _, _) => op.name(),
        _ => "leaf",
    }
}

/// `denominators_nonzero`; also whether some domain condition of the law depends on an input
/// that is not a `q` (then the region of attraction would need that input bounded too).
pub(crate) fn check_denominators(ctx: &Ctx) -> Result<(Check, bool), VerifyError> {
    let timer = Timer(Instant::now());
    let mut boxes = 0;
    let mut margin = f64::INFINITY;
    let mut depends_on_rates = false;
    let budget = Budget::new(ctx.opts.max_boxes);
    let statement = "every operation of the law's functions (role control) stays in its domain (denominators ≠ 0, logarithm arguments > 0, square-root arguments ≥ 0, …) and every value is finite, at every state of the declared domain".to_string();
    let laws: Vec<&Function> = ctx
        .model
        .functions
        .iter()
        .filter(|f| f.role == Role::Control)
        .collect();
    if laws.is_empty() {
        return Err(VerifyError::MissingFunction {
            name: "(any of role control)".into(),
            why: "denominators_nonzero checks the law".into(),
        });
    }
    for f in laws {
        let t = ctx.tape(f)?;
        let qmask: u32 = f
            .inputs
            .iter()
            .enumerate()
            .filter(|(_, i)| ctx.q.contains(i))
            .fold(0, |m, (k, _)| m | (1 << k));
        for n in f.graph.nodes() {
            if let Some(args) = domain_args(n, f) {
                if args.iter().any(|&a| t.deps[a] & !qmask != 0) {
                    depends_on_rates = true;
                }
            }
        }
        let root: Boxn = f
            .inputs
            .iter()
            .map(|&i| {
                let [lo, hi] = ctx.model.input(i).domain;
                Interval::new(lo, hi)
            })
            .collect();
        let names: Vec<String> = f
            .inputs
            .iter()
            .map(|&i| ctx.model.input(i).name.clone())
            .collect();
        let outs: Vec<usize> = f
            .outputs
            .iter()
            .flat_map(|o| o.nodes.iter().map(|id| id.index()))
            .collect();
        let (proof, n) = bnb::prove(root, ctx.limits(budget.take(ctx.opts.max_boxes)), |b| {
            let mut s = Vec::new();
            t.eval::<0>(b, &mut s);
            if outs.iter().all(|&o| s[o].ok) {
                let m = f
                    .graph
                    .nodes()
                    .iter()
                    .filter_map(|n| match *n {
                        Node::Binary(BinOp::Div, _, d) | Node::Unary(UnOp::Inv, d) => {
                            Some(s[d.index()].j.v.mig())
                        }
                        _ => None,
                    })
                    .fold(f64::INFINITY, f64::min);
                return Step::Done(m);
            }
            // The first node that fails while its arguments are fine.
            let culprit = f
                .graph
                .nodes()
                .iter()
                .enumerate()
                .find(|(i, n)| !s[*i].ok && n.children().all(|c| s[c.index()].ok));
            let Some((ci, cn)) = culprit else {
                return Step::Split(u32::MAX);
            };
            let mask = cn.children().fold(0u32, |m, c| m | t.deps[c.index()]);
            // A witness: the center, a corner, or a sign change of the denominator.
            if let Some(w) = undefined_witness(ctx, f, &t, b, ci) {
                return Step::Refuted(w);
            }
            Step::Split(mask)
        });
        boxes += n;
        budget.spend(n);
        match proof {
            Proof::Proved(m) => margin = margin.min(m),
            Proof::Refuted(w) => {
                return Ok((
                    Check {
                        name: "denominators_nonzero".into(),
                        statement,
                        status: Status::Refuted,
                        margin: None,
                        message: format!(
                            "refuted: in `{}`, node {} ({}) leaves its domain at {}: {}",
                            f.name,
                            w.node.unwrap_or(0),
                            w.detail,
                            show(&w.point),
                            format_args!("[{:.6e}, {:.6e}]", w.value[0], w.value[1])
                        ),
                        witness: Some(w),
                        boxes,
                        seconds: timer.secs(),
                    },
                    depends_on_rates,
                ))
            }
            Proof::Unknown(why, b) => {
                return Ok((
                    Check {
                        name: "denominators_nonzero".into(),
                        statement,
                        status: Status::Unknown,
                        margin: None,
                        witness: None,
                        message: format!("in `{}`: {}", f.name, unknown_message(&why, &b, &names)),
                        boxes,
                        seconds: timer.secs(),
                    },
                    depends_on_rates,
                ))
            }
        }
    }
    Ok((
        Check {
            name: "denominators_nonzero".into(),
            statement,
            status: Status::Proved,
            margin: Some(margin),
            witness: None,
            message: format!(
                "proved for every function of role control; every |denominator| ≥ {margin:.6e}{}",
                if depends_on_rates {
                    " (some domain condition depends on a rate or ζ: proved on their declared domains only)"
                } else {
                    " (every domain condition depends on q only)"
                }
            ),
            boxes,
            seconds: timer.secs(),
        },
        depends_on_rates,
    ))
}

/// A point of `b` where node `ci` of `f` is surely undefined: the center, a corner, or (for
/// a denominator that is continuous on `b` and has opposite signs at two points) a point by
/// bisection where it changes sign, which the intermediate value theorem makes a zero.
pub(crate) fn undefined_witness(
    ctx: &Ctx,
    f: &Function,
    t: &Tape,
    b: &[Interval],
    ci: usize,
) -> Option<Witness> {
    let node = f.graph.nodes()[ci];
    let mut s = Vec::new();
    let at = |p: &[f64], s: &mut Vec<Slot<0>>| {
        t.eval::<0>(&point_box(p), s);
    };
    let mut pts = vec![bnb::center(b)];
    let dims: Vec<usize> = (0..b.len())
        .filter(|&i| {
            b[i].width() > 0.0 && node.children().any(|c| t.deps[c.index()] & (1 << i) != 0)
        })
        .collect();
    if dims.len() <= 4 {
        for mask in 0..(1u32 << dims.len()) {
            let mut p = bnb::center(b);
            for (k, &d) in dims.iter().enumerate() {
                p[d] = if mask & (1 << k) != 0 {
                    b[d].hi
                } else {
                    b[d].lo
                };
            }
            pts.push(p);
        }
    }
    let wit = |p: &[f64], v: Interval, detail: String| Witness {
        point: ctx.named(f, p),
        direction: None,
        function: Some(f.name.clone()),
        node: Some(ci),
        value: iv(v),
        detail,
    };
    let arg = |s: &[Slot<0>]| {
        node.children()
            .last()
            .map_or(Interval::ENTIRE, |c| s[c.index()].j.v)
    };
    for p in &pts {
        at(p, &mut s);
        if surely_undefined(&node, &s) {
            return Some(wit(
                p,
                arg(&s),
                format!("`{}` of an argument outside its domain", op_name(&node)),
            ));
        }
    }
    // A sign change of a denominator that is continuous on the box.
    let den = match node {
        Node::Binary(BinOp::Div | BinOp::Fmod, _, d) | Node::Unary(UnOp::Inv, d) => d.index(),
        _ => return None,
    };
    let mut sb = Vec::new();
    t.eval::<0>(b, &mut sb);
    if !(sb[den].ok && sb[den].smooth) {
        return None;
    }
    let sign = |p: &[f64], s: &mut Vec<Slot<0>>| -> Option<bool> {
        at(p, s);
        let v = s[den].j.v;
        (s[den].ok && !v.contains_zero()).then_some(v.lo > 0.0)
    };
    let signed: Vec<(Vec<f64>, bool)> = pts
        .iter()
        .filter_map(|p| sign(p, &mut s).map(|g| (p.clone(), g)))
        .collect();
    let pos = signed.iter().find(|(_, g)| *g)?;
    let neg = signed.iter().find(|(_, g)| !*g)?;
    // Bisect the segment between a point where the denominator is < 0 and one where it is
    // > 0; it keeps a point of each sign, so a zero stays between them.
    let (mut lo, mut hi) = (neg.0.clone(), pos.0.clone());
    for _ in 0..80 {
        let mid: Vec<f64> = lo.iter().zip(&hi).map(|(a, b)| 0.5 * a + 0.5 * b).collect();
        if mid == lo || mid == hi {
            break;
        }
        match sign(&mid, &mut s) {
            Some(true) => hi = mid,
            Some(false) => lo = mid,
            None => break,
        }
    }
    let mid: Vec<f64> = lo.iter().zip(&hi).map(|(a, b)| 0.5 * a + 0.5 * b).collect();
    at(&mid, &mut s);
    let v = s[den].j.v;
    let gap = lo
        .iter()
        .zip(&hi)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max);
    Some(wit(
        &mid,
        v,
        format!(
            "`{}` whose denominator is continuous on a box of the domain and has opposite signs at two points {gap:.1e} apart around this one: it is 0 between them",
            op_name(&node)
        ),
    ))
}
