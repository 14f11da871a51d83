//! Deterministic parity automata with transition-based priorities (min-even:
//! a run is accepted when the least priority it sees infinitely often is
//! even), their simplification, and their conversion to the state-based
//! Rabin automata the rest of the pipeline consumes.
//!
//! Simplification, in order:
//! 1. Moore-style partition refinement (states are merged when they agree
//!    on every letter's priority and successor class), which preserves the
//!    language because merged states have identical runs up to renaming;
//! 2. priority optimisation in the manner of Carton and Maceiras
//!    (*Computing the Rabin index of a parity automaton*, 1999): inside
//!    each strongly connected component the least priority `m` is mapped to
//!    the least value of its parity, its transitions are removed and the
//!    sub-components are processed recursively. Transitions that lie on no
//!    cycle at their level (they cross sub-components) are marked *free*:
//!    any value at least the level's one is correct for them, which the
//!    state-based conversion uses to avoid creating states;
//! 3. refinement again.
//!
//! State-based conversion: state `(q, p)` for each priority `p` with which
//! some cycle transition enters `q` (free transitions reuse an existing
//! `(q, p)` or a colourless copy of `q`); one Rabin pair per even priority
//! `e`: `Fin = {p < e}`, `Inf = {p = e}`.
//!
//! Cost: refinement `O(rounds · states · letters)`; the optimisation
//! `O(priorities · (states · letters))`.

use super::rabin::{Dra, RabinPair};
use std::collections::{BTreeSet, HashMap};

/// A complete deterministic parity automaton, transition-based, min-even.
#[derive(Clone, Debug)]
pub struct Dpa {
    /// The number of states.
    pub n_states: usize,
    /// The initial state.
    pub initial: u32,
    /// The number of letters.
    pub n_letters: usize,
    /// `succ[q * n_letters + a]`.
    pub succ: Vec<u32>,
    /// `prio[q * n_letters + a]`.
    pub prio: Vec<u32>,
}

/// The priority of a transition after optimisation.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Colour {
    /// Exactly this priority.
    Fixed(u32),
    /// Any priority at least this one.
    Free(u32),
}

/// Partition refinement on a deterministic automaton with `n` states and
/// `l` letters, whose transitions carry labels `label(q, a)` and whose
/// states start in classes `init`. Returns the class of every state (classes
/// numbered `0..k` in order of first appearance).
pub fn refine<L: Copy + Eq + std::hash::Hash>(
    n: usize,
    l: usize,
    succ: &[u32],
    label: impl Fn(usize) -> L,
    init: Vec<u32>,
) -> Vec<u32> {
    let mut class = init;
    let mut n_classes = usize::MAX;
    loop {
        let mut sig_id: HashMap<(u32, Vec<(L, u32)>), u32> = HashMap::new();
        let mut next = vec![0u32; n];
        for q in 0..n {
            let sig: Vec<(L, u32)> = (0..l)
                .map(|a| (label(q * l + a), class[succ[q * l + a] as usize]))
                .collect();
            let k = sig_id.len() as u32;
            next[q] = *sig_id.entry((class[q], sig)).or_insert(k);
        }
        let k = sig_id.len();
        class = next;
        if k == n_classes {
            return class;
        }
        n_classes = k;
    }
}

/// The quotient of a deterministic automaton by a class map from
/// [`refine`]: `(n_classes, initial, succ, representative of each class)`.
pub fn quotient(
    l: usize,
    initial: u32,
    succ: &[u32],
    class: &[u32],
) -> (usize, u32, Vec<u32>, Vec<usize>) {
    let k = class.iter().map(|&c| c as usize + 1).max().unwrap_or(0);
    let mut rep = vec![usize::MAX; k];
    for (q, &c) in class.iter().enumerate() {
        if rep[c as usize] == usize::MAX {
            rep[c as usize] = q;
        }
    }
    let mut new_succ = vec![0u32; k * l];
    for c in 0..k {
        for a in 0..l {
            new_succ[c * l + a] = class[succ[rep[c] * l + a] as usize];
        }
    }
    (k, class[initial as usize], new_succ, rep)
}

impl Dpa {
    /// Merges states that cannot be told apart by priorities and successors.
    pub fn minimise(&self) -> Dpa {
        let l = self.n_letters;
        let class = refine(
            self.n_states,
            l,
            &self.succ,
            |i| self.prio[i],
            vec![0; self.n_states],
        );
        let (k, initial, succ, rep) = quotient(l, self.initial, &self.succ, &class);
        let prio = (0..k * l)
            .map(|i| self.prio[rep[i / l] * l + i % l])
            .collect();
        Dpa {
            n_states: k,
            initial,
            n_letters: l,
            succ,
            prio,
        }
    }

