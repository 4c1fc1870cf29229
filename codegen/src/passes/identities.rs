//! Algebraic identities.
//!
//! [`Identities::Exact`] (the default) applies only rewrites that give the same IEEE-754
//! value for **every** input, signed zeros, infinities and NaN included (a NaN stays a NaN;
//! its payload is not tracked). Each is exact for the reason given:
//!
//! | rewrite | why it is exact |
//! |---|---|
//! | `sq(x)` → `x*x` | CasADi defines `sq(x)` as `x*x` (and so do [`crate::eval`] and the emitter) |
//! | `twice(x)` → `x+x` | `2x` and `x+x` are the same real number, rounded once |
//! | `inv(x)` → `1/x` | CasADi defines `inv(x)` as `1/x` |
//! | `x*1`, `1*x` → `x` | multiplying by one is exact and keeps the sign of zero |
//! | `x/1` → `x` | the same |
//! | `x*(-1)`, `(-1)*x`, `x/(-1)` → `-x` | exact, the sign flips as negation flips it (also for ±0) |
//! | `x/c` → `x*(1/c)` for `c = ±2^k`, \|k\| ≤ 126 | `1/c` is exact, so both are the correctly rounded value of the same real number `x/c` (also for ±0, ±∞, NaN, and in f32, where `c` and `1/c` are normal too); a multiplication instead of a division |
//! | `x-0` → `x` (`+0` only) | `x - (+0) = x` for all `x`; `-0 - (+0) = -0` |
//! | `x+(-0)`, `(-0)+x` → `x` | `x + (-0) = x` for all `x`; `+0 + (-0) = +0` |
//! | `-(-x)` → `x` | negation only flips the sign bit |
//! | `x - (-y)` → `x + y` | IEEE 754 defines `x − y` as `x + (−y)` |
//! | `x + (-y)` → `x - y`, `(-x) + y` → `y - x` | the same definition, and `+` commutes |
//! | `fabs(-x)`, `fabs(fabs(x))` → `fabs(x)` | `fabs` clears the sign bit |
//!
//! Deliberately **not** applied, because they are not exact: `x+0` → `x` (wrong for
//! `x = -0`: `-0 + 0 = +0`), `0-x` → `-x` (wrong for `x = +0`), `-(a-b)` → `b-a` (wrong for
//! `a = b`), `x*0` → `0` (wrong for infinities, NaN and the sign of zero), `x-x` → `0`,
//! `x/x` → `1`, and any reassociation.
//!
//! [`Identities::Relaxed`] adds rewrites that may change the last bits or the sign of a zero,
//! for those who ask for them: `x+0` → `x`, `0+x` → `x`, and `constpow(x, n)` for
//! n ∈ {−1, 0.5, 1, 2, 3, 4} → `1/x`, `sqrt(x)`, `x`, `x*x`, `(x*x)*x`, `(x*x)*(x*x)`
//! (`libm::pow` is not correctly rounded, nor is a product of products).

use crate::ir::{BinOp, Const, Function, Graph, Id, Node, UnOp};
use crate::passes::rebuild;

/// Which algebraic identities to apply.
#[derive(Clone, Copy, PartialEq, Eq, Debug, Default)]
pub enum Identities {
    /// None.
    None,
    /// Only the rewrites exact in IEEE arithmetic (the default).
    #[default]
    Exact,
    /// The exact ones and a few that may change rounding (see the module doc).
    Relaxed,
}

/// Runs the identities of `level` on `f` (one bottom-up sweep).
pub fn run(f: &Function, level: Identities) -> Function {
    if level == Identities::None {
        return f.clone();
    }
    let relaxed = level == Identities::Relaxed;
    rebuild(f, |g, node| rewrite(g, node, relaxed))
}

fn is_const(g: &Graph, id: Id, v: f64) -> bool {
    matches!(g.get(id), Some(Node::Const(c)) if c.value().to_bits() == v.to_bits())
}

/// `1/c` when the node is a constant `c = ±2^k` with |k| ≤ 126 (so that `c` and `1/c` are
/// normal numbers in f64 and in f32, and `1/c` is exact).
fn exact_reciprocal(g: &Graph, id: Id) -> Option<f64> {
    let Some(Node::Const(c)) = g.get(id) else {
        return None;
    };
    let c = c.value();
    let bits = c.to_bits();
    let mantissa = bits & ((1u64 << 52) - 1);
    let exponent = ((bits >> 52) & 0x7ff) as i64 - 1023;
    (mantissa == 0 && (-126..=126).contains(&exponent)).then(|| 1.0 / c)
}

