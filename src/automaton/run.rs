//! Acceptance of lasso words `u·v^ω` by a [`Dra`]: the automaton side of
//! the translator's property tests, and a convenience for front ends.
//!
//! After `u`, the run reads `v` repeatedly until a pair (state, position in
//! `v`) repeats; the states between the two occurrences are exactly the
//! states visited infinitely often, which decide the Rabin condition. Cost:
//! `O(|u| + |Q|·|v|)`.

use super::rabin::{Dra, Letter};
use std::collections::HashMap;

impl Dra {
    /// The state reached after reading `word` from the initial state.
    pub fn run(&self, word: &[Letter]) -> u32 {
        word.iter().fold(self.initial, |q, &a| self.step(q, a))
    }

    /// The states visited infinitely often on `prefix · cycle^ω`, sorted
    /// (empty when `cycle` is empty).
    pub fn infinity_set(&self, prefix: &[Letter], cycle: &[Letter]) -> Vec<u32> {
        self.infinity_set_from(self.initial, prefix, cycle)
    }

    /// The states visited infinitely often on `prefix · cycle^ω` read from
    /// `start`, sorted (empty when `cycle` is empty).
    pub fn infinity_set_from(&self, start: u32, prefix: &[Letter], cycle: &[Letter]) -> Vec<u32> {
        if cycle.is_empty() {
            return vec![];
        }
        let mut q = prefix.iter().fold(start, |q, &a| self.step(q, a));
        let mut seen: HashMap<(u32, usize), usize> = HashMap::new();
        let mut visited: Vec<u32> = Vec::new();
        let mut i = 0usize;
        loop {
            let key = (q, i % cycle.len());
            if let Some(&j) = seen.get(&key) {
                let mut inf = visited[j..].to_vec();
                inf.sort_unstable();
                inf.dedup();
                return inf;
            }
            seen.insert(key, visited.len());
            visited.push(q);
            q = self.step(q, cycle[i % cycle.len()]);
            i += 1;
        }
    }

    /// Whether a set of states visited infinitely often satisfies some pair.
    pub fn accepts_infinity_set(&self, inf: &[u32]) -> bool {
        self.pairs.iter().any(|p| {
            inf.iter().all(|q| p.fin.binary_search(q).is_err())
                && inf.iter().any(|q| p.inf.binary_search(q).is_ok())
        })
    }

    /// Whether the automaton accepts `prefix · cycle^ω` (`false` for an
    /// empty cycle).
    pub fn accepts_lasso(&self, prefix: &[Letter], cycle: &[Letter]) -> bool {
        !cycle.is_empty() && self.accepts_infinity_set(&self.infinity_set(prefix, cycle))
    }
}
