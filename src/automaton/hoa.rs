//! The Hanoi Omega-Automata format, version 1 (Babiak et al., CAV 2015):
//! what Spot's `autfilt` and other ω-automata tools read.
//!
//! Rabin pair `i` becomes the acceptance sets `2i` (Fin) and `2i + 1`
//! (Inf), marked on states (`state-acc`); edges carry explicit labels over
//! proposition indices, one edge per successor with a cube cover of its
//! letters ([`super::cover`]).

use super::cover::{edges_of, to_hoa as label};
use super::rabin::Dra;
use std::fmt::Write;

fn quote(s: &str) -> String {
    let mut out = String::from("\"");
    for c in s.chars() {
        if c == '"' || c == '\\' {
            out.push('\\');
        }
        out.push(c);
    }
    out.push('"');
    out
}

/// The automaton in HOA v1.
pub fn to_hoa(dra: &Dra) -> String {
    let mut s = String::new();
    let k = dra.aps.len();
    let n_pairs = dra.pairs.len();
    s.push_str("HOA: v1\n");
    s.push_str("tool: \"pomcheck\"\n");
    let _ = writeln!(s, "States: {}", dra.n_states);
    let _ = writeln!(s, "Start: {}", dra.initial);
    let _ = write!(s, "AP: {k}");
    for a in &dra.aps {
        let _ = write!(s, " {}", quote(a));
    }
    s.push('\n');
    let _ = writeln!(s, "acc-name: Rabin {n_pairs}");
    if n_pairs == 0 {
        s.push_str("Acceptance: 0 f\n");
    } else {
        let terms: Vec<String> = (0..n_pairs)
            .map(|i| format!("(Fin({})&Inf({}))", 2 * i, 2 * i + 1))
            .collect();
        let _ = writeln!(s, "Acceptance: {} {}", 2 * n_pairs, terms.join(" | "));
    }
    s.push_str("properties: trans-labels explicit-labels state-acc deterministic complete\n");
    s.push_str("--BODY--\n");
    for q in 0..dra.n_states {
        let qq = q as u32;
        let mut sets = Vec::new();
        for (i, p) in dra.pairs.iter().enumerate() {
            if p.fin.binary_search(&qq).is_ok() {
                sets.push((2 * i).to_string());
            }
            if p.inf.binary_search(&qq).is_ok() {
                sets.push((2 * i + 1).to_string());
            }
        }
        if sets.is_empty() {
            let _ = writeln!(s, "State: {q}");
        } else {
            let _ = writeln!(s, "State: {q} {{{}}}", sets.join(" "));
        }
        for (t, cubes) in edges_of(&dra.delta, k, q) {
            let _ = writeln!(s, "[{}] {t}", label(&cubes, k));
        }
    }
    s.push_str("--END--\n");
    s
}
