//! A plain-data view of an automaton for the front ends (the CLI's JSON
//! output and the browser): states with their acceptance marks, edges with
//! readable guards (one edge per pair of states, letters merged into a cube
//! cover printed in Spot syntax), the Rabin pairs.
//!
//! This is a presentation type, hence `Serialize`; the automaton itself
//! ([`Dra`]) stays plain Rust data.

use super::cover::{edges_of, to_spot};
use super::rabin::Dra;
use serde::Serialize;

/// One state and the pairs whose `Fin` and `Inf` sets contain it.
#[derive(Clone, Debug, PartialEq, Eq, Serialize)]
pub struct StateView {
    /// The state number.
    pub id: u32,
    /// Indices of the pairs whose `Fin` set holds the state.
    pub fin: Vec<usize>,
    /// Indices of the pairs whose `Inf` set holds the state.
    pub inf: Vec<usize>,
}

/// The letters leading from one state to another, as a guard.
#[derive(Clone, Debug, PartialEq, Eq, Serialize)]
pub struct EdgeView {
    /// The source state.
    pub from: u32,
    /// The target state.
    pub to: u32,
    /// The guard in Spot syntax, e.g. `a & !b | c` or `true`.
    pub label: String,
}

/// One Rabin pair.
#[derive(Clone, Debug, PartialEq, Eq, Serialize)]
pub struct PairView {
    /// States to visit finitely often.
    pub fin: Vec<u32>,
    /// States of which one must be visited infinitely often.
    pub inf: Vec<u32>,
}

/// The whole automaton as plain data.
#[derive(Clone, Debug, PartialEq, Eq, Serialize)]
pub struct AutomatonView {
    /// The atomic propositions.
    pub aps: Vec<String>,
    /// The initial state.
    pub initial: u32,
    /// The states, in order.
    pub states: Vec<StateView>,
    /// The edges, by source then target.
    pub edges: Vec<EdgeView>,
    /// The Rabin pairs (accepted when some pair is satisfied).
    pub pairs: Vec<PairView>,
}

impl AutomatonView {
    /// The view of `dra`.
    pub fn of(dra: &Dra) -> AutomatonView {
        let states = (0..dra.n_states as u32)
            .map(|q| StateView {
                id: q,
                fin: (0..dra.pairs.len())
                    .filter(|&i| dra.pairs[i].fin.binary_search(&q).is_ok())
                    .collect(),
                inf: (0..dra.pairs.len())
                    .filter(|&i| dra.pairs[i].inf.binary_search(&q).is_ok())
                    .collect(),
            })
            .collect();
        let mut edges = Vec::new();
        for q in 0..dra.n_states {
            for (t, cubes) in edges_of(&dra.delta, dra.aps.len(), q) {
                edges.push(EdgeView {
                    from: q as u32,
                    to: t,
                    label: to_spot(&cubes, &dra.aps),
                });
            }
        }
        AutomatonView {
            aps: dra.aps.clone(),
            initial: dra.initial,
            states,
            edges,
            pairs: dra
                .pairs
                .iter()
                .map(|p| PairView {
                    fin: p.fin.clone(),
                    inf: p.inf.clone(),
                })
                .collect(),
        }
    }
}