    /// The optimised colour of every transition (see the module doc).
    pub fn optimise(&self) -> Vec<Colour> {
        let l = self.n_letters;
        let n = self.n_states;
        let mut colour = vec![Colour::Free(0); n * l];
        // Work items: the transitions of one component and the value its
        // least priority maps to (or None at the top).
        let all: Vec<usize> = (0..n * l).collect();
        let mut work: Vec<(Vec<usize>, Option<u32>)> = Vec::new();
        for comp in self.components_of(&all) {
            work.push((comp, None));
        }
        while let Some((edges, lo)) = work.pop() {
            let m = edges
                .iter()
                .map(|&e| self.prio[e])
                .min()
                .expect("non-empty");
            let v = match lo {
                None => m % 2,
                Some(lo) if lo % 2 == m % 2 => lo,
                Some(lo) => lo + 1,
            };
            let rest: Vec<usize> = edges
                .iter()
                .copied()
                .filter(|&e| self.prio[e] != m)
                .collect();
            for &e in &edges {
                colour[e] = if self.prio[e] == m {
                    Colour::Fixed(v)
                } else {
                    Colour::Free(v)
                };
            }
            for comp in self.components_of(&rest) {
                work.push((comp, Some(v)));
            }
        }
        colour
    }

    /// The transitions among `edges` that lie inside a non-trivial strongly
    /// connected component of the graph they form, grouped by component.
    fn components_of(&self, edges: &[usize]) -> Vec<Vec<usize>> {
        let l = self.n_letters;
        let mut local: HashMap<u32, u32> = HashMap::new();
        let mut nodes: Vec<u32> = Vec::new();
        for &e in edges {
            for q in [(e / l) as u32, self.succ[e]] {
                local.entry(q).or_insert_with(|| {
                    nodes.push(q);
                    nodes.len() as u32 - 1
                });
            }
        }
        let mut adj = vec![Vec::new(); nodes.len()];
        for &e in edges {
            adj[local[&((e / l) as u32)] as usize].push(local[&self.succ[e]]);
        }
        let comp = crate::util::scc::components(&adj);
        let mut groups: HashMap<u32, Vec<usize>> = HashMap::new();
        for &e in edges {
            let (a, b) = (
                comp[local[&((e / l) as u32)] as usize],
                comp[local[&self.succ[e]] as usize],
            );
            if a == b {
                groups.entry(a).or_default().push(e);
            }
        }
        let mut out: Vec<Vec<usize>> = groups.into_values().collect();
        out.sort();
        out
    }

    /// The simplified state-based Rabin automaton over `aps`.
    pub fn to_dra(&self, aps: Vec<String>) -> Dra {
        // Alternate optimisation and refinement while states merge; free
        // transitions get one common top priority (a correct value for all
        // of them) so that they do not keep states apart.
        let mut dpa = self.minimise();
        let mut colour = dpa.optimise();
        loop {
            let top = colour
                .iter()
                .map(|c| match c {
                    Colour::Fixed(p) | Colour::Free(p) => *p,
                })
                .max()
                .unwrap_or(0)
                + 1;
            let fixed = Dpa {
                prio: colour
                    .iter()
                    .map(|c| match c {
                        Colour::Fixed(p) => *p,
                        Colour::Free(_) => top,
                    })
                    .collect(),
                ..dpa.clone()
            };
            let smaller = fixed.minimise();
            if smaller.n_states == dpa.n_states {
                break;
            }
            dpa = smaller;
            colour = dpa.optimise();
        }
        // Refine again with the optimised colours.
        let l = dpa.n_letters;
        let class = refine(
            dpa.n_states,
            l,
            &dpa.succ,
            |i| colour[i],
            vec![0; dpa.n_states],
        );
        let (k, initial, succ, rep) = quotient(l, dpa.initial, &dpa.succ, &class);
        let colour: Vec<Colour> = (0..k * l).map(|i| colour[rep[i / l] * l + i % l]).collect();
        // Entry priorities of every state.
        let mut entry: Vec<BTreeSet<u32>> = vec![BTreeSet::new(); k];
        for i in 0..k * l {
            if let Colour::Fixed(p) = colour[i] {
                entry[succ[i] as usize].insert(p);
            }
        }
        let target = |q: u32, c: Colour| -> (u32, Option<u32>) {
            match c {
                Colour::Fixed(p) => (q, Some(p)),
                Colour::Free(lo) => (q, entry[q as usize].range(lo..).next().copied()),
            }
        };
        let start = (initial, entry[initial as usize].iter().next().copied());
        let mut states = vec![start];
        let mut ids: HashMap<(u32, Option<u32>), u32> = HashMap::from([(start, 0)]);
        let mut delta = Vec::new();
        let mut i = 0;
        while i < states.len() {
            let (q, _) = states[i];
            for a in 0..l {
                let t = target(succ[q as usize * l + a], colour[q as usize * l + a]);
                let id = *ids.entry(t).or_insert_with(|| {
                    states.push(t);
                    states.len() as u32 - 1
                });
                delta.push(id);
            }
            i += 1;
        }
        let evens: BTreeSet<u32> = states
            .iter()
            .filter_map(|s| s.1)
            .filter(|p| p % 2 == 0)
            .collect();
        let pairs = evens
            .iter()
            .map(|&e| RabinPair {
                fin: (0..states.len() as u32)
                    .filter(|&s| matches!(states[s as usize].1, Some(p) if p < e))
                    .collect(),
                inf: (0..states.len() as u32)
                    .filter(|&s| states[s as usize].1 == Some(e))
                    .collect(),
            })
            .collect();
        Dra {
            aps,
            n_states: states.len(),
            initial: 0,
            delta,
            pairs,
        }
    }
}
