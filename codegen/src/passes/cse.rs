//! Common-subexpression elimination by hash-consing.
//!
//! The graph is rebuilt through a table of the nodes already built, so that two equal nodes
//! (same op, same children, or the same leaf; constants compared by bits) become one. The
//! arguments of commutative ops (`add`, `mul`, `eq`, `ne`, `and`, `or`: see
//! [`crate::ir::BinOp::is_commutative`]) are put in id order first, so `a*b` and `b*a` merge too; IEEE
//! addition and multiplication are commutative, so this changes no value. Nothing here relies
//! on CasADi having done CSE already.

use crate::ir::Function;
use crate::passes::{with_graph, HashCons};

/// Runs CSE on `f`.
pub fn run(f: &Function) -> Function {
    let mut hc = HashCons::default();
    let mut map = Vec::with_capacity(f.graph.len());
    for n in f.graph.nodes() {
        map.push(hc.add(n.map_children(|c| map[c.index()])));
    }
    with_graph(f, hc.graph, |id| map[id.index()])
}

#[cfg(test)]
mod tests {
    use super::run;
    use crate::ir::{BinOp, UnOp};
    use crate::passes::testutil::B;

    #[test]
    fn merges_equal_subexpressions() {
        let mut b = B::default();
        let x = b.input(0);
        let c1 = b.un(UnOp::Cos, x);
        let x2 = b.input(0);
        let c2 = b.un(UnOp::Cos, x2);
        let s = b.bin(BinOp::Add, c1, c2);
        let f = b.finish(1, &[s]);
        let g = run(&f);
        // x, cos(x), cos(x) + cos(x)
        assert_eq!(g.graph.len(), 3);
        assert_eq!(g.graph.op_count(), 2);
    }

    #[test]
    fn merges_commuted_arguments_of_commutative_ops_only() {
        let mut b = B::default();
        let x = b.input(0);
        let y = b.input(1);
        let m1 = b.bin(BinOp::Mul, x, y);
        let m2 = b.bin(BinOp::Mul, y, x);
        let d1 = b.bin(BinOp::Sub, x, y);
        let d2 = b.bin(BinOp::Sub, y, x);
        let f = b.finish(2, &[m1, m2, d1, d2]);
        let g = run(&f);
        assert_eq!(g.graph.op_count(), 3);
        let o = &g.outputs[0].nodes;
        assert_eq!(o[0], o[1]);
        assert_ne!(o[2], o[3]);
    }

    #[test]
    fn keeps_signed_zeros_apart() {
        let mut b = B::default();
        let p = b.c(0.0);
        let n = b.c(-0.0);
        let f = b.finish(0, &[p, n]);
        let g = run(&f);
        assert_eq!(g.graph.len(), 2);
    }
}
