//! Dead-code elimination: keeps only the nodes that some output needs, in their order.

use crate::ir::{Function, Graph, Id};
use crate::passes::with_graph;

/// Runs DCE on `f`.
pub fn run(f: &Function) -> Function {
    let live = live(
        &f.graph,
        f.outputs.iter().flat_map(|o| o.nodes.iter().copied()),
    );
    let mut graph = Graph::new();
    let mut map: Vec<Option<Id>> = vec![None; f.graph.len()];
    for (id, n) in f.graph.iter() {
        if live[id.index()] {
            // A live node's children are live, hence already mapped.
            let node = n.map_children(|c| map[c.index()].unwrap_or(c));
            map[id.index()] = Some(graph.push_trusted(node));
        }
    }
    with_graph(f, graph, |id| map[id.index()].unwrap_or(id))
}

/// The nodes of `graph` that `roots` need, in their order, and the roots' ids in the new
/// graph (same order as `roots`).
pub fn extract(graph: &Graph, roots: &[Id]) -> (Graph, Vec<Id>) {
    let live = live(graph, roots.iter().copied());
    let mut out = Graph::new();
    let mut map: Vec<Option<Id>> = vec![None; graph.len()];
    for (id, n) in graph.iter() {
        if live[id.index()] {
            // A live node's children are live, hence already mapped.
            let node = n.map_children(|c| map[c.index()].unwrap_or(c));
            map[id.index()] = Some(out.push_trusted(node));
        }
    }
    // Roots are live, hence mapped.
    let roots = roots
        .iter()
        .map(|r| map.get(r.index()).copied().flatten().unwrap_or(*r))
        .collect();
    (out, roots)
}

/// Marks the nodes reachable from `roots`.
pub fn live(graph: &Graph, roots: impl IntoIterator<Item = Id>) -> Vec<bool> {
    let mut live = vec![false; graph.len()];
    for r in roots {
        if let Some(l) = live.get_mut(r.index()) {
            *l = true;
        }
    }
    // Parents come after children: one backward sweep marks everything.
    for (i, n) in graph.nodes().iter().enumerate().rev() {
        if live[i] {
            for c in n.children() {
                live[c.index()] = true;
            }
        }
    }
    live
}

#[cfg(test)]
mod tests {
    use super::run;
    use crate::ir::{BinOp, Node, UnOp};
    use crate::passes::testutil::B;

    #[test]
    fn removes_what_no_output_needs() {
        let mut b = B::default();
        let x = b.input(0);
        let _dead = b.un(UnOp::Sin, x);
        let y = b.input(1);
        let s = b.bin(BinOp::Add, x, y);
        let _dead2 = b.bin(BinOp::Mul, s, s);
        let f = b.finish(2, &[s]);
        let g = run(&f);
        assert_eq!(g.graph.len(), 3);
        assert!(matches!(
            g.graph[g.outputs[0].nodes[0]],
            Node::Binary(BinOp::Add, _, _)
        ));
    }
}
