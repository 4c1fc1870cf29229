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

use crate::ir::{Function, Graph, Id, Node};
use crate::passes::{dce, with_graph, HashCons};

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

/// Hoists the parameter-only nodes out of `functions`.
pub fn run(functions: &[Function]) -> Hoisted {
    let mut pre = HashCons::default();
    // Per function: for each node, Some(prelude id) if parameter-only.
    let mut pre_ids: Vec<Vec<Option<Id>>> = Vec::with_capacity(functions.len());
    let mut frontier: Vec<Id> = Vec::new();
    for f in functions {
        let mut ids: Vec<Option<Id>> = Vec::with_capacity(f.graph.len());
        for n in f.graph.nodes() {
            let p = match *n {
                Node::Input(_) | Node::Hoisted(_) => None,
                Node::Const(_) | Node::Param(_) => Some(pre.add(*n)),
                Node::Unary(op, a) => ids[a.index()].map(|a| pre.add(Node::Unary(op, a))),
                Node::Binary(op, a, b) => match (ids[a.index()], ids[b.index()]) {
                    (Some(a), Some(b)) => Some(pre.add(Node::Binary(op, a, b))),
                    _ => None,
                },
            };
            ids.push(p);
        }
        // The frontier: parameter-only operations read by a state-dependent node or an output.
        let mut reads = |id: Id| {
            if let Some(p) = ids[id.index()] {
                if !pre.graph[p].is_leaf() {
                    frontier.push(p);
                }
            }
        };
        for (i, n) in f.graph.nodes().iter().enumerate() {
            if ids[i].is_none() {
                n.children().for_each(&mut reads);
            }
        }
        f.outputs
            .iter()
            .flat_map(|o| o.nodes.iter().copied())
            .for_each(&mut reads);
        pre_ids.push(ids);
    }

    // Keep only the prelude nodes the frontier needs, and number the slots in prelude order.
    let live = dce::live(&pre.graph, frontier.iter().copied());
    let mut prelude = Graph::new();
    let mut remap: Vec<Option<Id>> = vec![None; pre.graph.len()];
    for (id, n) in pre.graph.iter() {
        if live[id.index()] {
            let node = n.map_children(|c| remap[c.index()].unwrap_or(c));
            remap[id.index()] = Some(prelude.push_trusted(node));
        }
    }
    let mut slots: Vec<Id> = frontier.iter().filter_map(|p| remap[p.index()]).collect();
    slots.sort_unstable();
    slots.dedup();
    let slot_of: HashMap<Id, u32> = slots
        .iter()
        .enumerate()
        .map(|(k, &p)| (p, k as u32))
        .collect();

    // The per-step graphs.
    let mut steps = Vec::with_capacity(functions.len());
    for (f, ids) in functions.iter().zip(&pre_ids) {
        let mut hc = HashCons::default();
        let mut map: Vec<Option<Id>> = vec![None; f.graph.len()];
        // A parameter-only node as seen from the per-step graph: a leaf.
        let leaf = |hc: &mut HashCons, p: Id| -> Id {
            let n = &pre.graph[p];
            if n.is_leaf() {
                hc.add(*n)
            } else {
                let k = remap[p.index()]
                    .and_then(|q| slot_of.get(&q))
                    .copied()
                    .unwrap_or(u32::MAX);
                hc.add(Node::Hoisted(k))
            }
        };
        for (i, n) in f.graph.nodes().iter().enumerate() {
            if ids[i].is_some() {
                continue;
            }
            let node = match *n {
                Node::Input(_) | Node::Hoisted(_) => *n,
                _ => n.map_children(|c| match (map[c.index()], ids[c.index()]) {
                    (Some(s), _) => s,
                    (None, Some(p)) => {
                        let s = leaf(&mut hc, p);
                        map[c.index()] = Some(s);
                        s
                    }
                    // Unreachable: a child is either state-dependent or parameter-only.
                    (None, None) => c,
                }),
            };
            map[i] = Some(hc.add(node));
        }
        for o in &f.outputs {
            for &id in &o.nodes {
                if map[id.index()].is_none() {
                    if let Some(p) = ids[id.index()] {
                        map[id.index()] = Some(leaf(&mut hc, p));
                    }
                }
            }
        }
        steps.push(with_graph(f, hc.graph, |id| map[id.index()].unwrap_or(id)));
    }

    Hoisted {
        prelude,
        slots,
        functions: steps,
    }
}

#[cfg(test)]
mod tests {
    use super::run;
    use crate::ir::{BinOp, Node, UnOp};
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
        assert!(step.graph.nodes().contains(&Node::Hoisted(0)));
        assert!(
            step.graph.nodes().contains(&Node::Param(0)),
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
