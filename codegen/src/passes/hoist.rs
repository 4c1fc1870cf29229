//! Parameter hoisting.
//!
//! A node that depends on no state input (only on parameters and constants) has the same
//! value at every control step. All such nodes of all functions go into one shared graph,
//! the *prelude*, hash-consed across functions, which the generated `Model::new` computes once
//! when the parameters are set. Those that a per-step node or an output reads (the frontier)
//! are stored in *slots*, the fields of the generated `Hoisted` struct; the per-step graph of
//! each function reads them as [`Node::Hoisted`] leaves. Parameters and constants themselves
//! are not stored: the per-step code reads `self.params.<name>` and literals.
//!
//! So the per-step graphs touch only state-dependent operations.

use std::collections::HashMap;

use crate::ir::{Function, Graph, Id, Node, Slot};
use crate::passes::{dce, with_outputs, HashCons};

/// The result of hoisting a set of functions.
#[derive(Clone, PartialEq, Debug)]
pub struct Hoisted {
    /// The parameter-only nodes of all functions (leaves: constants and parameters).
    pub prelude: Graph,
    /// The stored values: slot `k` holds prelude node `slots[k]`. In prelude order.
    pub slots: Vec<Id>,
    /// Per function, its per-step graph: state-dependent operations only, with leaves
    /// [`Node::Input`], [`Node::Param`], [`Node::Const`] and [`Node::Hoisted`].
    pub functions: Vec<Function>,
}

/// What a node of a function is, as hoisting sees it.
#[derive(Clone, Copy)]
enum Seen {
    /// Parameter-only: this node of the shared parameter-only graph.
    Param(Id),
    /// State-dependent: this node of the function's per-step graph.
    Step(Id),
}

/// The slots handed out so far, in the order first read: a parameter-only operation gets one
/// the first time a per-step node or an output reads it.
#[derive(Default)]
struct Slots {
    of: HashMap<Id, Slot>,
    node: Vec<Id>,
}

impl Slots {
    fn get(&mut self, p: Id) -> Slot {
        let node = &mut self.node;
        *self.of.entry(p).or_insert_with(|| {
            node.push(p);
            Slot::new(node.len() - 1)
        })
    }
}

/// Parameter-only node `p` as the per-step graph reads it: a parameter or constant directly,
/// an operation through its slot.
fn read(pre: &HashCons, hc: &mut HashCons, slots: &mut Slots, p: Id) -> Id {
    let n = pre.graph[p];
    if n.is_leaf() {
        hc.add(n)
    } else {
        hc.add(Node::Hoisted(slots.get(p)))
    }
}

/// Hoists the parameter-only nodes out of `functions`.
pub fn run(functions: &[Function]) -> Hoisted {
    let mut pre = HashCons::default();
    let mut slots = Slots::default();
    let mut steps = Vec::with_capacity(functions.len());
    for f in functions {
        let mut hc = HashCons::default();
        let mut seen: Vec<Seen> = Vec::with_capacity(f.graph.len());
        for n in f.graph.nodes() {
            // Children are earlier, so already seen.
            let s = match *n {
                Node::Input(_) | Node::Hoisted(_) => Seen::Step(hc.add(*n)),
                Node::Const(_) | Node::Param(_) => Seen::Param(pre.add(*n)),
                Node::Unary(op, a) => match seen[a.index()] {
                    Seen::Param(a) => Seen::Param(pre.add(Node::Unary(op, a))),
                    Seen::Step(a) => Seen::Step(hc.add(Node::Unary(op, a))),
                },
                Node::Binary(op, a, b) => match (seen[a.index()], seen[b.index()]) {
                    (Seen::Param(a), Seen::Param(b)) => {
                        Seen::Param(pre.add(Node::Binary(op, a, b)))
                    }
                    (a, b) => {
                        let mut step = |s| match s {
                            Seen::Step(s) => s,
                            Seen::Param(p) => read(&pre, &mut hc, &mut slots, p),
                        };
                        let (a, b) = (step(a), step(b));
                        Seen::Step(hc.add(Node::Binary(op, a, b)))
                    }
                },
            };
            seen.push(s);
        }
        let outputs = f
            .outputs
            .iter()
            .map(|o| {
                o.nodes
                    .iter()
                    .map(|id| match seen[id.index()] {
                        Seen::Step(s) => s,
                        Seen::Param(p) => read(&pre, &mut hc, &mut slots, p),
                    })
                    .collect()
            })
            .collect();
        steps.push(with_outputs(f, hc.graph, outputs));
    }

    // Keep only the parameter-only nodes the slots need, in their order, and renumber the
    // slots in that (prelude) order.
    let live = dce::live(&pre.graph, slots.node.iter().copied());
    let mut prelude = Graph::new();
    let mut remap: Vec<Option<Id>> = vec![None; pre.graph.len()];
    // (slot as handed out, its prelude node), in prelude order: one per slot, since every
    // slot's node is live and visited once.
    let mut stored: Vec<(Slot, Id)> = Vec::with_capacity(slots.node.len());
    for (id, n) in pre.graph.iter() {
        if live[id.index()] {
            // A live node's children are live, hence already mapped.
            let node = n.map_children(|c| remap[c.index()].unwrap_or(c));
            let q = prelude.push_trusted(node);
            remap[id.index()] = Some(q);
            if let Some(&k) = slots.of.get(&id) {
                stored.push((k, q));
            }
        }
    }
    debug_assert_eq!(stored.len(), slots.node.len());
    let mut renumber: Vec<(Slot, Slot)> = stored
        .iter()
        .enumerate()
        .map(|(new, &(old, _))| (old, Slot::new(new)))
        .collect();
    renumber.sort_unstable();
    // `renumber[old]` is now (old, new).
    let functions = steps
        .into_iter()
        .map(|mut f| {
            // One node for one node, so the ids (and the outputs) stay.
            let mut g = Graph::new();
            for n in f.graph.nodes() {
                g.push_trusted(match *n {
                    Node::Hoisted(old) => Node::Hoisted(renumber[old.index()].1),
                    other => other,
                });
            }
            f.graph = g;
            f
        })
        .collect();

    Hoisted {
        prelude,
        slots: stored.into_iter().map(|(_, q)| q).collect(),
        functions,
    }
}

