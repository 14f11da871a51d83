//! A controller as plain data for drawing: its nodes with their action
//! distributions and how likely a run is to meet them, and its edges
//! labelled by observations — the part a run can reach, the most visited
//! nodes first, at most a given number of them, with the cut stated.
//!
//! SARSOP's `polgraph` prints a policy graph as DOT; this is the same picture
//! for any finite-state controller. Which edges are drawn: the `(node,
//! action, observation)` moves that occur with positive probability on the
//! model (from [`super::occupation`](mod@super::occupation), or the exact evaluation's `used` moves
//! when the occupation could not be computed); failing both, every move of a
//! played action (structural). Which nodes: those reachable from the initial
//! node along drawn edges, ordered by [`Occupation::reach`] (the probability
//! of ever visiting the node; an upper bound on it where a run can enter the
//! node twice), ties broken breadth first; beyond `max_nodes` the rest is
//! cut, and [`ControllerView::hidden_nodes`] and
//! [`ControllerView::hidden_reach`] (the probability that a run ever visits
//! a node not drawn) say how much. When the chain over model states and nodes
//! is too large for the occupation, the order is breadth first and
//! [`ControllerView::order`] says so. Parallel edges between two nodes are
//! merged into one label `action: o1, o2`. Merging equivalent nodes first
//! ([`super::merge`](fn@super::merge)) is the caller's choice: the view draws the controller
//! it is given, node numbers included.
//!
//! Cost: the occupation (linear in the chain over model states and nodes,
//! twice), then linear in the drawn part.

use std::collections::BTreeMap;
use std::fmt::Write as _;

use super::occupation::{occupation, Occupation, OccupationConfig};
use super::Controller;
use crate::model::Pomdp;

/// One drawn node.
#[derive(Clone, Debug, PartialEq)]
pub struct ViewNode {
    /// The node's index in the controller.
    pub id: u32,
    /// `(action name, probability)`.
    pub act: Vec<(String, f64)>,
    /// Whether it is the initial node.
    pub initial: bool,
    /// The probability that a run ever visits it (see [`Occupation::reach`]),
    /// when the occupation was computed.
    pub reach: Option<f64>,
    /// Whether `reach` is that probability itself, not an upper bound on it.
    pub reach_exact: bool,
}

/// How the drawn nodes were chosen.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ViewOrder {
    /// The most likely visited first ([`Occupation::reach`]).
    Reach,
    /// Breadth first from the initial node (the occupation was not computed).
    BreadthFirst,
}

impl ViewOrder {
    /// `reach` or `breadth first`.
    pub fn name(self) -> &'static str {
        match self {
            ViewOrder::Reach => "reach",
            ViewOrder::BreadthFirst => "breadth first",
        }
    }
}

/// One drawn edge: the moves from `from` to `to`, by action.
#[derive(Clone, Debug, PartialEq)]
pub struct ViewEdge {
    /// Source node index.
    pub from: u32,
    /// Target node index.
    pub to: u32,
    /// `action: obs, obs` lines (the action omitted when the source plays one action).
    pub label: String,
}

/// The drawable part of a controller.
#[derive(Clone, Debug, PartialEq)]
pub struct ControllerView {
    /// Nodes, in [`ControllerView::order`].
    pub nodes: Vec<ViewNode>,
    /// Edges among them.
    pub edges: Vec<ViewEdge>,
    /// Reachable nodes not drawn (beyond `max_nodes`).
    pub hidden_nodes: usize,
    /// The probability that a run ever visits a node not drawn (when the
    /// occupation was computed; 0 when nothing is hidden).
    pub hidden_reach: Option<f64>,
    /// Drawn nodes with an edge to a node not drawn.
    pub cut_from: Vec<u32>,
    /// All reachable nodes.
    pub reachable_nodes: usize,
    /// How the drawn nodes were chosen.
    pub order: ViewOrder,
}

/// The part of `c` a run can reach, the most visited `max_nodes` nodes,
/// with `model`'s names; `used` (the exact evaluation's moves) is the
/// fallback when the occupation cannot be computed (see the module doc).
pub fn view(
    c: &Controller,
    model: &Pomdp,
    used: Option<&[(u32, u32, u32)]>,
    max_nodes: usize,
) -> ControllerView {
    let occ = occupation(c, model, &OccupationConfig::default()).ok();
    view_with(c, model, used, occ.as_ref(), max_nodes)
}

