//! A controller as plain data for drawing: its nodes with their action
//! distributions, and its edges labelled by observations — only the part a
//! run can reach, and at most a given number of nodes.
//!
//! SARSOP's `polgraph` prints a policy graph as DOT; this is the same picture
//! for any finite-state controller. Which edges are drawn: when the exact
//! evaluation ([`crate::chain`]) ran, exactly the `(node, action,
//! observation)` moves that occur with positive probability on the model
//! (`used`); otherwise every move of a played action (structural). Nodes are
//! taken breadth first from the initial node along drawn edges; beyond
//! `max_nodes` the rest is cut and [`ControllerView::hidden_nodes`] says how
//! many. Parallel edges between two nodes are merged into one label
//! `action: o1, o2`. Cost: linear in the drawn part.

use std::collections::BTreeMap;
use std::fmt::Write as _;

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
    /// Nodes, breadth first from the initial one.
    pub nodes: Vec<ViewNode>,
    /// Edges among them.
    pub edges: Vec<ViewEdge>,
    /// Reachable nodes not drawn (beyond `max_nodes`).
    pub hidden_nodes: usize,
    /// All reachable nodes.
    pub reachable_nodes: usize,
}

/// The part of `c` reachable along `used` moves (all moves of played
/// actions when `None`), at most `max_nodes` nodes, with `model`'s names.
pub fn view(
    c: &Controller,
    model: &Pomdp,
    used: Option<&[(u32, u32, u32)]>,
    max_nodes: usize,
) -> ControllerView {
    let n_o = c.n_observations;
    // Moves per node.
    let mut moves: Vec<Vec<(u32, u32, u32)>> = vec![Vec::new(); c.nodes.len()];
    match used {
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
    order.truncate(max_nodes.max(1));
    let mut drawn = vec![false; c.nodes.len()];
    for &n in &order {
        drawn[n as usize] = true;
    }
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
        hidden_nodes: reachable_nodes - order.len(),
        reachable_nodes,
        nodes,
        edges,
    }
}

/// Graphviz DOT text of a view: boxes with the node's action (distribution),
/// the initial node bold, edges labelled by observations; `highlight` draws
/// one node filled (the current node of a rollout).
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
        let _ = writeln!(
            out,
            "  n{} [id=\"n{}\", label=\"{}\\n{}\", style=\"{}\"{}];",
            n.id,
            n.id,
            n.id,
            esc(&act.join("\\n")),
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
        let _ = writeln!(
            out,
            "  cut [shape=plaintext, label=\"{} more reachable nodes not drawn\"];",
            v.hidden_nodes
        );
    }
    out.push_str("}\n");
    out
}
