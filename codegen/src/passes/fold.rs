//! Constant folding: an operation whose arguments are all constants becomes a constant.
//!
//! The value is computed by [`crate::interp`]'s own op semantics (so in f64, through `libm`
//! for the math functions): it is exactly what the generated code computes in f64 with
//! `math = libm`, and what [`crate::eval`] computes. A result that is not finite (an overflow,
//! `0/0`, `log(0)`, ...) is not folded: the operation stays, and is hoisted like any other
//! parameter-only node.

use crate::interp::{apply_binary, apply_unary};
use crate::ir::{Const, Function, Node};
use crate::passes::rebuild;

/// Runs constant folding on `f`.
pub fn run(f: &Function) -> Function {
    rebuild(f, |g, node| {
        let konst = |id| match g.get(id) {
            Some(Node::Const(c)) => Some(c.value()),
            _ => None,
        };
        let folded = match node {
            Node::Unary(op, a) => konst(a).map(|a| apply_unary(op, a)),
            Node::Binary(op, a, b) => match (konst(a), konst(b)) {
                (Some(a), Some(b)) => Some(apply_binary(op, a, b)),
                _ => None,
            },
            _ => None,
        };
        match folded {
            Some(v) if v.is_finite() => g.push_trusted(Node::Const(Const::new(v))),
            _ => g.push_trusted(node),
        }
    })
}

#[cfg(test)]
mod tests {
    use super::run;
    use crate::ir::{BinOp, Node, UnOp};
    use crate::passes::testutil::B;

    fn out_const(f: &crate::ir::Function, k: usize) -> Option<f64> {
        match f.graph[f.outputs[0].nodes[k]] {
            Node::Const(c) => Some(c.value()),
            _ => None,
        }
    }

    #[test]
    fn folds_constant_operations() {
        let mut b = B::default();
        let two = b.c(2.0);
        let three = b.c(3.0);
        let s = b.bin(BinOp::Mul, two, three);
        let c = b.un(UnOp::Cos, s);
        let f = b.finish(0, &[s, c]);
        let g = run(&f);
        assert_eq!(out_const(&g, 0), Some(6.0));
        assert_eq!(out_const(&g, 1), Some(libm::cos(6.0)));
    }

    #[test]
    fn leaves_non_finite_results_alone() {
        let mut b = B::default();
        let one = b.c(1.0);
        let zero = b.c(0.0);
        let d = b.bin(BinOp::Div, one, zero);
        let l = b.un(UnOp::Log, zero);
        let f = b.finish(0, &[d, l]);
        let g = run(&f);
        assert_eq!(out_const(&g, 0), None);
        assert_eq!(out_const(&g, 1), None);
    }

    #[test]
    fn does_not_fold_through_inputs_or_parameters() {
        let mut b = B::default();
        let x = b.input(0);
        let k = b.param(0);
        let two = b.c(2.0);
        let a = b.bin(BinOp::Mul, x, two);
        let c = b.bin(BinOp::Mul, k, two);
        let f = b.finish(1, &[a, c]);
        let g = run(&f);
        assert_eq!(g.graph.op_count(), 2);
    }
}
