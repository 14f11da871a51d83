//! The semantics of LTL on lasso words `u·v^ω`, evaluated directly: the
//! oracle against which the translator is tested.
//!
//! A lasso of `|u| + |v|` positions is a finite graph in which each position
//! has one successor (the last loops back to `|u|`). Every subformula gets a
//! truth value per position, bottom-up over the hash-consed
//! [`Store`] (children have smaller ids, so one loop
//! over ids suffices). The until-like operators are least fixpoints and the
//! release-like ones greatest fixpoints of their one-step unfolding; on a
//! lasso both are reached by two backward sweeps around the cycle and one
//! over the prefix. Cost: `O(|φ|·(|u| + |v|))`.
//!
//! This deliberately shares nothing with the translator except the negation
//! normal form (whose dualities are standard), so that a bug in the
//! automaton construction cannot hide in the oracle.

use super::nnf::{Node, NodeId, Store};
use super::Formula;

/// A letter: bit `i` is set when the `i`-th proposition of
/// [`Formula::atoms`] holds (the same encoding as
/// [`crate::automaton::Letter`] over the translated automaton's `aps`).
pub type Letterset = u32;

/// Whether `u·v^ω` satisfies `f`, with `u = prefix` and `v = cycle`; letters
/// are bitmasks over `f.atoms()`. An empty cycle denotes no infinite word
/// and gives `false`.
pub fn holds(f: &Formula, prefix: &[Letterset], cycle: &[Letterset]) -> bool {
    let (store, root) = Store::from_formula(f);
    holds_in(&store, root, prefix, cycle)
}

/// [`holds`] for a node of a store (letters over [`Store::aps`]).
pub fn holds_in(store: &Store, root: NodeId, prefix: &[Letterset], cycle: &[Letterset]) -> bool {
    if cycle.is_empty() {
        return false;
    }
    let values = evaluate(store, root, prefix, cycle);
    values[0]
}

/// The truth value of `root` at every position of the lasso.
pub fn evaluate(
    store: &Store,
    root: NodeId,
    prefix: &[Letterset],
    cycle: &[Letterset],
) -> Vec<bool> {
    let p = prefix.len();
    let n = p + cycle.len();
    let letter = |i: usize| if i < p { prefix[i] } else { cycle[i - p] };
    let succ = |i: usize| if i + 1 < n { i + 1 } else { p };
    let ids = store.reachable(root);
    let mut val: Vec<Vec<bool>> = vec![Vec::new(); store.len()];
    for &id in &ids {
        let v: Vec<bool> = match store.node(id) {
            Node::True => vec![true; n],
            Node::False => vec![false; n],
            Node::Lit { ap, positive } => (0..n)
                .map(|i| (letter(i) >> ap & 1 == 1) == *positive)
                .collect(),
            Node::And(xs) => (0..n)
                .map(|i| xs.iter().all(|&x| val[x as usize][i]))
                .collect(),
            Node::Or(xs) => (0..n)
                .map(|i| xs.iter().any(|&x| val[x as usize][i]))
                .collect(),
            Node::Next(a) => (0..n).map(|i| val[*a as usize][succ(i)]).collect(),
            Node::Finally(a) => fixpoint(n, p, false, |i, next| val[*a as usize][i] || next),
            Node::Globally(a) => fixpoint(n, p, true, |i, next| val[*a as usize][i] && next),
            Node::Until(a, b) => fixpoint(n, p, false, |i, next| {
                val[*b as usize][i] || (val[*a as usize][i] && next)
            }),
            Node::WeakUntil(a, b) => fixpoint(n, p, true, |i, next| {
                val[*b as usize][i] || (val[*a as usize][i] && next)
            }),
            Node::Release(a, b) => fixpoint(n, p, true, |i, next| {
                val[*b as usize][i] && (val[*a as usize][i] || next)
            }),
            Node::StrongRelease(a, b) => fixpoint(n, p, false, |i, next| {
                val[*b as usize][i] && (val[*a as usize][i] || next)
            }),
        };
        val[id as usize] = v;
    }
    std::mem::take(&mut val[root as usize])
}

/// The fixpoint of `x(i) = step(i, x(succ(i)))` on a lasso of `n` positions
/// whose cycle starts at `p`: least when `init` is `false`, greatest when it
/// is `true`.
fn fixpoint(n: usize, p: usize, init: bool, step: impl Fn(usize, bool) -> bool) -> Vec<bool> {
    let mut x = vec![init; n];
    // Two sweeps around the cycle: the first settles every position whose
    // value does not depend on wrapping around, the second the rest.
    for _ in 0..2 {
        for i in (p..n).rev() {
            let next = if i + 1 < n { x[i + 1] } else { x[p] };
            x[i] = step(i, next);
        }
    }
    for i in (0..p).rev() {
        x[i] = step(i, x[i + 1]);
    }
    x
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ltl::parse;

    fn h(f: &str, u: &[u32], v: &[u32]) -> bool {
        holds(&parse(f).unwrap(), u, v)
    }

    #[test]
    fn basic_operators() {
        // aps sorted: a = bit 0, b = bit 1.
        assert!(h("G F a", &[], &[0, 1]));
        assert!(!h("F G a", &[], &[0, 1]));
        assert!(h("F G a", &[0, 0], &[1]));
        assert!(h("a U b", &[1, 1], &[2]));
        assert!(!h("a U b", &[1, 0], &[2]));
        assert!(!h("a U b", &[], &[1]));
        assert!(h("a W b", &[], &[1]));
        assert!(h("b R a", &[], &[1]));
        assert!(!h("b M a", &[], &[1]));
        assert!(h("b M a", &[1], &[3, 0]));
        assert!(h("X X a", &[0, 0], &[1]));
        assert!(!h("X a", &[0], &[0, 1]));
    }
}