/// [`view`] with an occupation already computed (`None`: breadth first).
pub fn view_with(
    c: &Controller,
    model: &Pomdp,
    used: Option<&[(u32, u32, u32)]>,
    occ: Option<&Occupation>,
    max_nodes: usize,
) -> ControllerView {
    let n_o = c.n_observations;
    // Moves per node.
    let mut moves: Vec<Vec<(u32, u32, u32)>> = vec![Vec::new(); c.nodes.len()];
    match occ.map(|o| o.used.as_slice()).or(used) {
        Some(list) => {
            for &(n, a, z) in list {
                moves[n as usize].push((a, z, c.successor(n, a, z)));
            }
        }
        None => {
            for (n, node) in c.nodes.iter().enumerate() {
                for &(a, _) in &node.act {
                    for z in 0..n_o as u32 {
                        moves[n].push((a, z, c.successor(n as u32, a, z)));
                    }
                }
            }
        }
    }
    let mut seen = vec![false; c.nodes.len()];
    let mut order = vec![c.initial];
    seen[c.initial as usize] = true;
    let mut i = 0;
    while i < order.len() {
        let n = order[i] as usize;
        i += 1;
        for &(_, _, m) in &moves[n] {
            if !seen[m as usize] {
                seen[m as usize] = true;
                order.push(m);
            }
        }
    }
    let reachable_nodes = order.len();
    if let Some(o) = occ {
        // Stable: ties stay breadth first.
        order.sort_by(|&x, &y| o.reach[y as usize].total_cmp(&o.reach[x as usize]));
    }
    let mut hidden = vec![false; c.nodes.len()];
    for &n in order.iter().skip(max_nodes.max(1)) {
        hidden[n as usize] = true;
    }
    order.truncate(max_nodes.max(1));
    let mut drawn = vec![false; c.nodes.len()];
    for &n in &order {
        drawn[n as usize] = true;
    }
    let hidden_nodes = reachable_nodes - order.len();
    let hidden_reach = occ.map(|o| {
        if hidden_nodes == 0 {
            0.0
        } else {
            o.visit_probability(&hidden)
        }
    });
    let nodes = order
        .iter()
        .map(|&n| ViewNode {
            id: n,
            act: c.nodes[n as usize]
                .act
                .iter()
                .map(|&(a, p)| (model.actions[a as usize].clone(), p))
                .collect(),
            initial: n == c.initial,
            reach: occ.map(|o| o.reach[n as usize]),
            reach_exact: occ.is_some_and(|o| o.exact[n as usize]),
        })
        .collect();
    let cut_from: Vec<u32> = order
        .iter()
        .copied()
        .filter(|&n| {
            moves[n as usize]
                .iter()
                .any(|&(_, _, m)| hidden[m as usize])
        })
        .collect();
    let mut edges = Vec::new();
    for &n in &order {
        let single = c.nodes[n as usize].act.len() == 1;
        // (target) → action → observations
        let mut by_target: BTreeMap<u32, BTreeMap<u32, Vec<u32>>> = BTreeMap::new();
        for &(a, z, m) in &moves[n as usize] {
            if drawn[m as usize] {
                by_target
                    .entry(m)
                    .or_default()
                    .entry(a)
                    .or_default()
                    .push(z);
            }
        }
        for (m, per_action) in by_target {
            let lines: Vec<String> = per_action
                .iter()
                .map(|(&a, zs)| {
                    let mut zs = zs.clone();
                    zs.sort_unstable();
                    zs.dedup();
                    let obs: Vec<&str> = if zs.len() == n_o && n_o > 1 {
                        vec!["*"]
                    } else {
                        zs.iter()
                            .map(|&z| model.observations[z as usize].as_str())
                            .collect()
                    };
                    if single {
                        obs.join(", ")
                    } else {
                        format!("{}: {}", model.actions[a as usize], obs.join(", "))
                    }
                })
                .collect();
            edges.push(ViewEdge {
                from: n,
                to: m,
                label: lines.join("\n"),
            });
        }
    }
    ControllerView {
        hidden_nodes,
        hidden_reach,
        cut_from,
        reachable_nodes,
        nodes,
        edges,
        order: if occ.is_some() {
            ViewOrder::Reach
        } else {
            ViewOrder::BreadthFirst
        },
    }
}

/// A probability for a label: three decimals; two significant digits
/// below 0.001, and of the distance to 1 above 0.999 (`1 − 8.4e-4`).
pub fn format_probability(p: f64) -> String {
    if p > 0.999 && p < 1.0 {
        format!("1 − {:.1e}", 1.0 - p)
    } else if p == 0.0 || p >= 0.001 {
        format!("{p:.3}")
    } else {
        format!("{p:.1e}")
    }
}

