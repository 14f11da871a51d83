//! Sparse beliefs: the Bayes update, the per-observation split and a store
//! that interns beliefs.
//!
//! A belief is a [`Distribution`]: `(state, probability)` pairs sorted by
//! state. Products reach ~50,000 states while a belief rarely has more than a
//! few hundred non-zeros, so nothing here is dense in `|S|` except one scratch
//! vector, allocated once in [`Splitter::new`] and cleared through its
//! touched list after each use.
//!
//! [`Splitter::split`] computes, for a belief `b` and an action `a`, every
//! observation `o` with `p(o | b, a) > 0` and its posterior `τ(b, a, o)` in
//! `O(Σ_{s ∈ b} |T_a(s)| · |O_a(s')| + k log k)` time (`k` the successor
//! support). That is the one operation SARSOP's sampling and backups spend
//! their time in.
//!
//! [`BeliefStore`] interns beliefs by a hash of their entries rounded to a
//! tolerance (as Storm's `BeliefManager` does), so identical beliefs reached
//! along different histories share one node: the belief tree becomes a
//! graph. Two beliefs that differ by less than the tolerance but round to
//! different keys stay distinct; that costs memory, never soundness, because
//! every bound is computed for the belief actually stored.

use std::collections::HashMap;

use crate::model::{Distribution, Pomdp};

/// An interned belief: an index into a [`BeliefStore`].
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct BeliefId(pub u32);

/// One outcome of a split: an observation, its probability and where its
/// posterior lies in the splitter's buffer.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Outcome {
    /// The observation.
    pub observation: u32,
    /// `p(o | b, a)`.
    pub probability: f64,
    start: usize,
    end: usize,
}

/// Reusable scratch memory for belief updates (one per solver).
#[derive(Clone, Debug)]
pub struct Splitter {
    dense: Vec<f64>,
    touched: Vec<u32>,
    /// Per observation: the joint `(s', p(s', o))` entries, s' increasing.
    buckets: Vec<Vec<(u32, f64)>>,
    used: Vec<u32>,
    outcomes: Vec<Outcome>,
    posteriors: Vec<(u32, f64)>,
}

impl Splitter {
    /// Allocates scratch memory for `pomdp`.
    pub fn new(pomdp: &Pomdp) -> Splitter {
        Splitter {
            dense: vec![0.0; pomdp.n_states()],
            touched: Vec::new(),
            buckets: vec![Vec::new(); pomdp.n_observations()],
            used: Vec::new(),
            outcomes: Vec::new(),
            posteriors: Vec::new(),
        }
    }

    /// Splits `b` under action `a`: every observation with positive
    /// probability, in increasing order, with its normalised posterior
    /// (read it with [`Splitter::posterior`]).
    pub fn split(&mut self, pomdp: &Pomdp, b: &[(u32, f64)], a: u32) -> &[Outcome] {
        let t = &pomdp.transitions[a as usize];
        let obs = &pomdp.observation_probs[a as usize];
        for &(s, p) in b {
            for (s2, q) in t.row(s as usize).iter() {
                let cell = &mut self.dense[s2 as usize];
                if *cell == 0.0 {
                    self.touched.push(s2);
                }
                *cell += p * q;
            }
        }
        self.touched.sort_unstable();
        for &s2 in &self.touched {
            let w = self.dense[s2 as usize];
            self.dense[s2 as usize] = 0.0;
            if w <= 0.0 {
                continue;
            }
            for (o, q) in obs.row(s2 as usize).iter() {
                let bucket = &mut self.buckets[o as usize];
                if bucket.is_empty() {
                    self.used.push(o);
                }
                bucket.push((s2, w * q));
            }
        }
        self.touched.clear();
        self.used.sort_unstable();
        self.outcomes.clear();
        self.posteriors.clear();
        for &o in &self.used {
            let bucket = &mut self.buckets[o as usize];
            let total: f64 = bucket.iter().map(|&(_, p)| p).sum();
            if total > 0.0 {
                let start = self.posteriors.len();
                self.posteriors.extend(
                    bucket
                        .iter()
                        .filter(|e| e.1 > 0.0)
                        .map(|&(s, p)| (s, p / total)),
                );
                self.outcomes.push(Outcome {
                    observation: o,
                    probability: total,
                    start,
                    end: self.posteriors.len(),
                });
            }
            bucket.clear();
        }
        self.used.clear();
        &self.outcomes
    }

    /// The outcomes of the last [`Splitter::split`].
    pub fn outcomes(&self) -> &[Outcome] {
        &self.outcomes
    }

    /// The posterior belief of `outcome`, from the last split.
    pub fn posterior(&self, outcome: &Outcome) -> &[(u32, f64)] {
        &self.posteriors[outcome.start..outcome.end]
    }
}

/// The Bayes update `τ(b, a, o)`, or `None` when `p(o | b, a) = 0`.
///
/// Allocates a splitter; loops should keep one [`Splitter`] instead.
pub fn update(pomdp: &Pomdp, b: &[(u32, f64)], a: u32, o: u32) -> Option<Distribution> {
    let mut splitter = Splitter::new(pomdp);
    let hit = splitter
        .split(pomdp, b, a)
        .iter()
        .find(|x| x.observation == o)
        .copied()?;
    Some(splitter.posterior(&hit).to_vec())
}

