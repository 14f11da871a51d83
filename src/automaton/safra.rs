//! Büchi to parity: the Safra–Piterman determinisation (Piterman, *From
//! nondeterministic Büchi and Streett automata to deterministic parity
//! automata*, LMCS 2007), in its transition-based form.
//!
//! A state is a Safra tree: nodes labelled with sets of Büchi states, a
//! node's label containing its children's, siblings' labels disjoint, and
//! every node holding a state none of its children holds (so at most `n`
//! nodes). Nodes are kept in order of creation; a node's *name* is its
//! rank in that order, which is Piterman's compact naming (removing a node
//! renames every younger node). On a letter:
//!
//! 1. every node spawns a youngest child with the states reached through
//!    accepting transitions;
//! 2. every label is replaced by its successors;
//! 3. a state is removed from a node when an older sibling (or a node in an
//!    older sibling's subtree) holds it;
//! 4. nodes with empty labels are removed;
//! 5. a node whose children together hold all its states loses its
//!    children and is marked.
//!
//! The transition gets the min-parity priority `min(2e, 2f - 1)` where `e`
//! is the smallest name of a marked node and `f` the smallest name of a
//! removed node (of the old tree); `2n + 1` when neither exists. Even
//! priorities are good.
//!
//! Cost: at most `2^O(n log n)` states; in practice a few per Büchi state
//! for the formulas of the specification patterns. The alternative
//! rejected: Muller–Schupp trees or the LTL-specific constructions of
//! Esparza, Křetínský and Sickert (LICS 2018), which give smaller automata
//! for some formulas but need far more code to get right.

use super::parity::Dpa;
use super::tableau::{Tba, TooLarge};
use std::collections::HashMap;

type Set = Vec<u64>;

#[derive(Clone, Debug, PartialEq, Eq, Hash)]
struct Tree {
    parent: Vec<u32>,
    labels: Vec<Set>,
}

struct Determiniser<'a> {
    tba: &'a Tba,
    words: usize,
    /// `all[q * L + a]`: successors; `acc[..]`: successors through accepting
    /// transitions.
    all: Vec<Set>,
    acc: Vec<Set>,
}

fn or_into(dst: &mut Set, src: &Set) {
    for (d, s) in dst.iter_mut().zip(src) {
        *d |= s;
    }
}

fn is_empty(s: &Set) -> bool {
    s.iter().all(|&w| w == 0)
}

impl Determiniser<'_> {
    fn image(&self, label: &Set, table: &[Set], letter: usize) -> Set {
        let mut out = vec![0u64; self.words];
        let l = self.tba.n_letters;
        for (w, &bits) in label.iter().enumerate() {
            let mut b = bits;
            while b != 0 {
                let q = w * 64 + b.trailing_zeros() as usize;
                b &= b - 1;
                or_into(&mut out, &table[q * l + letter]);
            }
        }
        out
    }

    fn step(&self, tree: &Tree, letter: usize) -> (Tree, u32) {
        let n = self.tba.n_states as u32;
        let old = tree.labels.len();
        if old == 0 {
            return (tree.clone(), 2 * n + 1);
        }
        let mut parent = tree.parent.clone();
        let mut labels: Vec<Set> = Vec::with_capacity(2 * old);
        // 2. successors of the old labels; 1. new children.
        for label in &tree.labels {
            labels.push(self.image(label, &self.all, letter));
        }
        for (i, label) in tree.labels.iter().enumerate() {
            let child = self.image(label, &self.acc, letter);
            if !is_empty(&child) {
                labels.push(child);
                parent.push(i as u32);
            }
        }
        let len = labels.len();
        // 3. Horizontal merge, in creation order (parents and older siblings
        // first); `claimed[p]` is the union of p's children seen so far.
        let mut claimed: Vec<Set> = vec![vec![0u64; self.words]; len];
        for v in 1..len {
            let p = parent[v] as usize;
            for w in 0..self.words {
                labels[v][w] &= labels[p][w] & !claimed[p][w];
                claimed[p][w] |= labels[v][w];
            }
        }
        // 4. and 5.
        let mut dead = vec![false; len];
        let mut marked = vec![false; len];
        for v in 0..len {
            if v > 0 {
                let p = parent[v] as usize;
                if dead[p] || marked[p] {
                    dead[v] = true;
                    continue;
                }
            }
            if is_empty(&labels[v]) {
                dead[v] = true;
                continue;
            }
            if claimed[v] == labels[v] {
                marked[v] = true;
            }
        }
        let e = (0..old).find(|&v| marked[v]).map(|v| 2 * (v as u32 + 1));
        let f = (0..old).find(|&v| dead[v]).map(|v| 2 * (v as u32 + 1) - 1);
        let priority = e.into_iter().chain(f).min().unwrap_or(2 * n + 1);
        let mut new_index = vec![u32::MAX; len];
        let mut next = Tree {
            parent: Vec::new(),
            labels: Vec::new(),
        };
        for v in 0..len {
            if dead[v] {
                continue;
            }
            new_index[v] = next.labels.len() as u32;
            next.parent.push(if v == 0 {
                u32::MAX
            } else {
                new_index[parent[v] as usize]
            });
            next.labels.push(std::mem::take(&mut labels[v]));
        }
        (next, priority)
    }
}

