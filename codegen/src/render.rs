//! A readable infix rendering of a function, for review against the paper.
//!
//! Every node used more than once becomes a temporary (`t0 = t1 * t2`); a node used once, and
//! a math function of a leaf (`cos(theta)`) however often it is used, is written inline
//! (`k * cos(theta)`). Parentheses follow the evaluation order exactly: the
//! right operand of `-`, `/`, and also of `+`, `*`, is parenthesized when it is itself a sum
//! or a product, because floating-point `a + (b + c)` is not `(a + b) + c`.
//!
//! ```text
//! M_d(x, theta)  [Table II step 2]
//!   t0 = cos(theta) * cos(theta)
//!   t1 = k / (l + l) * t0
//!   M_d = [k * cos(theta), t1; t1, k / (3.0 * (l * l)) * (cos(theta) * t0)]
//! ```

use std::fmt::Write as _;

use crate::ir::{BinOp, Function, Graph, Id, Model, Node, UnOp};
use crate::Program;

/// Expressions longer than this become temporaries anyway.
const MAX_INLINE: usize = 120;

#[derive(Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
enum Prec {
    Cmp = 0,
    Add = 1,
    Mul = 2,
    Neg = 3,
    Atom = 4,
}

struct Expr {
    text: String,
    prec: Prec,
}

fn leaf_text(model: &Model, n: &Node) -> String {
    match *n {
        Node::Const(c) => format!("{:?}", c.value()),
        Node::Input(i) => model.input(i).name.clone(),
        Node::Param(p) => model.param(p).name.clone(),
        Node::Hoisted(h) => h.to_string(),
        _ => String::new(),
    }
}

/// Wraps `e` in parentheses if its precedence is below `min`.
fn wrap(e: &Expr, min: Prec) -> String {
    if e.prec < min {
        format!("({})", e.text)
    } else {
        e.text.clone()
    }
}

fn op_expr(n: &Node, exprs: &[Expr]) -> Expr {
    let e = |id: Id| &exprs[id.index()];
    match *n {
        Node::Unary(op, a) => {
            let a = e(a);
            match op {
                UnOp::Neg => Expr {
                    text: format!("-{}", wrap(a, Prec::Atom)),
                    prec: Prec::Neg,
                },
                UnOp::Sq => Expr {
                    text: format!("sq({})", a.text),
                    prec: Prec::Atom,
                },
                UnOp::Twice => Expr {
                    text: format!("2 * {}", wrap(a, Prec::Atom)),
                    prec: Prec::Mul,
                },
                UnOp::Inv => Expr {
                    text: format!("1 / {}", wrap(a, Prec::Atom)),
                    prec: Prec::Mul,
                },
                op => Expr {
                    text: format!("{}({})", op.name(), a.text),
                    prec: Prec::Atom,
                },
            }
        }
        Node::Binary(op, a, b) => {
            let (a, b) = (e(a), e(b));
            let infix = |sym: &str, p: Prec| {
                let mut rhs = wrap(b, next(p));
                if rhs.starts_with('-') {
                    rhs = format!("({rhs})");
                }
                Expr {
                    text: format!("{} {sym} {rhs}", wrap(a, p)),
                    prec: p,
                }
            };
            match op {
                BinOp::Add => infix("+", Prec::Add),
                BinOp::Sub => infix("-", Prec::Add),
                BinOp::Mul => infix("*", Prec::Mul),
                BinOp::Div => infix("/", Prec::Mul),
                BinOp::Lt => infix("<", Prec::Cmp),
                BinOp::Le => infix("<=", Prec::Cmp),
                BinOp::Eq => infix("==", Prec::Cmp),
                BinOp::Ne => infix("!=", Prec::Cmp),
                BinOp::Pow | BinOp::ConstPow => Expr {
                    text: format!("pow({}, {})", a.text, b.text),
                    prec: Prec::Atom,
                },
                op => Expr {
                    text: format!("{}({}, {})", op.name(), a.text, b.text),
                    prec: Prec::Atom,
                },
            }
        }
        _ => Expr {
            text: String::new(),
            prec: Prec::Atom,
        },
    }
}

/// The precedence a right operand needs to go without parentheses.
fn next(p: Prec) -> Prec {
    match p {
        Prec::Cmp => Prec::Add,
        Prec::Add => Prec::Mul,
        Prec::Mul | Prec::Neg | Prec::Atom => Prec::Atom,
    }
}

