//! Exact language inclusion and equivalence of deterministic Rabin
//! automata: the check that makes [`super::merge`]'s state merging safe, and
//! a test oracle.
//!
//! `L(A) ⊆ L(B)` fails exactly when some word is accepted by `A` and
//! rejected by `B`, that is when the product `A × B` (reachable part) has a
//! cycle `C` satisfying one Rabin pair `(Fin_i, Inf_i)` of `A` (no state of
//! `Fin_i`, some state of `Inf_i`) and the complement of `B`'s condition, a
//! Streett condition: for every pair `(Fin_j, Inf_j)` of `B`, `C` meets
//! `Fin_j` or avoids `Inf_j`. Such a cycle is found, for each pair `i`, by
//! the usual Streett emptiness recursion (Emerson and Lei, *Modalities for
//! model checking*, 1987): in a strongly connected component that meets
//! `Inf_i`, a pair `j` of `B` whose `Fin_j` it avoids but whose `Inf_j` it
//! meets forces the cycle to avoid `Inf_j`: those states are removed and
//! the component is split again; a component with no such pair is a
//! counterexample.
//!
//! Cost: `O(|pairs_A| · |pairs_B| · |A|·|B|·letters)` in the worst case.
//! The alternative rejected: comparing on random lasso words, which is
//! evidence, not proof.

use super::rabin::{Dra, Letter};
use std::collections::HashMap;

/// Whether `a` and `b` (same propositions, in the same order) accept the
/// same language.
pub fn equivalent(a: &Dra, b: &Dra) -> bool {
    assert_eq!(a.aps, b.aps, "automata over different propositions");
    let product = Product::build(a, b);
    product.separating_cycle(a, b, Side::A).is_none()
        && product.separating_cycle(b, a, Side::B).is_none()
}

/// Whether every word `a` accepts is accepted by `b` (same propositions,
/// in the same order).
pub fn included(a: &Dra, b: &Dra) -> bool {
    counterexample(a, b).is_none()
}

/// A lasso word `(prefix, cycle)` accepted by `a` and rejected by `b`, if
/// there is one (same propositions, in the same order).
pub fn counterexample(a: &Dra, b: &Dra) -> Option<(Vec<Letter>, Vec<Letter>)> {
    assert_eq!(a.aps, b.aps, "automata over different propositions");
    let product = Product::build(a, b);
    let comp = product.separating_cycle(a, b, Side::A)?;
    Some(product.lasso(&comp))
}

/// Picks one automaton's state out of a product state.
type Project = fn(&(u32, u32)) -> u32;

/// Which component of a product state belongs to the accepting automaton.
#[derive(Clone, Copy)]
enum Side {
    A,
    B,
}

/// The reachable part of `A × B`.
struct Product {
    states: Vec<(u32, u32)>,
    /// Distinct successors of each state.
    succ: Vec<Vec<u32>>,
    /// `next[s][letter]`: the successor on every letter.
    next: Vec<Vec<u32>>,
}

impl Product {
    /// A strongly connected set of product states (sorted) on which `acc`
    /// (the automaton on `side`) accepts and `rej` (the other one)
    /// rejects, if there is one.
    fn separating_cycle(&self, acc: &Dra, rej: &Dra, side: Side) -> Option<Vec<u32>> {
        let (of_acc, of_rej): (Project, Project) = match side {
            Side::A => (|s| s.0, |s| s.1),
            Side::B => (|s| s.1, |s| s.0),
        };
        let in_set = |set: &[u32], q: u32| set.binary_search(&q).is_ok();
        for pa in &acc.pairs {
            let alive: Vec<u32> = (0..self.states.len() as u32)
                .filter(|&s| !in_set(&pa.fin, of_acc(&self.states[s as usize])))
                .collect();
            let mut work: Vec<Vec<u32>> = vec![alive];
            while let Some(set) = work.pop() {
                for comp in self.components(&set) {
                    let meets_acc = |set: &[u32]| {
                        comp.iter()
                            .any(|&s| in_set(set, of_acc(&self.states[s as usize])))
                    };
                    if !meets_acc(&pa.inf) {
                        continue;
                    }
                    let meets = |set: &[u32]| {
                        comp.iter()
                            .any(|&s| in_set(set, of_rej(&self.states[s as usize])))
                    };
                    match rej
                        .pairs
                        .iter()
                        .find(|pb| !meets(&pb.fin) && meets(&pb.inf))
                    {
                        None => return Some(comp),
                        Some(pb) => work.push(
                            comp.iter()
                                .copied()
                                .filter(|&s| !in_set(&pb.inf, of_rej(&self.states[s as usize])))
                                .collect(),
                        ),
                    }
                }
            }
        }
        None
    }

    fn build(a: &Dra, b: &Dra) -> Product {
        let l = a.n_letters();
        let start = (a.initial, b.initial);
        let mut states = vec![start];
        let mut ids: HashMap<(u32, u32), u32> = HashMap::from([(start, 0)]);
        let mut succ: Vec<Vec<u32>> = Vec::new();
        let mut next: Vec<Vec<u32>> = Vec::new();
        let mut i = 0;
        while i < states.len() {
            let (qa, qb) = states[i];
            let row: Vec<u32> = (0..l as Letter)
                .map(|x| {
                    let t = (a.step(qa, x), b.step(qb, x));
                    *ids.entry(t).or_insert_with(|| {
                        states.push(t);
                        states.len() as u32 - 1
                    })
                })
                .collect();
            let mut out = row.clone();
            out.sort_unstable();
            out.dedup();
            succ.push(out);
            next.push(row);
            i += 1;
        }
        Product { states, succ, next }
    }