fn neg_arg(g: &Graph, id: Id) -> Option<Id> {
    match g.get(id) {
        Some(&Node::Unary(UnOp::Neg, x)) => Some(x),
        _ => None,
    }
}

fn rewrite(g: &mut Graph, node: Node, relaxed: bool) -> Id {
    match node {
        Node::Unary(UnOp::Sq, x) => g.push_trusted(Node::Binary(BinOp::Mul, x, x)),
        Node::Unary(UnOp::Twice, x) => g.push_trusted(Node::Binary(BinOp::Add, x, x)),
        Node::Unary(UnOp::Inv, x) => {
            let one = g.push_trusted(Node::Const(Const::new(1.0)));
            g.push_trusted(Node::Binary(BinOp::Div, one, x))
        }
        Node::Unary(UnOp::Neg, x) => match neg_arg(g, x) {
            Some(y) => y,
            None => g.push_trusted(node),
        },
        Node::Unary(UnOp::Fabs, x) => match g.get(x) {
            Some(&Node::Unary(UnOp::Neg, y)) => g.push_trusted(Node::Unary(UnOp::Fabs, y)),
            Some(&Node::Unary(UnOp::Fabs, _)) => x,
            _ => g.push_trusted(node),
        },
        Node::Binary(BinOp::Mul, a, b) => {
            if is_const(g, b, 1.0) {
                a
            } else if is_const(g, a, 1.0) {
                b
            } else if is_const(g, b, -1.0) {
                g.push_trusted(Node::Unary(UnOp::Neg, a))
            } else if is_const(g, a, -1.0) {
                g.push_trusted(Node::Unary(UnOp::Neg, b))
            } else {
                g.push_trusted(node)
            }
        }
        Node::Binary(BinOp::Div, a, b) => {
            if is_const(g, b, 1.0) {
                a
            } else if is_const(g, b, -1.0) {
                g.push_trusted(Node::Unary(UnOp::Neg, a))
            } else if let Some(r) = exact_reciprocal(g, b) {
                let r = g.push_trusted(Node::Const(Const::new(r)));
                g.push_trusted(Node::Binary(BinOp::Mul, a, r))
            } else {
                g.push_trusted(node)
            }
        }
        Node::Binary(BinOp::Sub, a, b) => {
            if is_const(g, b, 0.0) {
                a
            } else if let Some(y) = neg_arg(g, b) {
                g.push_trusted(Node::Binary(BinOp::Add, a, y))
            } else {
                g.push_trusted(node)
            }
        }
        Node::Binary(BinOp::Add, a, b) => {
            if is_const(g, b, -0.0) || (relaxed && is_const(g, b, 0.0)) {
                a
            } else if is_const(g, a, -0.0) || (relaxed && is_const(g, a, 0.0)) {
                b
            } else if let Some(y) = neg_arg(g, b) {
                g.push_trusted(Node::Binary(BinOp::Sub, a, y))
            } else if let Some(x) = neg_arg(g, a) {
                g.push_trusted(Node::Binary(BinOp::Sub, b, x))
            } else {
                g.push_trusted(node)
            }
        }
        Node::Binary(BinOp::ConstPow | BinOp::Pow, x, e) if relaxed => {
            let exp = match g.get(e) {
                Some(Node::Const(c)) => Some(c.value()),
                _ => None,
            };
            match exp {
                Some(1.0) => x,
                Some(2.0) => g.push_trusted(Node::Binary(BinOp::Mul, x, x)),
                Some(3.0) => {
                    let sq = g.push_trusted(Node::Binary(BinOp::Mul, x, x));
                    g.push_trusted(Node::Binary(BinOp::Mul, sq, x))
                }
                Some(4.0) => {
                    let sq = g.push_trusted(Node::Binary(BinOp::Mul, x, x));
                    g.push_trusted(Node::Binary(BinOp::Mul, sq, sq))
                }
                Some(-1.0) => {
                    let one = g.push_trusted(Node::Const(Const::new(1.0)));
                    g.push_trusted(Node::Binary(BinOp::Div, one, x))
                }
                Some(0.5) => g.push_trusted(Node::Unary(UnOp::Sqrt, x)),
                _ => g.push_trusted(node),
            }
        }
        n => g.push_trusted(n),
    }
}

