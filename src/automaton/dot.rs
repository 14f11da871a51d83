//! Graphviz output for drawing an automaton: states labelled with their
//! number and acceptance marks (`F0` for "in Fin of pair 0", `I0` for "in
//! Inf of pair 0", coloured per pair), edges labelled with Boolean guards
//! over the proposition names (`a & !b`).

use super::cover::{edges_of, to_spot};
use super::rabin::Dra;
use std::fmt::Write;

const COLOURS: [&str; 6] = [
    "#1f77b4", "#d62728", "#2ca02c", "#9467bd", "#ff7f0e", "#8c564b",
];

fn escape(s: &str) -> String {
    s.replace('\\', "\\\\").replace('"', "\\\"")
}

/// The automaton in Graphviz's DOT language.
pub fn to_dot(dra: &Dra) -> String {
    let mut s = String::new();
    s.push_str(
        "digraph \"automaton\" {\n  rankdir=LR;\n  node [shape=circle, fontname=\"Helvetica\"];\n",
    );
    s.push_str("  edge [fontname=\"Helvetica\"];\n  init [shape=point, width=0.05];\n");
    let _ = writeln!(s, "  init -> {};", dra.initial);
    for q in 0..dra.n_states as u32 {
        let mut marks = Vec::new();
        for (i, p) in dra.pairs.iter().enumerate() {
            let colour = COLOURS[i % COLOURS.len()];
            if p.fin.binary_search(&q).is_ok() {
                marks.push(format!("<font color=\"{colour}\">F{i}</font>"));
            }
            if p.inf.binary_search(&q).is_ok() {
                marks.push(format!("<font color=\"{colour}\">I{i}</font>"));
            }
        }
        let accepting = dra.pairs.iter().any(|p| p.inf.binary_search(&q).is_ok());
        let shape = if accepting { ", peripheries=2" } else { "" };
        if marks.is_empty() {
            let _ = writeln!(s, "  {q} [label=<{q}>{shape}];");
        } else {
            let _ = writeln!(s, "  {q} [label=<{q}<br/>{{{}}}>{shape}];", marks.join(" "));
        }
    }
    for q in 0..dra.n_states {
        for (t, cubes) in edges_of(&dra.delta, dra.aps.len(), q) {
            let _ = writeln!(
                s,
                "  {q} -> {t} [label=\"{}\"];",
                escape(&to_spot(&cubes, &dra.aps))
            );
        }
    }
    s.push_str("}\n");
    s
}
