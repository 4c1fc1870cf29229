//! Graph-to-graph passes. Each one is small, preserves every output's value bit for bit
//! (unless [`Identities::Relaxed`] is asked for), and is tested on its own.
//!
//! | pass | what |
//! |---|---|
//! | [`cse`] | common subexpressions, by hash-consing |
//! | [`fold`] | constant folding |
//! | [`identities`] | algebraic identities exact in IEEE arithmetic |
//! | [`dce`] | dead-code elimination |
//! | [`recip`] | shared and parameter divisors as reciprocals: **not** exact, off unless asked for |
//! | [`hoist`] | parameter-only nodes computed once, when the parameters are set |

use std::collections::HashMap;

use crate::ir::{Function, Graph, Id, Node};

pub mod cse;
pub mod dce;
pub mod fold;
pub mod hoist;
pub mod identities;
pub mod recip;

pub use identities::Identities;

/// Which passes [`optimize`] runs.
#[derive(Clone, Copy, PartialEq, Eq, Debug)]
pub struct PassOptions {
    /// Common-subexpression elimination.
    pub cse: bool,
    /// Constant folding.
    pub fold: bool,
    /// Algebraic identities.
    pub identities: Identities,
    /// Dead-code elimination.
    pub dce: bool,
    /// [`recip`]: `a/d` as `a*(1/d)` for shared and parameter-only divisors. Not exact (one
    /// or two units in the last place), so off by default.
    pub reciprocals: bool,
}

impl Default for PassOptions {
    fn default() -> Self {
        PassOptions {
            cse: true,
            fold: true,
            identities: Identities::Exact,
            dce: true,
            reciprocals: false,
        }
    }
}

impl PassOptions {
    /// No pass at all (the graph as the JSON gave it; hoisting still happens in emission).
    pub const NONE: PassOptions = PassOptions {
        cse: false,
        fold: false,
        identities: Identities::None,
        dce: false,
        reciprocals: false,
    };
}

/// Runs the enabled passes to a fixed point (at most eight rounds):
/// identities, reciprocals, folding, CSE, DCE.
pub fn optimize(f: &Function, opts: &PassOptions) -> Function {
    let mut cur = f.clone();
    for _ in 0..8 {
        let before = (cur.graph.len(), cur.graph.op_count());
        if opts.identities != Identities::None {
            cur = identities::run(&cur, opts.identities);
        }
        if opts.reciprocals {
            cur = recip::run(&cur);
        }
        if opts.fold {
            cur = fold::run(&cur);
        }
        if opts.cse {
            cur = cse::run(&cur);
        }
        if opts.dce {
            cur = dce::run(&cur);
        }
        if (cur.graph.len(), cur.graph.op_count()) == before {
            break;
        }
    }
    cur
}

/// A graph under construction that reuses an equal node instead of adding it again.
#[derive(Default)]
pub(crate) struct HashCons {
    pub(crate) graph: Graph,
    memo: HashMap<Node, Id>,
}

impl HashCons {
    /// Adds `node`, or returns the id of an equal node already there. The arguments of a
    /// commutative op are put in id order first (exact: see [`crate::ir::BinOp::is_commutative`]).
    pub(crate) fn add(&mut self, node: Node) -> Id {
        let node = match node {
            Node::Binary(op, a, b) if op.is_commutative() && b < a => Node::Binary(op, b, a),
            n => n,
        };
        if let Some(&id) = self.memo.get(&node) {
            return id;
        }
        let id = self.graph.push_trusted(node);
        self.memo.insert(node, id);
        id
    }
}

/// Rebuilds `f` node by node: `step` gets the node with its children already mapped to the
/// new graph and returns the new id. Outputs are mapped at the end.
pub(crate) fn rebuild(f: &Function, mut step: impl FnMut(&mut Graph, Node) -> Id) -> Function {
    let mut graph = Graph::new();
    let mut map: Vec<Id> = Vec::with_capacity(f.graph.len());
    for n in f.graph.nodes() {
        // Children are earlier, so already mapped.
        let node = n.map_children(|c| map[c.index()]);
        let id = step(&mut graph, node);
        map.push(id);
    }
    with_graph(f, graph, |id| map[id.index()])
}