#[cfg(test)]
mod tests {
    use super::{run, Identities};
    use crate::interp::eval;
    use crate::ir::{BinOp, Function, Id, UnOp};
    use crate::passes::testutil::{same, B, SPECIAL};
    use crate::passes::{dce, optimize, PassOptions};

    /// Builds `make(x, y)`, applies the identities (and DCE), and returns
    /// (ops before, ops after, whether every value over SPECIAL² was kept bit for bit).
    fn check(level: Identities, make: impl Fn(&mut B, Id, Id) -> Id) -> (usize, usize, bool) {
        let (before, after, exact, _) = check_changed(level, make);
        (before, after, exact)
    }

    /// [`check`], and whether the graph changed at all.
    fn check_changed(
        level: Identities,
        make: impl Fn(&mut B, Id, Id) -> Id,
    ) -> (usize, usize, bool, bool) {
        let mut b = B::default();
        let x = b.input(0);
        let y = b.input(1);
        let out = make(&mut b, x, y);
        let f: Function = b.finish(2, &[out]);
        let g = dce::run(&run(&f, level));
        let mut exact = true;
        for &a in &SPECIAL {
            for &c in &SPECIAL {
                let v0 = eval(&f, &[a, c], &[]).unwrap()[0][0];
                let v1 = eval(&g, &[a, c], &[]).unwrap()[0][0];
                exact &= same(v0, v1);
            }
        }
        let changed = f.graph != g.graph;
        (f.graph.op_count(), g.graph.op_count(), exact, changed)
    }

    #[test]
    fn exact_rewrites_fire_and_keep_every_value() {
        type Make = fn(&mut B, Id, Id) -> Id;
        let cases: &[(&str, Make)] = &[
            ("x*1", |b, x, _| {
                let one = b.c(1.0);
                b.bin(BinOp::Mul, x, one)
            }),
            ("1*x", |b, x, _| {
                let one = b.c(1.0);
                b.bin(BinOp::Mul, one, x)
            }),
            ("x/1", |b, x, _| {
                let one = b.c(1.0);
                b.bin(BinOp::Div, x, one)
            }),
            ("x-0", |b, x, _| {
                let z = b.c(0.0);
                b.bin(BinOp::Sub, x, z)
            }),
            ("x+(-0)", |b, x, _| {
                let z = b.c(-0.0);
                b.bin(BinOp::Add, x, z)
            }),
            ("(-0)+x", |b, x, _| {
                let z = b.c(-0.0);
                b.bin(BinOp::Add, z, x)
            }),
            ("-(-x)", |b, x, _| {
                let n = b.un(UnOp::Neg, x);
                b.un(UnOp::Neg, n)
            }),
            ("x-(-y)", |b, x, y| {
                let n = b.un(UnOp::Neg, y);
                b.bin(BinOp::Sub, x, n)
            }),
            ("x+(-y)", |b, x, y| {
                let n = b.un(UnOp::Neg, y);
                b.bin(BinOp::Add, x, n)
            }),
            ("(-x)+y", |b, x, y| {
                let n = b.un(UnOp::Neg, x);
                b.bin(BinOp::Add, n, y)
            }),
            ("x*(-1)", |b, x, _| {
                let m = b.c(-1.0);
                b.bin(BinOp::Mul, x, m)
            }),
            ("x/(-1)", |b, x, _| {
                let m = b.c(-1.0);
                b.bin(BinOp::Div, x, m)
            }),
            ("x/4", |b, x, _| {
                let c = b.c(4.0);
                b.bin(BinOp::Div, x, c)
            }),
            ("x/(-0.5)", |b, x, _| {
                let c = b.c(-0.5);
                b.bin(BinOp::Div, x, c)
            }),
            ("fabs(-x)", |b, x, _| {
                let n = b.un(UnOp::Neg, x);
                b.un(UnOp::Fabs, n)
            }),
            ("fabs(fabs(x))", |b, x, _| {
                let n = b.un(UnOp::Fabs, x);
                b.un(UnOp::Fabs, n)
            }),
        ];
        for (name, make) in cases {
            let (before, after, exact, changed) = check_changed(Identities::Exact, make);
            // x*(-1) -> -x keeps one operation, but a cheaper one.
            assert!(
                changed && after <= before,
                "{name}: {before} -> {after} ops"
            );
            // x/c -> x*(1/c) too: a multiplication instead of a division.
            assert!(
                after < before || name.contains("(-1)") || name.starts_with("x/"),
                "{name}"
            );
            assert!(exact, "{name} changed a value");
        }
    }