/// Graphviz DOT text of a view: boxes with the node's action (distribution)
/// and its reach (`≤` where it is an upper bound), the initial node bold,
/// edges labelled by observations, dashed edges into a note saying what was
/// cut; `highlight` draws one node filled (the current node of a rollout).
pub fn to_dot(v: &ControllerView, highlight: Option<u32>) -> String {
    let esc = |s: &str| s.replace('\\', "\\\\").replace('"', "\\\"");
    let mut out = String::from(
        "digraph controller {\n  rankdir=LR;\n  node [shape=box, style=rounded, fontname=\"Helvetica\"];\n  edge [fontname=\"Helvetica\", fontsize=10];\n",
    );
    for n in &v.nodes {
        let act: Vec<String> = n
            .act
            .iter()
            .map(|(a, p)| {
                if n.act.len() == 1 {
                    a.clone()
                } else {
                    format!("{a} {p:.3}")
                }
            })
            .collect();
        let mut style = vec!["rounded"];
        if highlight == Some(n.id) {
            style.push("filled");
        }
        if n.initial {
            style.push("bold");
        }
        let reach = match n.reach {
            Some(p) => format!(
                "\\nreach {}{}",
                if n.reach_exact { "" } else { "≤ " },
                format_probability(p)
            ),
            None => String::new(),
        };
        let _ = writeln!(
            out,
            "  n{} [id=\"n{}\", label=\"{}\\n{}{}\", style=\"{}\"{}];",
            n.id,
            n.id,
            n.id,
            act.iter().map(|a| esc(a)).collect::<Vec<_>>().join("\\n"),
            reach,
            style.join(","),
            if highlight == Some(n.id) {
                ", fillcolor=\"#ffd54f\""
            } else {
                ""
            }
        );
    }
    for e in &v.edges {
        let _ = writeln!(
            out,
            "  n{} -> n{} [label=\"{}\"];",
            e.from,
            e.to,
            esc(&e.label).replace('\n', "\\n")
        );
    }
    if v.hidden_nodes > 0 {
        let share = match v.hidden_reach {
            Some(p) => format!(
                "\\na run visits one with probability {}",
                format_probability(p)
            ),
            None => String::new(),
        };
        let _ = writeln!(
            out,
            "  cut [shape=plaintext, label=\"{} more reachable nodes not drawn{share}\"];",
            v.hidden_nodes
        );
        for n in &v.cut_from {
            let _ = writeln!(out, "  n{n} -> cut [style=dashed, arrowhead=none];");
        }
    }
    out.push_str("}\n");
    out
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use crate::controller::Node;
    use crate::model::SparseMatrix;

    /// s0 →a s1 (seen o1) with 0.3, s2 (seen o2) with 0.7; s1 and s2 stay.
    /// The controller: node 0 plays a, then node 1 after o1 and node 2 after
    /// o2; nodes 1 and 2 play a forever, node 3 after o0 (impossible).
    pub(crate) fn fork() -> (Controller, Pomdp) {
        let t = SparseMatrix::from_rows(
            3,
            [vec![(1u32, 0.3), (2, 0.7)], vec![(1, 1.0)], vec![(2, 1.0)]],
        );
        let o = SparseMatrix::from_rows(3, [vec![(0u32, 1.0)], vec![(1, 1.0)], vec![(2, 1.0)]]);
        let m = Pomdp {
            states: vec!["s0".into(), "s1".into(), "s2".into()],
            actions: vec!["a".into()],
            observations: vec!["o0".into(), "o1".into(), "o2".into()],
            discount: 1.0,
            transitions: vec![t],
            observation_probs: vec![o],
            rewards: vec![vec![0.0; 3]],
            initial: vec![(0, 1.0)],
            ..Pomdp::default()
        };
        let node = |next: Vec<u32>| Node {
            act: vec![(0, 1.0)],
            next,
        };
        let c = Controller {
            initial: 0,
            nodes: vec![
                node(vec![3, 1, 2]),
                node(vec![3, 1, 1]),
                node(vec![3, 2, 2]),
                node(vec![3, 3, 3]),
            ],
            n_actions: 1,
            n_observations: 3,
        };
        (c, m)
    }

    #[test]
    fn a_randomised_node_lists_its_actions_on_lines_of_their_own() {
        let (mut c, mut m) = fork();
        m.actions.push("b\\c".into());
        m.transitions.push(m.transitions[0].clone());
        m.observation_probs.push(m.observation_probs[0].clone());
        m.rewards.push(vec![0.0; 3]);
        c.n_actions = 2;
        for n in &mut c.nodes {
            n.act = vec![(0, 0.5), (1, 0.5)];
            let next = n.next.clone();
            n.next.extend(next);
        }
        let dot = to_dot(&view(&c, &m, None, 4), None);
        // DOT's line break between the actions; the backslash in a name escaped.
        assert!(dot.contains("a 0.500\\nb\\\\c 0.500"), "{dot}");
    }

    #[test]
    fn the_most_visited_nodes_are_drawn_and_the_cut_is_stated() {
        let (c, m) = fork();
        let v = view(&c, &m, None, 2);
        assert_eq!(v.order, ViewOrder::Reach);
        let ids: Vec<u32> = v.nodes.iter().map(|n| n.id).collect();
        assert_eq!(ids, vec![0, 2], "node 2 (0.7) before node 1 (0.3)");
        assert_eq!(
            v.reachable_nodes, 3,
            "node 3 only follows an impossible observation"
        );
        assert_eq!(v.hidden_nodes, 1);
        assert!((v.hidden_reach.unwrap() - 0.3).abs() < 1e-12);
        assert_eq!(v.cut_from, vec![0]);
        let dot = to_dot(&v, None);
        assert!(
            dot.contains("a run visits one with probability 0.300"),
            "{dot}"
        );
        assert!(dot.contains("reach 0.700"), "{dot}");
        // Without the occupation: breadth first, and every structural move.
        let v = view_with(&c, &m, None, None, 2);
        assert_eq!(v.order, ViewOrder::BreadthFirst);
        let ids: Vec<u32> = v.nodes.iter().map(|n| n.id).collect();
        assert_eq!(ids, vec![0, 3]);
        assert_eq!(v.reachable_nodes, 4);
        assert_eq!(v.hidden_reach, None);
    }
}
