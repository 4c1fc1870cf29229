//! Reciprocals, on request only ([`crate::PassOptions::reciprocals`]): **not** exact.
//!
//! A division is several times as expensive as a multiplication (on x86-64, `divsd` issues
//! once every 4–5 cycles against two multiplications per cycle), and CasADi writes every
//! `x·(1/d)` as `x/d`, so a graph from CasADi divides often by the same few values. This
//! pass rewrites a state-dependent `a / d` into `a * (1/d)` when
//!
//! * `d` is parameter-only: `1/d` is then hoisted, computed once per parameter change; or
//! * `d` is the divisor of two or more divisions: `1/d` is computed once and shared.
//!
//! `1/d` itself (a division of the constant 1) is kept, and shared with the rewritten ones.
//!
//! `a * (1/d)` rounds twice where `a / d` rounds once: the result may differ from the
//! division by one or two units in the last place, and it overflows to ±∞ when `1/d` does
//! (|d| below about 5.6e-309, or 1.2e-38 in f32) although `a / d` is finite. It is meant for
//! code whose divisors are bounded away from zero, like the UIPS law on its domain.

use std::collections::HashMap;

use crate::ir::{BinOp, Const, Function, Graph, Id, Node};
use crate::passes::with_graph;

/// Runs the reciprocal rewriting on `f`.
pub fn run(f: &Function) -> Function {
    let n = f.graph.len();
    // Whether a node depends on no state input.
    let mut param_only = vec![false; n];
    let mut div_uses = vec![0u32; n];
    for (id, node) in f.graph.iter() {
        param_only[id.index()] = match *node {
            Node::Input(_) => false,
            Node::Const(_) | Node::Param(_) | Node::Hoisted(_) => true,
            Node::Unary(_, a) => param_only[a.index()],
            Node::Binary(op, a, b) => {
                if op == BinOp::Div {
                    div_uses[b.index()] = div_uses[b.index()].saturating_add(1);
                }
                param_only[a.index()] && param_only[b.index()]
            }
        };
    }
    let is_one = |g: &Graph, id: Id| matches!(g.get(id), Some(Node::Const(c)) if c.value().to_bits() == 1.0f64.to_bits());
    let mut graph = Graph::new();
    let mut map: Vec<Id> = Vec::with_capacity(n);
    // New divisor id -> new id of its reciprocal.
    let mut recip: HashMap<Id, Id> = HashMap::new();
    let mut one: Option<Id> = None;
    for (id, node) in f.graph.iter() {
        let mapped = node.map_children(|c| map[c.index()]);
        let new = match (*node, mapped) {
            (Node::Binary(BinOp::Div, _, b_old), Node::Binary(BinOp::Div, a, b))
                if !param_only[id.index()]
                    && (param_only[b_old.index()] || div_uses[b_old.index()] >= 2) =>
            {
                if is_one(&graph, a) {
                    *recip.entry(b).or_insert_with(|| graph.push_trusted(mapped))
                } else {
                    let r = match recip.get(&b) {
                        Some(&r) => r,
                        None => {
                            let o = *one.get_or_insert_with(|| {
                                graph.push_trusted(Node::Const(Const::new(1.0)))
                            });
                            let r = graph.push_trusted(Node::Binary(BinOp::Div, o, b));
                            recip.insert(b, r);
                            r
                        }
                    };
                    graph.push_trusted(Node::Binary(BinOp::Mul, a, r))
                }
            }
            _ => graph.push_trusted(mapped),
        };
        map.push(new);
    }
    with_graph(f, graph, |id| map[id.index()])
}

#[cfg(test)]
mod tests {
    use super::run;
    use crate::interp::eval;
    use crate::ir::{BinOp, Node, UnOp};
    use crate::passes::testutil::B;

    fn divisions(f: &crate::ir::Function) -> usize {
        f.graph
            .nodes()
            .iter()
            .filter(|n| matches!(n, Node::Binary(BinOp::Div, _, _)))
            .count()
    }

    #[test]
    fn shared_and_parameter_divisors_become_multiplications() {
        // x/c + y/c + x/l + 1/c + y/(x+y), c = cos(x), l a parameter.
        let mut b = B::default();
        let x = b.input(0);
        let y = b.input(1);
        let l = b.param(0);
        let c = b.un(UnOp::Cos, x);
        let d1 = b.bin(BinOp::Div, x, c);
        let d2 = b.bin(BinOp::Div, y, c);
        let d3 = b.bin(BinOp::Div, x, l);
        let one = b.c(1.0);
        let d4 = b.bin(BinOp::Div, one, c);
        let s = b.bin(BinOp::Add, x, y);
        let d5 = b.bin(BinOp::Div, y, s);
        let f = b.finish(2, &[d1, d2, d3, d4, d5]);
        assert_eq!(divisions(&f), 5);
        let g = crate::passes::dce::run(&crate::passes::cse::run(&run(&f)));
        // 1/c (shared), 1/l (parameter-only: hoisted later), y/(x+y) (a single use).
        assert_eq!(divisions(&g), 3, "{:?}", g.graph);
        for (xv, yv, lv) in [(0.3, 2.0, 0.12), (-1.1, 0.5, 3.0), (1.4, -7.0, 0.01)] {
            let a = eval(&f, &[xv, yv], &[lv]).unwrap();
            let b = eval(&g, &[xv, yv], &[lv]).unwrap();
            for (p, q) in a[0].iter().zip(&b[0]) {
                assert!((p - q).abs() <= 4.0 * f64::EPSILON * p.abs(), "{p} vs {q}");
            }
        }
    }

    #[test]
    fn parameter_only_divisions_and_single_divisors_stay() {
        let mut b = B::default();
        let x = b.input(0);
        let k = b.param(0);
        let l = b.param(1);
        let kl = b.bin(BinOp::Div, k, l); // parameter-only: hoisted as it is
        let c = b.un(UnOp::Cos, x);
        let d = b.bin(BinOp::Div, x, c); // c divides once
        let f = b.finish(1, &[kl, d]);
        let g = run(&f);
        assert_eq!(g.graph, f.graph);
    }
}
