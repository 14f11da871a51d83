//! Strongly connected components by an iterative Tarjan search: the one SCC
//! decomposition of the crate.
//!
//! The MEC decomposition ([`crate::graph::mec`]) runs one per round on the
//! states still alive, so this is its inner loop; the translator
//! ([`crate::automaton`]) uses it through [`components`] to prune
//! empty-language states, optimise priorities and find the final components
//! of weak automata; the controllers' chains find their bottom SCCs with it. The graph is
//! given in compressed sparse rows ([`Digraph`]) and a mask of the nodes to
//! visit; the search keeps its own call stack of `(node, next edge)` pairs
//! instead of recursing, so its depth is bounded by memory, not by the
//! thread's stack (a chain of 100,000 states would overflow a recursive
//! search). Cost: `O(nodes + edges)` time, four words per node.
//!
//! Reference: R. Tarjan, *Depth-first search and linear graph algorithms*,
//! SIAM J. Computing 1(2), 1972.

/// A directed graph in compressed sparse rows: the successors of node `v` are
/// `targets[offsets[v]..offsets[v + 1]]`.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct Digraph {
    /// Row offsets, `n + 1` of them, starting at 0.
    pub offsets: Vec<usize>,
    /// Edge targets.
    pub targets: Vec<u32>,
}

impl Digraph {
    /// The number of nodes.
    pub fn n_nodes(&self) -> usize {
        self.offsets.len().saturating_sub(1)
    }

    /// The successors of `v`.
    pub fn successors(&self, v: usize) -> &[u32] {
        &self.targets[self.offsets[v]..self.offsets[v + 1]]
    }
}

/// An SCC decomposition.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Sccs {
    /// The component of each node, [`Sccs::NONE`] for nodes left out.
    /// Components are numbered in reverse topological order: an edge from
    /// component `i` to component `j ≠ i` has `j < i`.
    pub component: Vec<u32>,
    /// The number of components.
    pub count: usize,
}

impl Sccs {
    /// The component index of nodes that were not included.
    pub const NONE: u32 = u32::MAX;
}

const UNVISITED: u32 = u32::MAX;

impl Digraph {
    /// The graph of an adjacency list: the successors of `v` are `succ[v]`.
    pub fn from_adjacency(succ: &[Vec<u32>]) -> Digraph {
        let mut offsets = Vec::with_capacity(succ.len() + 1);
        offsets.push(0);
        let mut targets = Vec::with_capacity(succ.iter().map(Vec::len).sum());
        for row in succ {
            targets.extend_from_slice(row);
            offsets.push(targets.len());
        }
        Digraph { offsets, targets }
    }
}

/// The component of every node of the graph with adjacency `succ`,
/// numbered in reverse topological order (a component's successors have
/// smaller numbers).
pub fn components(succ: &[Vec<u32>]) -> Vec<u32> {
    let graph = Digraph::from_adjacency(succ);
    strongly_connected_components(&graph, &vec![true; succ.len()]).component
}