/// Determinises a Büchi automaton into a parity automaton (min-even,
/// transition-based), giving up beyond `limit` states.
pub fn determinise(tba: &Tba, limit: usize) -> Result<Dpa, TooLarge> {
    let n = tba.n_states;
    let l = tba.n_letters;
    let words = n.div_ceil(64).max(1);
    let mut all = vec![vec![0u64; words]; n * l];
    let mut acc = vec![vec![0u64; words]; n * l];
    for q in 0..n {
        for a in 0..l {
            for &(t, is_acc) in &tba.edges[q * l + a] {
                all[q * l + a][t as usize / 64] |= 1 << (t % 64);
                if is_acc {
                    acc[q * l + a][t as usize / 64] |= 1 << (t % 64);
                }
            }
        }
    }
    let det = Determiniser {
        tba,
        words,
        all,
        acc,
    };
    let mut root = vec![0u64; words];
    root[tba.initial as usize / 64] |= 1 << (tba.initial % 64);
    let start = Tree {
        parent: vec![u32::MAX],
        labels: vec![root],
    };
    let mut trees = vec![start.clone()];
    let mut ids: HashMap<Tree, u32> = HashMap::from([(start, 0)]);
    let mut succ = Vec::new();
    let mut prio = Vec::new();
    let mut i = 0;
    while i < trees.len() {
        let tree = trees[i].clone();
        for a in 0..l {
            let (t, p) = det.step(&tree, a);
            let id = match ids.get(&t) {
                Some(&id) => id,
                None => {
                    if trees.len() >= limit {
                        return Err(TooLarge {
                            states: trees.len(),
                        });
                    }
                    let id = trees.len() as u32;
                    trees.push(t.clone());
                    ids.insert(t, id);
                    id
                }
            };
            succ.push(id);
            prio.push(p);
        }
        i += 1;
    }
    Ok(Dpa {
        n_states: trees.len(),
        initial: 0,
        n_letters: l,
        succ,
        prio,
    })
}

/// A deterministic Büchi automaton read as a parity automaton: priority 0 on
/// accepting transitions, 1 elsewhere; missing transitions go to a
/// rejecting sink.
pub fn from_deterministic(tba: &Tba) -> Dpa {
    let n = tba.n_states;
    let l = tba.n_letters;
    let sink = n as u32;
    let mut succ = Vec::with_capacity((n + 1) * l);
    let mut prio = Vec::with_capacity((n + 1) * l);
    for q in 0..n {
        for a in 0..l {
            match tba.edges[q * l + a].first() {
                Some(&(t, acc)) => {
                    succ.push(t);
                    prio.push(if acc { 0 } else { 1 });
                }
                None => {
                    succ.push(sink);
                    prio.push(1);
                }
            }
        }
    }
    for _ in 0..l {
        succ.push(sink);
        prio.push(1);
    }
    Dpa {
        n_states: n + 1,
        initial: tba.initial,
        n_letters: l,
        succ,
        prio,
    }
}