    #[test]
    fn canonicalizing_rewrites_keep_every_value() {
        type Make = fn(&mut B, Id, Id) -> Id;
        let cases: &[(&str, Make)] = &[
            ("sq", |b, x, _| b.un(UnOp::Sq, x)),
            ("twice", |b, x, _| b.un(UnOp::Twice, x)),
            ("inv", |b, x, _| b.un(UnOp::Inv, x)),
        ];
        for (name, make) in cases {
            let (_, _, exact) = check(Identities::Exact, make);
            assert!(exact, "{name} changed a value");
        }
    }

    #[test]
    fn inexact_rewrites_are_not_applied_by_default() {
        type Make = fn(&mut B, Id, Id) -> Id;
        // Each of these would change a value for some input (-0, inf or NaN).
        let cases: &[(&str, Make)] = &[
            ("x+0", |b, x, _| {
                let z = b.c(0.0);
                b.bin(BinOp::Add, x, z)
            }),
            ("0-x", |b, x, _| {
                let z = b.c(0.0);
                b.bin(BinOp::Sub, z, x)
            }),
            ("x*0", |b, x, _| {
                let z = b.c(0.0);
                b.bin(BinOp::Mul, x, z)
            }),
            ("x-x", |b, x, _| b.bin(BinOp::Sub, x, x)),
            // 1/3 is not exact: x/3 stays a division.
            ("x/3", |b, x, _| {
                let c = b.c(3.0);
                b.bin(BinOp::Div, x, c)
            }),
            // 2^-1030 is subnormal: its reciprocal would overflow.
            ("x/2^-1030", |b, x, _| {
                let c = b.c(f64::from_bits(1u64 << 45));
                b.bin(BinOp::Div, x, c)
            }),
            ("-(x-y)", |b, x, y| {
                let d = b.bin(BinOp::Sub, x, y);
                b.un(UnOp::Neg, d)
            }),
        ];
        for (name, make) in cases {
            let (before, after, exact) = check(Identities::Exact, make);
            assert_eq!(before, after, "{name} was rewritten");
            assert!(exact, "{name}");
        }
        // And x+0 really is inexact, which is why: the relaxed level removes it.
        let (_, after, exact) = check(Identities::Relaxed, |b, x, _| {
            let z = b.c(0.0);
            b.bin(BinOp::Add, x, z)
        });
        assert_eq!(after, 0);
        assert!(!exact, "x+0 -> x differs at x = -0");
    }

    #[test]
    fn relaxed_turns_small_constant_powers_into_products() {
        let mut b = B::default();
        let x = b.input(0);
        let three = b.c(3.0);
        let p = b.bin(BinOp::ConstPow, x, three);
        let f = b.finish(1, &[p]);
        let exact = optimize(&f, &PassOptions::default());
        assert_eq!(
            exact.graph.nodes().iter().filter(|n| n.is_call()).count(),
            1
        );
        let relaxed = optimize(
            &f,
            &PassOptions {
                identities: Identities::Relaxed,
                ..PassOptions::default()
            },
        );
        assert_eq!(
            relaxed.graph.nodes().iter().filter(|n| n.is_call()).count(),
            0
        );
        assert_eq!(relaxed.graph.op_count(), 2);
        let v = eval(&relaxed, &[1.1], &[]).unwrap()[0][0];
        assert!((v - 1.331).abs() < 1e-15);
    }

    #[test]
    fn none_changes_nothing() {
        let (before, after, _) = check(Identities::None, |b, x, _| {
            let one = b.c(1.0);
            b.bin(BinOp::Mul, x, one)
        });
        assert_eq!(before, after);
    }
}