/// Interned beliefs in one flat arena.
#[derive(Clone, Debug)]
pub struct BeliefStore {
    tolerance: f64,
    offsets: Vec<usize>,
    entries: Vec<(u32, f64)>,
    index: HashMap<u64, Vec<BeliefId>>,
}

impl BeliefStore {
    /// An empty store that merges beliefs whose entries agree within
    /// `tolerance` after rounding to multiples of it (`1e-10` is typical).
    pub fn new(tolerance: f64) -> BeliefStore {
        BeliefStore {
            tolerance: if tolerance > 0.0 { tolerance } else { 1e-12 },
            offsets: vec![0],
            entries: Vec::new(),
            index: HashMap::new(),
        }
    }

    /// The number of stored beliefs.
    pub fn len(&self) -> usize {
        self.offsets.len() - 1
    }

    /// Whether the store is empty.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Bytes held (an upper estimate: the arena, the offsets and the
    /// index, a hash map entry counted at 64 bytes).
    pub fn bytes(&self) -> usize {
        self.entries.capacity() * std::mem::size_of::<(u32, f64)>()
            + self.offsets.capacity() * 8
            + self.len() * 64
    }

    /// The stored belief `id`.
    pub fn get(&self, id: BeliefId) -> &[(u32, f64)] {
        let i = id.0 as usize;
        &self.entries[self.offsets[i]..self.offsets[i + 1]]
    }

    /// Interns `b` (sorted, no zeros): returns its id and whether it is new.
    pub fn intern(&mut self, b: &[(u32, f64)]) -> (BeliefId, bool) {
        let key = self.key(b);
        if let Some(ids) = self.index.get(&key) {
            for &id in ids {
                if self.same(self.get(id), b) {
                    return (id, false);
                }
            }
        }
        let id = BeliefId(self.len() as u32);
        self.entries.extend_from_slice(b);
        self.offsets.push(self.entries.len());
        self.index.entry(key).or_default().push(id);
        (id, true)
    }

    fn key(&self, b: &[(u32, f64)]) -> u64 {
        // FNV-1a over (state, rounded probability).
        let mut h: u64 = 0xcbf2_9ce4_8422_2325;
        for &(s, p) in b {
            let q = (p / self.tolerance).round() as i64;
            for word in [s as u64, q as u64] {
                h ^= word;
                h = h.wrapping_mul(0x0100_0000_01b3);
            }
        }
        h
    }

    fn same(&self, x: &[(u32, f64)], y: &[(u32, f64)]) -> bool {
        x.len() == y.len()
            && x.iter()
                .zip(y)
                .all(|(a, b)| a.0 == b.0 && (a.1 - b.1).abs() <= self.tolerance)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::SparseMatrix;

    fn tiger() -> Pomdp {
        let stay = SparseMatrix::identity(2);
        let reset = SparseMatrix::from_rows(2, vec![vec![(0, 0.5), (1, 0.5)]; 2]);
        let hear = SparseMatrix::from_rows(
            2,
            vec![vec![(0, 0.85), (1, 0.15)], vec![(0, 0.15), (1, 0.85)]],
        );
        let blank = SparseMatrix::from_rows(2, vec![vec![(0, 0.5), (1, 0.5)]; 2]);
        Pomdp {
            states: vec!["l".into(), "r".into()],
            actions: vec!["listen".into(), "open-l".into(), "open-r".into()],
            observations: vec!["hl".into(), "hr".into()],
            discount: 0.95,
            transitions: vec![stay, reset.clone(), reset],
            observation_probs: vec![hear, blank.clone(), blank],
            rewards: vec![vec![-1.0, -1.0], vec![-100.0, 10.0], vec![10.0, -100.0]],
            initial: vec![(0, 0.5), (1, 0.5)],
            ..Pomdp::default()
        }
    }

    #[test]
    fn listening_splits_by_bayes_rule() {
        let p = tiger();
        let mut sp = Splitter::new(&p);
        let out = sp.split(&p, &p.initial, 0).to_vec();
        assert_eq!(out.len(), 2);
        assert!((out[0].probability - 0.5).abs() < 1e-15);
        let post = sp.posterior(&out[0]);
        assert_eq!(post.len(), 2);
        assert!((post[0].1 - 0.85).abs() < 1e-15);
        let b = update(&p, &[(0, 0.85), (1, 0.15)], 0, 0).unwrap();
        let expect = 0.85 * 0.85 / (0.85 * 0.85 + 0.15 * 0.15);
        assert!((b[0].1 - expect).abs() < 1e-15);
    }

    #[test]
    fn store_merges_equal_beliefs_only() {
        let mut st = BeliefStore::new(1e-9);
        let (a, new_a) = st.intern(&[(0, 0.5), (3, 0.5)]);
        let (b, new_b) = st.intern(&[(0, 0.5 + 1e-13), (3, 0.5 - 1e-13)]);
        let (c, new_c) = st.intern(&[(0, 0.5), (2, 0.5)]);
        assert!(new_a && !new_b && new_c);
        assert_eq!(a, b);
        assert_ne!(a, c);
        assert_eq!(st.len(), 2);
        assert_eq!(st.get(c), &[(0, 0.5), (2, 0.5)]);
    }
}