/// Renders `graph` with `roots`: returns the temporary lines and the root expressions.
fn render_graph(
    model: &Model,
    graph: &Graph,
    roots: &[Id],
    temp_prefix: &str,
) -> (Vec<String>, Vec<String>) {
    let mut uses = graph.use_counts();
    for r in roots {
        if let Some(u) = uses.get_mut(r.index()) {
            *u = u.saturating_add(1);
        }
    }
    let live = crate::passes::dce::live(graph, roots.iter().copied());
    let mut exprs: Vec<Expr> = Vec::with_capacity(graph.len());
    let mut lines = Vec::new();
    let mut next_temp = 0usize;
    for (id, n) in graph.iter() {
        let i = id.index();
        if n.is_leaf() {
            let text = leaf_text(model, n);
            let prec = if text.starts_with('-') {
                Prec::Neg
            } else {
                Prec::Atom
            };
            exprs.push(Expr { text, prec });
            continue;
        }
        let e = op_expr(n, &exprs);
        // A math function of a leaf (`cos(theta)`) reads as well as a name: always inline.
        let call_of_leaf = match *n {
            Node::Unary(op, a) => op.is_call() && graph[a].is_leaf(),
            _ => false,
        };
        if live[i] && !call_of_leaf && (uses[i] >= 2 || e.text.len() > MAX_INLINE) {
            let name = format!("{temp_prefix}{next_temp}");
            next_temp += 1;
            lines.push(format!("{name} = {}", e.text));
            exprs.push(Expr {
                text: name,
                prec: Prec::Atom,
            });
        } else {
            exprs.push(e);
        }
    }
    let roots = roots
        .iter()
        .map(|r| {
            exprs
                .get(r.index())
                .map_or_else(String::new, |e| e.text.clone())
        })
        .collect();
    (lines, roots)
}

fn signature(model: &Model, f: &Function) -> String {
    let inputs: Vec<&str> = f
        .inputs
        .iter()
        .map(|&g| model.input(g).name.as_str())
        .collect();
    format!("{}({})  [{}]", f.name, inputs.join(", "), f.equation)
}

fn matrix(rows: u32, cols: u32, entries: &[String]) -> String {
    if rows == 1 && cols == 1 {
        return entries.first().cloned().unwrap_or_default();
    }
    let mut s = String::from("[");
    for (k, e) in entries.iter().enumerate() {
        if k > 0 {
            s.push_str(if cols > 0 && k % cols as usize == 0 {
                "; "
            } else {
                ", "
            });
        }
        s.push_str(e);
    }
    s.push(']');
    s
}

/// The infix rendering of `f` (a function of `model`, before or after passes), with
/// temporaries `t0, t1, …` for shared subexpressions. Matrices are written `[a, b; c, d]`
/// (rows separated by `;`).
pub fn render(model: &Model, f: &Function) -> String {
    let roots: Vec<Id> = f
        .outputs
        .iter()
        .flat_map(|o| o.nodes.iter().copied())
        .collect();
    let (lines, exprs) = render_graph(model, &f.graph, &roots, "t");
    let mut out = signature(model, f);
    out.push('\n');
    for l in &lines {
        let _ = writeln!(out, "  {l}");
    }
    let mut k = 0usize;
    for o in &f.outputs {
        let n = o.nodes.len();
        let entries = exprs.get(k..k + n).unwrap_or(&[]);
        k += n;
        let _ = writeln!(out, "  {} = {}", o.name, matrix(o.rows, o.cols, entries));
    }
    out
}

/// The infix rendering of the hoisted form of `program`: the parameter-only values `h0, h1, …`
/// (temporaries `p0, p1, …`), then each per-step function (temporaries `t0, …`).
pub fn render_program(program: &Program) -> String {
    let mut out = String::from("hoisted (computed once, when the parameters are set)\n");
    let (lines, exprs) = render_graph(&program.model, &program.prelude, &program.hoisted, "p");
    for l in &lines {
        let _ = writeln!(out, "  {l}");
    }
    for (k, e) in exprs.iter().enumerate() {
        let _ = writeln!(out, "  h{k} = {e}");
    }
    for f in &program.functions {
        out.push('\n');
        out.push_str(&render(&program.model, f));
    }
    out
}

/// One line per hoisted value: its expression in parameters and earlier hoisted values
/// (used for the doc comments of the generated `Hoisted` fields).
pub(crate) fn hoisted_docs(program: &Program) -> Vec<String> {
    let g = &program.prelude;
    let slot_of: std::collections::HashMap<Id, usize> = program
        .hoisted
        .iter()
        .enumerate()
        .map(|(k, &id)| (id, k))
        .collect();
    // Inline text of each node, as seen from a parent: slots print as their name.
    let mut inner: Vec<Expr> = Vec::with_capacity(g.len());
    let mut own: Vec<String> = Vec::with_capacity(g.len());
    for (id, n) in g.iter() {
        let e = if n.is_leaf() {
            let text = leaf_text(&program.model, n);
            let prec = if text.starts_with('-') {
                Prec::Neg
            } else {
                Prec::Atom
            };
            Expr { text, prec }
        } else {
            op_expr(n, &inner)
        };
        own.push(e.text.clone());
        if let Some(k) = slot_of.get(&id) {
            inner.push(Expr {
                text: format!("h{k}"),
                prec: Prec::Atom,
            });
        } else if e.text.len() > MAX_INLINE * 2 {
            inner.push(Expr {
                text: "(…)".into(),
                prec: Prec::Atom,
            });
        } else {
            inner.push(e);
        }
    }
    program
        .hoisted
        .iter()
        .map(|id| own.get(id.index()).cloned().unwrap_or_default())
        .collect()
}