/// `f` with a new graph and its outputs mapped by `map`.
pub(crate) fn with_graph(f: &Function, graph: Graph, map: impl Fn(Id) -> Id) -> Function {
    let nodes = f
        .outputs
        .iter()
        .map(|o| o.nodes.iter().map(|&id| map(id)).collect())
        .collect();
    with_outputs(f, graph, nodes)
}

/// `f` with a new graph, and `nodes[k]` as the nodes of its output `k`.
pub(crate) fn with_outputs(f: &Function, graph: Graph, nodes: Vec<Vec<Id>>) -> Function {
    let outputs = f
        .outputs
        .iter()
        .zip(nodes)
        .map(|(o, nodes)| crate::ir::Output {
            name: o.name.clone(),
            rows: o.rows,
            cols: o.cols,
            nodes,
            unit: o.unit.clone(),
        })
        .collect();
    Function {
        name: f.name.clone(),
        doc: f.doc.clone(),
        equation: f.equation.clone(),
        role: f.role,
        identically_zero: f.identically_zero,
        covers: f.covers.clone(),
        sha256: f.sha256.clone(),
        inputs: f.inputs.clone(),
        outputs,
        graph,
        json_index: f.json_index,
        json_nodes: f.json_nodes,
    }
}

/// Helpers for the passes' unit tests.
#[cfg(test)]
pub(crate) mod testutil {
    use crate::ir::{
        BinOp, Const, Function, Graph, Id, InputId, Node, Output, ParamId, Role, UnOp,
    };

    /// A builder of small test functions; inputs are model inputs 0, 1, …; params 0, 1, ….
    #[derive(Default)]
    pub struct B {
        pub g: Graph,
    }

    impl B {
        pub fn input(&mut self, i: usize) -> Id {
            self.g.push(Node::Input(InputId::new(i))).unwrap()
        }
        pub fn param(&mut self, p: usize) -> Id {
            self.g.push(Node::Param(ParamId::new(p))).unwrap()
        }
        pub fn c(&mut self, v: f64) -> Id {
            self.g.push(Node::Const(Const::new(v))).unwrap()
        }
        pub fn un(&mut self, op: UnOp, a: Id) -> Id {
            self.g.push(Node::Unary(op, a)).unwrap()
        }
        pub fn bin(&mut self, op: BinOp, a: Id, b: Id) -> Id {
            self.g.push(Node::Binary(op, a, b)).unwrap()
        }
        /// A function with `n_inputs` inputs and one 1×k output of `outs`.
        pub fn finish(self, n_inputs: usize, outs: &[Id]) -> Function {
            Function {
                name: "f".into(),
                doc: String::new(),
                equation: String::new(),
                role: Role::Model,
                identically_zero: None,
                covers: Vec::new(),
                sha256: None,
                inputs: (0..n_inputs).map(InputId::new).collect(),
                outputs: vec![Output {
                    name: "out".into(),
                    rows: 1,
                    cols: outs.len() as u32,
                    nodes: outs.to_vec(),
                    unit: None,
                }],
                json_nodes: self.g.len(),
                graph: self.g,
                json_index: 0,
            }
        }
    }

    /// Bitwise equality, NaN equal to NaN.
    pub fn same(a: f64, b: f64) -> bool {
        a.to_bits() == b.to_bits() || (a.is_nan() && b.is_nan())
    }

    /// Values worth trying: signed zeros, infinities, NaN, ordinary numbers.
    pub const SPECIAL: [f64; 12] = [
        0.0,
        -0.0,
        1.0,
        -1.0,
        0.5,
        -2.5,
        1e-310,
        1e300,
        f64::INFINITY,
        f64::NEG_INFINITY,
        f64::NAN,
        3.0,
    ];
}