#[cfg(test)]
mod tests {
    use super::run;
    use crate::ir::{BinOp, Node, ParamId, Slot, UnOp};
    use crate::passes::testutil::B;

    #[test]
    fn parameter_only_operations_leave_the_per_step_graph() {
        // f = (k / (l + l)) * cos(x) + k
        let mut b = B::default();
        let x = b.input(0);
        let k = b.param(0);
        let l = b.param(1);
        let ll = b.bin(BinOp::Add, l, l);
        let q = b.bin(BinOp::Div, k, ll);
        let c = b.un(UnOp::Cos, x);
        let m = b.bin(BinOp::Mul, q, c);
        let s = b.bin(BinOp::Add, m, k);
        let f = b.finish(1, &[s]);
        let h = run(&[f]);
        assert_eq!(h.slots.len(), 1, "only k/(l+l) is stored");
        assert_eq!(h.prelude.op_count(), 2);
        let step = &h.functions[0];
        assert_eq!(step.graph.op_count(), 3, "cos, mul, add");
        assert!(step.graph.nodes().contains(&Node::Hoisted(Slot::new(0))));
        assert!(
            step.graph.nodes().contains(&Node::Param(ParamId::new(0))),
            "k is read directly"
        );
    }

    #[test]
    fn hoisted_values_are_shared_across_functions() {
        let make = |extra: bool| {
            let mut b = B::default();
            let x = b.input(0);
            let k = b.param(0);
            let l = b.param(1);
            let kl = b.bin(BinOp::Mul, l, k);
            let y = b.bin(BinOp::Mul, kl, x);
            if extra {
                let s = b.un(UnOp::Sqrt, kl);
                let z = b.bin(BinOp::Add, y, s);
                b.finish(1, &[z])
            } else {
                b.finish(1, &[y])
            }
        };
        let h = run(&[make(false), make(true)]);
        // l*k once, and sqrt(l*k): two slots, two prelude operations.
        assert_eq!(h.slots.len(), 2);
        assert_eq!(h.prelude.op_count(), 2);
    }

    #[test]
    fn slots_are_numbered_in_prelude_order_not_in_the_order_read() {
        // kl = k*l comes first in the prelude, but x*(k+l) reads k+l first.
        let mut b = B::default();
        let k = b.param(0);
        let l = b.param(1);
        let kl = b.bin(BinOp::Mul, k, l);
        let ks = b.bin(BinOp::Add, k, l);
        let x = b.input(0);
        let s1 = b.bin(BinOp::Mul, x, ks);
        let s2 = b.bin(BinOp::Sub, x, kl);
        let f = b.finish(1, &[s1, s2]);
        let h = run(&[f]);
        assert_eq!(h.slots.len(), 2);
        assert!(h.slots[0] < h.slots[1], "slots in prelude order");
        assert!(matches!(
            h.prelude[h.slots[0]],
            Node::Binary(BinOp::Mul, _, _)
        ));
        assert!(matches!(
            h.prelude[h.slots[1]],
            Node::Binary(BinOp::Add, _, _)
        ));
        // The per-step graph reads the renumbered slots: x * h1, x - h0.
        let step = &h.functions[0];
        let [a, b] = [step.outputs[0].nodes[0], step.outputs[0].nodes[1]];
        let Node::Binary(BinOp::Mul, _, ha) = step.graph[a] else {
            panic!("{:?}", step.graph[a])
        };
        let Node::Binary(BinOp::Sub, _, hb) = step.graph[b] else {
            panic!("{:?}", step.graph[b])
        };
        assert_eq!(step.graph[ha], Node::Hoisted(Slot::new(1)));
        assert_eq!(step.graph[hb], Node::Hoisted(Slot::new(0)));
    }

    #[test]
    fn a_state_free_function_is_all_hoisted() {
        let mut b = B::default();
        let k = b.param(0);
        let l = b.param(1);
        let kl = b.bin(BinOp::Mul, k, l);
        let three = b.c(3.0);
        let f = b.finish(0, &[kl, three, k]);
        let h = run(&[f]);
        let step = &h.functions[0];
        assert_eq!(step.graph.op_count(), 0);
        assert_eq!(h.slots.len(), 1);
    }
}