/// The strongly connected components of the subgraph of `graph` induced by
/// the nodes with `include[v]` (edges to excluded nodes are ignored).
pub fn strongly_connected_components(graph: &Digraph, include: &[bool]) -> Sccs {
    let n = graph.n_nodes();
    debug_assert_eq!(include.len(), n);
    let mut index = vec![UNVISITED; n];
    let mut low = vec![0u32; n];
    let mut on_stack = vec![false; n];
    let mut component = vec![Sccs::NONE; n];
    let mut stack: Vec<u32> = Vec::new();
    // The explicit call stack: a node and the position of its next edge.
    let mut calls: Vec<(u32, usize)> = Vec::new();
    let mut counter = 0u32;
    let mut count = 0u32;

    for root in 0..n {
        if !include[root] || index[root] != UNVISITED {
            continue;
        }
        index[root] = counter;
        low[root] = counter;
        counter += 1;
        stack.push(root as u32);
        on_stack[root] = true;
        calls.push((root as u32, graph.offsets[root]));

        while let Some(&mut (v, ref mut pos)) = calls.last_mut() {
            let v = v as usize;
            if *pos < graph.offsets[v + 1] {
                let w = graph.targets[*pos] as usize;
                *pos += 1;
                if !include[w] {
                    continue;
                }
                if index[w] == UNVISITED {
                    index[w] = counter;
                    low[w] = counter;
                    counter += 1;
                    stack.push(w as u32);
                    on_stack[w] = true;
                    calls.push((w as u32, graph.offsets[w]));
                } else if on_stack[w] {
                    low[v] = low[v].min(index[w]);
                }
                continue;
            }
            calls.pop();
            if let Some(&(u, _)) = calls.last() {
                let u = u as usize;
                low[u] = low[u].min(low[v]);
            }
            if low[v] == index[v] {
                loop {
                    let w = stack.pop().expect("v is on the stack") as usize;
                    on_stack[w] = false;
                    component[w] = count;
                    if w == v {
                        break;
                    }
                }
                count += 1;
            }
        }
    }
    Sccs {
        component,
        count: count as usize,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn two_cycles_and_a_bridge() {
        let succ = vec![vec![1], vec![0, 2], vec![3], vec![2], vec![]];
        let c = components(&succ);
        assert_eq!(c[0], c[1]);
        assert_eq!(c[2], c[3]);
        assert_ne!(c[0], c[2]);
        assert!(c[2] < c[0]);
        assert_ne!(c[4], c[0]);
    }
    use petgraph::graph::DiGraph;
    use rand::rngs::StdRng;
    use rand::{Rng, SeedableRng};

    fn digraph(n: usize, edges: &[(u32, u32)]) -> Digraph {
        let mut offsets = vec![0usize; n + 1];
        for &(u, _) in edges {
            offsets[u as usize + 1] += 1;
        }
        for i in 0..n {
            offsets[i + 1] += offsets[i];
        }
        let mut fill = offsets.clone();
        let mut targets = vec![0u32; edges.len()];
        for &(u, v) in edges {
            targets[fill[u as usize]] = v;
            fill[u as usize] += 1;
        }
        Digraph { offsets, targets }
    }

    /// Canonical form: each node's component as the smallest node in it.
    fn canonical(component: &[u32]) -> Vec<usize> {
        let mut first = std::collections::HashMap::new();
        component
            .iter()
            .enumerate()
            .map(|(v, &c)| *first.entry(c).or_insert(v))
            .collect()
    }

    #[test]
    fn agrees_with_petgraph_kosaraju_on_random_graphs() {
        let mut rng = StdRng::seed_from_u64(7);
        for _ in 0..200 {
            let n = rng.random_range(1..30usize);
            let m = rng.random_range(0..3 * n);
            let edges: Vec<(u32, u32)> = (0..m)
                .map(|_| (rng.random_range(0..n as u32), rng.random_range(0..n as u32)))
                .collect();
            let ours = strongly_connected_components(&digraph(n, &edges), &vec![true; n]);
            let mut g = DiGraph::<(), ()>::new();
            let nodes: Vec<_> = (0..n).map(|_| g.add_node(())).collect();
            for &(u, v) in &edges {
                g.add_edge(nodes[u as usize], nodes[v as usize], ());
            }
            let mut theirs = vec![0u32; n];
            let sccs = petgraph::algo::kosaraju_scc(&g);
            for (i, comp) in sccs.iter().enumerate() {
                for v in comp {
                    theirs[v.index()] = i as u32;
                }
            }
            assert_eq!(ours.count, sccs.len());
            assert_eq!(canonical(&ours.component), canonical(&theirs));
            // Reverse topological numbering.
            for &(u, v) in &edges {
                let (cu, cv) = (ours.component[u as usize], ours.component[v as usize]);
                assert!(cv <= cu, "edge {u}->{v} goes up from {cu} to {cv}");
            }
        }
    }

    #[test]
    fn long_chain_does_not_overflow_the_stack() {
        let n = 200_000;
        let edges: Vec<(u32, u32)> = (0..n as u32 - 1).map(|i| (i, i + 1)).collect();
        let sccs = strongly_connected_components(&digraph(n, &edges), &vec![true; n]);
        assert_eq!(sccs.count, n);
        let mut cycle = edges.clone();
        cycle.push((n as u32 - 1, 0));
        let sccs = strongly_connected_components(&digraph(n, &cycle), &vec![true; n]);
        assert_eq!(sccs.count, 1);
    }

    #[test]
    fn excluded_nodes_cut_cycles() {
        let g = digraph(3, &[(0, 1), (1, 2), (2, 0)]);
        let sccs = strongly_connected_components(&g, &[true, false, true]);
        assert_eq!(sccs.count, 2);
        assert_eq!(sccs.component[1], Sccs::NONE);
    }
}