    /// The letters of a shortest path from `from` to `to` through states
    /// where `allowed` holds (`to` allowed); empty when `from == to`.
    fn path(&self, from: u32, to: u32, allowed: &dyn Fn(u32) -> bool) -> Vec<Letter> {
        let mut back: HashMap<u32, (u32, Letter)> = HashMap::new();
        let mut queue = std::collections::VecDeque::from([from]);
        let mut seen = vec![false; self.states.len()];
        seen[from as usize] = true;
        while let Some(s) = queue.pop_front() {
            if s == to {
                break;
            }
            for (x, &t) in self.next[s as usize].iter().enumerate() {
                if allowed(t) && !seen[t as usize] {
                    seen[t as usize] = true;
                    back.insert(t, (s, x as Letter));
                    queue.push_back(t);
                }
            }
        }
        let mut word = Vec::new();
        let mut s = to;
        while s != from {
            let (p, x) = back[&s];
            word.push(x);
            s = p;
        }
        word.reverse();
        word
    }

    /// A lasso whose run ends in a cycle through exactly the states of the
    /// strongly connected `comp`.
    fn lasso(&self, comp: &[u32]) -> (Vec<Letter>, Vec<Letter>) {
        let start = comp[0];
        let prefix = self.path(0, start, &|_| true);
        let inside = |t: u32| comp.binary_search(&t).is_ok();
        let mut cycle = Vec::new();
        let mut at = start;
        for &s in comp[1..].iter().chain(std::iter::once(&start)) {
            if s == at && s != start {
                continue;
            }
            if s == start && at == start {
                // Close with one step out and back (the component is
                // non-trivial: a self-loop or a longer cycle).
                let (x, &t) = self.next[at as usize]
                    .iter()
                    .enumerate()
                    .find(|&(_, &t)| inside(t))
                    .expect("a non-trivial component");
                cycle.push(x as Letter);
                cycle.extend(self.path(t, start, &inside));
                at = start;
                continue;
            }
            cycle.extend(self.path(at, s, &inside));
            at = s;
        }
        (prefix, cycle)
    }

    /// The non-trivial strongly connected components of the subgraph on
    /// the states of `set` (sorted), each sorted.
    fn components(&self, set: &[u32]) -> Vec<Vec<u32>> {
        let local: HashMap<u32, u32> = set
            .iter()
            .enumerate()
            .map(|(i, &s)| (s, i as u32))
            .collect();
        let adj: Vec<Vec<u32>> = set
            .iter()
            .map(|&s| {
                self.succ[s as usize]
                    .iter()
                    .filter_map(|t| local.get(t).copied())
                    .collect()
            })
            .collect();
        let comp = crate::util::scc::components(&adj);
        let mut groups: HashMap<u32, Vec<u32>> = HashMap::new();
        for (i, &c) in comp.iter().enumerate() {
            groups.entry(c).or_default().push(i as u32);
        }
        let mut out: Vec<Vec<u32>> = groups
            .into_values()
            .filter(|g| g.len() > 1 || adj[g[0] as usize].contains(&g[0]))
            .map(|g| g.iter().map(|&i| set[i as usize]).collect())
            .collect();
        out.sort();
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::automaton::translate;
    use crate::ltl::parse;

    fn dra(text: &str, aps: &[&str]) -> Dra {
        // Conjoin a tautology over every proposition so that both automata
        // read the same alphabet.
        let extra: Vec<String> = aps.iter().map(|p| format!("({p} | !{p})")).collect();
        let f = parse(&format!("({text}) & {}", extra.join(" & "))).expect("parses");
        translate(&f).expect("translates")
    }

    #[test]
    fn equivalent_formulas_give_equivalent_automata() {
        let aps = ["a", "b"];
        assert!(equivalent(&dra("G F a", &aps), &dra("G F F a", &aps)));
        assert!(equivalent(&dra("!(F G a)", &aps), &dra("G F !a", &aps)));
        assert!(equivalent(
            &dra("a U b", &aps),
            &dra("b | (a & X (a U b))", &aps)
        ));
    }

    #[test]
    fn inclusion_is_decided_both_ways() {
        let aps = ["a", "b"];
        let gfa = dra("G F a", &aps);
        let fga = dra("F G a", &aps);
        let gfab = dra("G F a & G F b", &aps);
        assert!(included(&fga, &gfa));
        assert!(!included(&gfa, &fga));
        assert!(included(&gfab, &gfa));
        assert!(!included(&gfa, &gfab));
        assert!(!equivalent(&gfa, &fga));
    }

    #[test]
    fn streett_recursion_is_needed() {
        // F G a ∧ G F b is inside G F b but not inside F G b.
        let aps = ["a", "b"];
        let x = dra("F G a & G F b", &aps);
        assert!(included(&x, &dra("G F b", &aps)));
        assert!(!included(&x, &dra("F G b", &aps)));
        assert!(included(
            &dra("F G (a & b)", &aps),
            &dra("F G a & G F b", &aps)
        ));
    }
}
