//! The lower bound: a set of α-vectors, each the value of a plan, with a
//! proven rounding error.
//!
//! **Why it is sound.** Every vector is the value vector of an executable
//! conditional plan, computed in floating point:
//! - the blind vectors ([`blind`]) are the values of "repeat `a` for `k`
//!   steps, then anything": at γ < 1 the iteration starts from the constant
//!   `min R / (1 − γ)`, which every policy's value exceeds; at γ = 1 it
//!   starts from 0, which every policy's value exceeds because rewards are
//!   non-negative there (checked when the solver is created), and it never
//!   divides by `1 − γ`;
//! - a backup ([`LowerBound::backup`]) builds `R_a + γ Σ_o T_a O_{a,o} α_o`
//!   from vectors already in the set: the value of "do `a`, then follow the
//!   plan of `α_o` after observing `o`", valid whatever `α_o` is chosen.
//!
//! So `max_α α · b ≤ V*(b)` in exact arithmetic. Each vector also carries
//! `err`, a bound on how far its computed entries may exceed the plan's exact
//! values: a backup adds the rounding of its own sums (see
//! [`crate::solver::rounding`]) to `γ · mass · max err` of the vectors it
//! used. [`LowerBound::certified`] subtracts `err · ‖b‖₁` and the rounding of
//! the dot product, so the printed lower bound is below the true value of a
//! real policy. At γ = 1 the error grows linearly with the depth of the plan
//! (about 1e-14 per level on our models), not geometrically.
//!
//! Vectors keep increasing ids, so a belief node caching "best vector id `i`
//! found when the newest id was `n`" only compares against vectors newer than
//! `n` (the original SARSOP's timestamps).
//!
//! **Layout.** The values are stored by state, not by vector: one column
//! per state, holding that state's entry of every vector in set order. The
//! hot operation is "the best vector at a new belief", and beliefs are
//! sparse: a column layout reads `|supp(b)|` contiguous runs instead of
//! touching every vector's row at scattered places (a cache miss per
//! entry), and the sums vectorise. The sums are the same, in the same
//! order, so the values are bit for bit those of a row-wise scan.
//!
//! **Sparse vectors** ([`Layout`]). Where a state emits one observation
//! whatever the action (every PRISM POMDP: the observation is a function of
//! the state), the states split into *classes*, one per observation, and a
//! posterior after observation `z` lies in `z`'s class. A vector made at a
//! belief inside one class stores its entries on that class only (its
//! *block*); elsewhere its entry is 0. That is sound at discount 1 only,
//! where every plan's value is ≥ 0 (rewards are non-negative there), so 0
//! is below the plan's value at any state: the vector still bounds the
//! value of its plan from below everywhere. Where beliefs straddle classes,
//! or at γ < 1, vectors are dense (the *dense block*, exactly the layout
//! above). drone-5-3 has 5,044 states in 1,849 classes: a dense vector is
//! 40 KB, a class vector about 22 bytes, and the best vector at a belief
//! scans only the dense block and its class's block. The rejected
//! alternative, per-vector sparse rows (state, value), loses the column
//! scan and needs a search per entry in the backups.
//!
//! **Plan links** are sparse too ([`Successors`]): the observations a
//! backup saw, plus one default for the others; with 1,849 observations a
//! dense link table per vector is 15 KB.

use std::sync::Arc;

use super::alpha::{AlphaPolicy, AlphaVector};
use super::rounding::{dot_with_error_by, l1_up, Magnitudes, UNIT};
use crate::model::Pomdp;

/// No class: the state may emit several observations.
const NONE: u32 = u32::MAX;

/// The block of the dense vectors.
const DENSE: u32 = 0;

/// How the states split into observation classes (see the module doc,
/// "Sparse vectors").
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Layout {
    /// `class_of[s]`: the one observation `s` emits, or `NONE`.
    class_of: Vec<u32>,
    /// `local[s]`: the index of `s` among its class's states.
    local: Vec<u32>,
    /// The states of each class, sorted.
    classes: Vec<Vec<u32>>,
    /// The model's observations.
    observations: usize,
    /// Whether any state has a class.
    any: bool,
}

impl Layout {
    /// No classes: every vector dense.
    pub fn dense(n_states: usize, observations: usize) -> Layout {
        Layout {
            class_of: vec![NONE; n_states],
            local: vec![0; n_states],
            classes: Vec::new(),
            observations,
            any: false,
        }
    }

    /// The classes of `pomdp` at discount 1 (none at γ < 1, where 0 is no
    /// lower bound on a plan's value): state `s` is in class `o` when every
    /// action's observation row at `s` is the single observation `o`.
    pub fn of(pomdp: &Pomdp) -> Layout {
        let n = pomdp.n_states();
        if pomdp.discount < 1.0 {
            return Layout::dense(n, pomdp.n_observations());
        }
        let mut class_of = vec![NONE; n];
        for (s, c) in class_of.iter_mut().enumerate() {
            let mut seen = NONE;
            let mut ok = true;
            for obs in &pomdp.observation_probs {
                let row = obs.row(s);
                let mut positive = row.iter().filter(|&(_, q)| q > 0.0);
                match (positive.next(), positive.next()) {
                    (Some((o, _)), None) if seen == NONE || seen == o => seen = o,
                    _ => ok = false,
                }
            }
            if ok {
                *c = seen;
            }
        }
        let mut classes = vec![Vec::new(); pomdp.n_observations()];
        let mut local = vec![0u32; n];
        for (s, &c) in class_of.iter().enumerate() {
            if c != NONE {
                local[s] = classes[c as usize].len() as u32;
                classes[c as usize].push(s as u32);
            }
        }
        Layout {
            any: class_of.iter().any(|&c| c != NONE),
            class_of,
            local,
            classes,
            observations: pomdp.n_observations(),
        }
    }

    /// The class every state of `b` is in, if there is one.
    pub fn class_of_belief(&self, b: &[(u32, f64)]) -> Option<u32> {
        let c = self.class_of.get(b.first()?.0 as usize).copied()?;
        (c != NONE && b.iter().all(|&(s, _)| self.class_of[s as usize] == c)).then_some(c)
    }

    /// The class of every state of `states`, if they share one.
    pub fn class_of_states(&self, states: &[u32]) -> Option<u32> {
        let c = self.class_of.get(*states.first()? as usize).copied()?;
        (c != NONE && states.iter().all(|&s| self.class_of[s as usize] == c)).then_some(c)
    }

    /// The states of class `c`.
    pub fn class(&self, c: u32) -> &[u32] {
        &self.classes[c as usize]
    }

    /// Whether any state has a class.
    pub fn has_classes(&self) -> bool {
        self.any
    }
}

/// A new vector's entries: dense, or on one class's states.
#[derive(Clone, Debug, PartialEq)]
pub enum Entries {
    /// One entry per state.
    Dense(Vec<f64>),
    /// One entry per state of the class, in its order; 0 elsewhere.
    Class(u32, Vec<f64>),
}

impl Entries {
    /// The largest absolute entry.
    fn amax(&self) -> f64 {
        let v = match self {
            Entries::Dense(v) | Entries::Class(_, v) => v,
        };
        v.iter().fold(0.0f64, |m, x| m.max(x.abs()))
    }
}

/// A [`Successors::default`] that names the set's anchor of each
/// observation ([`LowerBound::set_anchors`]).
pub const ANCHOR: u64 = u64::MAX;

/// Where a plan goes on after each observation: `links` (sorted by
/// observation) where it was chosen, `default` for every other observation
/// (a vector id, or [`ANCHOR`]: the set's anchor of that observation).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Successors {
    /// The vector after an observation not in `links`.
    pub default: u64,
    /// `(observation, vector id)`, sorted by observation.
    pub links: Vec<(u32, u64)>,
}

impl Successors {
    /// The vector after observation `o` ([`ANCHOR`]: the anchor of `o`).
    pub fn get(&self, o: u32) -> u64 {
        match self.links.binary_search_by_key(&o, |l| l.0) {
            Ok(i) => self.links[i].1,
            Err(_) => self.default,
        }
    }

    /// Every vector named ([`ANCHOR`] included).
    fn ids(&self) -> impl Iterator<Item = u64> + '_ {
        std::iter::once(self.default).chain(self.links.iter().map(|l| l.1))
    }
}

/// One vector of the set.
#[derive(Clone, Debug)]
pub struct Alpha {
    /// Creation stamp, strictly increasing in the set.
    pub id: u64,
    /// The plan's first action.
    pub action: u32,
    /// A bound on `computed − exact` over all states.
    pub err: f64,
    /// `max |values|`.
    pub amax: f64,
    /// Where the plan continues; `None` for a blind vector (it repeats its
    /// action).
    pub successors: Option<Successors>,
    /// The belief node of the solver that made it (`u32::MAX`: none), for
    /// the solver's own bookkeeping ([`LowerBound::set_origin`]).
    pub origin: u32,
    /// The class of the belief it was made at (`NONE`: none), so that a
    /// dense vector can become a class vector ([`LowerBound::compact`]).
    hint: u32,
    /// Its block: `DENSE`, or 1 + its class.
    block: u32,
    /// Its position in the block.
    slot: u32,
}

/// Where a vector of a linked family ([`LowerBound::push_family`]) goes on
/// after an observation.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Link {
    /// To another member of the family, by its index there.
    Member(u32),
    /// To a vector already in the set, by id.
    Vector(u64),
    /// To the set's anchor of the observation ([`LowerBound::set_anchors`]).
    Anchor,
}

/// The vectors of one block, by column.
#[derive(Clone, Debug, Default)]
struct Block {
    /// Ids of its vectors, increasing.
    ids: Vec<u64>,
    /// `columns[k][j]`: the entry at the block's `k`-th state of its `j`-th
    /// vector (the dense block: `k` is the state).
    columns: Vec<Vec<f64>>,
}

/// Vectors per step of a scan: small enough that the partial sums stay in
/// L1 while the columns stream past.
const SCAN_CHUNK: usize = 256;

/// `acc[j] = Σ_k p_k · column_k[lo + j]` over `columns = [(column_k, p_k)]`,
/// summed in the order of `k` for every `j` (so bit for bit a row-wise dot
/// product). Eight sums are kept in registers while the columns stream
/// past, rather than one pass over `acc` per column.
fn sums(columns: &[(&[f64], f64)], lo: usize, acc: &mut [f64]) {
    const BLOCK: usize = 8;
    let m = acc.len();
    let mut j = 0;
    while j + BLOCK <= m {
        let mut block = [0.0f64; BLOCK];
        for &(column, p) in columns {
            let c: &[f64; BLOCK] = column[lo + j..lo + j + BLOCK]
                .try_into()
                .expect("a block of BLOCK entries");
            for (x, &v) in block.iter_mut().zip(c) {
                *x += p * v;
            }
        }
        acc[j..j + BLOCK].copy_from_slice(&block);
        j += BLOCK;
    }
    for (k, x) in acc.iter_mut().enumerate().skip(j) {
        *x = columns
            .iter()
            .fold(0.0, |sum, &(column, p)| sum + p * column[lo + k]);
    }
}

/// The α-vector set.
#[derive(Clone, Debug, Default)]
pub struct LowerBound {
    vectors: Vec<Alpha>,
    /// `blocks[0]` the dense vectors, `blocks[1 + c]` those of class `c`.
    blocks: Vec<Block>,
    layout: Arc<Layout>,
    next_id: u64,
    /// Entries stored in all blocks.
    entries: usize,
    /// Links stored in all successor lists.
    links: usize,
    /// The observations plan links are exported for (the layout's, or the
    /// longest choice seen).
    observations: usize,
    /// Per observation, the vector a plan with the [`ANCHOR`] default
    /// continues with (empty: none set), and its position.
    anchors: Vec<u64>,
    anchor_pos: Vec<usize>,
    /// Whether backups make class vectors ([`LowerBound::compact`]).
    sparse: bool,
    /// Set once [`LowerBound::retain_values`] dropped a vector some plan
    /// continued with: the plan links are then incomplete and the policy
    /// is greedy.
    plans_broken: bool,
}

impl LowerBound {
    /// A set holding `vectors` (ids are reassigned), every vector dense.
    pub fn new(vectors: Vec<(u32, Vec<f64>, f64)>) -> LowerBound {
        let mut set = LowerBound::default();
        for (a, v, e) in vectors {
            set.push_blind(a, v, e);
        }
        set
    }

    /// The same set, where vectors made later may be sparse by `layout`'s
    /// classes (built for the same states).
    pub fn with_layout(mut self, layout: Arc<Layout>) -> LowerBound {
        self.observations = self.observations.max(layout.observations);
        if !self.blocks.is_empty() {
            self.blocks
                .resize(1 + layout.classes.len(), Block::default());
        }
        self.layout = layout;
        self
    }

    /// The layout.
    pub fn layout(&self) -> &Arc<Layout> {
        &self.layout
    }

    /// Sets the anchors: per observation, a vector in the set that plans
    /// continue with after an observation they did not choose for
    /// ([`ANCHOR`]). Without anchors every plan names its own default,
    /// which is the node's previous vector: each backup's plan then keeps
    /// every vector the node ever had, and the plan from `b0` is the whole
    /// history (drone-5-3: 53,000 vectors). With the memoryless family as
    /// anchors (Storm's cut-off values), a plan keeps only what it uses.
    pub fn set_anchors(&mut self, anchors: Vec<u64>) {
        self.anchor_pos = anchors
            .iter()
            .map(|&id| self.position(id).expect("an anchor is in the set"))
            .collect();
        self.anchors = anchors;
    }

    /// Whether anchors are set.
    pub fn has_anchors(&self) -> bool {
        !self.anchors.is_empty()
    }

    /// Fills `choice` with each observation's anchor position.
    pub fn anchor_choice(&self, choice: &mut [usize]) {
        choice.copy_from_slice(&self.anchor_pos[..choice.len()]);
    }

    /// The anchor position of observation `o`.
    pub fn anchor_position(&self, o: u32) -> usize {
        self.anchor_pos[o as usize]
    }

    /// Adds the vector of the blind plan "repeat `action`" and returns its id.
    pub fn push_blind(&mut self, action: u32, values: Vec<f64>, err: f64) -> u64 {
        self.push(action, Entries::Dense(values), err, None)
    }

    /// Adds a linked family: vector `k` is the plan "do `actions[k]`, then
    /// after observation `o` continue as `links[k]` says" (members may
    /// link to one another in cycles; see `graph_plan.rs`). Every
    /// `Link::Vector` must name a vector in the set. Returns the ids.
    pub fn push_family(
        &mut self,
        actions: &[u32],
        values: Vec<Entries>,
        err: f64,
        links: &[(Link, Vec<(u32, Link)>)],
    ) -> Vec<u64> {
        let base = self.next_id;
        let ids: Vec<u64> = (0..actions.len() as u64).map(|k| base + k).collect();
        let id = |link: &Link| match *link {
            Link::Member(j) => base + j as u64,
            Link::Vector(id) => id,
            Link::Anchor => ANCHOR,
        };
        for ((&a, v), (default, l)) in actions.iter().zip(values).zip(links) {
            let successors = Successors {
                default: id(default),
                links: l.iter().map(|(o, link)| (*o, id(link))).collect(),
            };
            if let Some(last) = successors.links.last() {
                self.observations = self.observations.max(last.0 as usize + 1);
            }
            self.push(a, v, err, Some(successors));
        }
        ids
    }

    /// Adds the vector a [`LowerBound::backup`] with `choice` computed (its
    /// plan continues with `choice[o]` after observation `o`; `default` is
    /// the position most observations were given, `None` for the anchors:
    /// see [`LowerBound::anchor_choice`]) and returns its id.
    pub fn push_backup(
        &mut self,
        action: u32,
        values: Entries,
        err: f64,
        choice: &[usize],
        default: Option<usize>,
    ) -> u64 {
        let is_default = |o: usize, c: usize| match default {
            Some(d) => c == d,
            None => c == self.anchor_pos[o],
        };
        let links = choice
            .iter()
            .enumerate()
            .filter(|&(o, &c)| !is_default(o, c))
            .map(|(o, &c)| (o as u32, self.vectors[c].id))
            .collect();
        let successors = Successors {
            default: default.map_or(ANCHOR, |d| self.vectors[d].id),
            links,
        };
        self.observations = self.observations.max(choice.len());
        self.push(action, values, err, Some(successors))
    }

    fn push(
        &mut self,
        action: u32,
        values: Entries,
        err: f64,
        successors: Option<Successors>,
    ) -> u64 {
        let amax = values.amax();
        let id = self.next_id;
        self.next_id += 1;
        if self.blocks.is_empty() {
            let n = match &values {
                Entries::Dense(v) => v.len(),
                Entries::Class(..) => self.layout.class_of.len(),
            };
            self.blocks = vec![Block::default(); 1 + self.layout.classes.len()];
            self.blocks[0].columns = vec![Vec::new(); n];
        }
        let (block, values) = match values {
            Entries::Dense(v) => (DENSE, v),
            Entries::Class(c, v) => (1 + c, v),
        };
        let b = &mut self.blocks[block as usize];
        if b.columns.is_empty() {
            b.columns = vec![Vec::new(); values.len()];
        }
        debug_assert_eq!(values.len(), b.columns.len(), "one entry per state");
        self.entries += values.len();
        for (column, x) in b.columns.iter_mut().zip(values) {
            column.push(x);
        }
        let slot = b.ids.len() as u32;
        b.ids.push(id);
        self.links += successors.as_ref().map_or(0, |s| s.links.len() + 1);
        self.vectors.push(Alpha {
            id,
            action,
            err,
            amax,
            successors,
            origin: u32::MAX,
            hint: NONE,
            block,
            slot,
        });
        id
    }

    /// Records that the vector `id` was made at the solver's belief node
    /// `node`, a belief in class `class` (no effect on values or plans).
    pub fn set_origin(&mut self, id: u64, node: u32, class: Option<u32>) {
        if let Some(i) = self.position(id) {
            self.vectors[i].origin = node;
            self.vectors[i].hint = class.unwrap_or(NONE);
        }
    }

    /// Whether backups should make class vectors (see [`LowerBound::compact`]).
    pub fn is_sparse(&self) -> bool {
        self.sparse
    }

    /// Turns every dense vector made at a belief of one class into a
    /// vector of that class, and asks for class vectors from now on: the
    /// entries it drops become 0, below its plan's value there (discount
    /// 1), so each vector still bounds its plan from below and the plans do
    /// not change. The memory a dense vector held (`|S|` entries) shrinks
    /// to its class's. Cached best vectors at beliefs of other classes may
    /// now be worth less: the caller rescans them.
    pub fn compact(&mut self) {
        self.sparse = true;
        if !self.layout.has_classes() || self.blocks.is_empty() {
            return;
        }
        let values: Vec<Entries> = (0..self.vectors.len())
            .map(|i| {
                let v = &self.vectors[i];
                if v.block == DENSE && v.hint != NONE {
                    let c = v.hint;
                    Entries::Class(
                        c,
                        self.layout
                            .class(c)
                            .iter()
                            .map(|&s| self.entry(i, s))
                            .collect(),
                    )
                } else if v.block == DENSE {
                    Entries::Dense(self.values(i))
                } else {
                    let b = &self.blocks[v.block as usize];
                    Entries::Class(
                        v.block - 1,
                        b.columns.iter().map(|c| c[v.slot as usize]).collect(),
                    )
                }
            })
            .collect();
        let n = self.blocks[0].columns.len();
        self.blocks = vec![Block::default(); 1 + self.layout.classes.len()];
        self.blocks[0].columns = vec![Vec::new(); n];
        self.entries = 0;
        for (v, e) in self.vectors.iter_mut().zip(values) {
            let (block, x) = match e {
                Entries::Dense(x) => (DENSE, x),
                Entries::Class(c, x) => (1 + c, x),
            };
            let b = &mut self.blocks[block as usize];
            if b.columns.is_empty() {
                b.columns = vec![Vec::new(); x.len()];
            }
            self.entries += x.len();
            for (column, y) in b.columns.iter_mut().zip(x) {
                column.push(y);
            }
            v.block = block;
            v.slot = b.ids.len() as u32;
            b.ids.push(v.id);
        }
    }

    /// The number of vectors.
    pub fn len(&self) -> usize {
        self.vectors.len()
    }

    /// Whether the set is empty.
    pub fn is_empty(&self) -> bool {
        self.vectors.is_empty()
    }

    /// The id the next vector will get: every vector in the set is older.
    pub fn stamp(&self) -> u64 {
        self.next_id
    }

    /// The vectors, oldest first.
    pub fn vectors(&self) -> &[Alpha] {
        &self.vectors
    }

    /// The vector with `id`, if it was not pruned.
    pub fn get(&self, id: u64) -> Option<&Alpha> {
        self.position(id).map(|i| &self.vectors[i])
    }

    /// The position of the vector with `id` in [`LowerBound::vectors`], if
    /// it was not pruned.
    pub fn position(&self, id: u64) -> Option<usize> {
        self.vectors.binary_search_by_key(&id, |v| v.id).ok()
    }

    /// The entry at state `s` of the vector at position `i`.
    pub fn entry(&self, i: usize, s: u32) -> f64 {
        let v = &self.vectors[i];
        let b = &self.blocks[v.block as usize];
        if v.block == DENSE {
            b.columns[s as usize][v.slot as usize]
        } else if self.layout.class_of[s as usize] == v.block - 1 {
            b.columns[self.layout.local[s as usize] as usize][v.slot as usize]
        } else {
            0.0
        }
    }

    /// The values of the vector at position `i`, per state.
    pub fn values(&self, i: usize) -> Vec<f64> {
        let n = self.layout.class_of.len().max(self.blocks[0].columns.len());
        let v = &self.vectors[i];
        if v.block == DENSE {
            return (0..n as u32).map(|s| self.entry(i, s)).collect();
        }
        let mut out = vec![0.0; n];
        let b = &self.blocks[v.block as usize];
        for (k, &s) in self.layout.class(v.block - 1).iter().enumerate() {
            out[s as usize] = b.columns[k][v.slot as usize];
        }
        out
    }

    /// Bytes held by the set (an upper estimate: vectors, entries, links).
    pub fn bytes(&self) -> usize {
        self.vectors.capacity() * std::mem::size_of::<Alpha>()
            + self.entries * 8
            + self.vectors.len() * 8
            + self.links * 12
            + self.blocks.len() * std::mem::size_of::<Block>()
    }

    /// Stored entries (dense vectors count every state).
    pub fn n_entries(&self) -> usize {
        self.entries
    }

    /// The best vector at `b` among those with id ≥ `since`, starting from
    /// the cached `(id, value)`; a full scan when the cached vector is gone.
    /// Ties keep the older vector.
    pub fn best_since(
        &self,
        b: &[(u32, f64)],
        since: u64,
        cached: Option<(u64, f64)>,
    ) -> (u64, f64) {
        let (mut best, since) = match cached {
            Some((id, v)) if self.get(id).is_some() => ((id, v), since),
            _ => ((u64::MAX, f64::NEG_INFINITY), 0),
        };
        if self.blocks.is_empty() {
            return best;
        }
        // The dense block, then the blocks of `b`'s classes, each with the
        // columns of `b`'s states in it.
        let mut columns: Vec<(&[f64], f64)> = b
            .iter()
            .map(|&(s, p)| (self.blocks[0].columns[s as usize].as_slice(), p))
            .collect();
        self.scan(&self.blocks[0], &columns, since, &mut best);
        if !self.layout.has_classes() {
            return best;
        }
        let mut done: Vec<u32> = Vec::new();
        for &(s, _) in b {
            let c = self.layout.class_of[s as usize];
            if c == NONE || done.contains(&c) {
                continue;
            }
            done.push(c);
            let block = &self.blocks[1 + c as usize];
            if block.ids.is_empty() {
                continue;
            }
            columns.clear();
            columns.extend(
                b.iter()
                    .filter(|&&(t, _)| self.layout.class_of[t as usize] == c)
                    .map(|&(t, p)| {
                        let k = self.layout.local[t as usize] as usize;
                        (block.columns[k].as_slice(), p)
                    }),
            );
            self.scan(block, &columns, since, &mut best);
        }
        best
    }

    /// The best of `block`'s vectors with id ≥ `since` at the belief whose
    /// weighted columns are `columns`, folded into `best`.
    fn scan(&self, block: &Block, columns: &[(&[f64], f64)], since: u64, best: &mut (u64, f64)) {
        let start = block.ids.partition_point(|&id| id < since);
        let mut acc = [0.0f64; SCAN_CHUNK];
        let mut lo = start;
        while lo < block.ids.len() {
            let hi = (lo + SCAN_CHUNK).min(block.ids.len());
            let acc = &mut acc[..hi - lo];
            sums(columns, lo, acc);
            for (&id, &x) in block.ids[lo..hi].iter().zip(acc.iter()) {
                if x > best.1 || best.0 == u64::MAX || (x == best.1 && id < best.0) {
                    *best = (id, x);
                }
            }
            lo = hi;
        }
    }

    /// The largest entry at state `s` over the set (computed, not
    /// certified: for ranking, never a bound); `−∞` when empty.
    pub fn best_at_state(&self, s: u32) -> f64 {
        let Some(dense) = self.blocks.first() else {
            return f64::NEG_INFINITY;
        };
        let mut best = dense
            .columns
            .get(s as usize)
            .map_or(f64::NEG_INFINITY, |c| {
                c.iter().copied().fold(f64::NEG_INFINITY, f64::max)
            });
        let c = self
            .layout
            .class_of
            .get(s as usize)
            .copied()
            .unwrap_or(NONE);
        if c != NONE {
            let block = &self.blocks[1 + c as usize];
            if let Some(col) = block.columns.get(self.layout.local[s as usize] as usize) {
                best = col.iter().copied().fold(best, f64::max);
            }
            if !block.ids.is_empty() {
                // Vectors of other classes are 0 at `s`.
                best = best.max(0.0);
            }
        }
        best
    }

    /// A certified lower bound at `b` from the vector `id`: its computed
    /// value minus its rounding error and that of the dot product.
    pub fn certified(&self, id: u64, b: &[(u32, f64)]) -> f64 {
        match self.position(id) {
            Some(i) => {
                let v = &self.vectors[i];
                let (x, e) = dot_with_error_by(b, |s| self.entry(i, s));
                x - e - v.err * l1_up(b) - f64::MIN_POSITIVE
            }
            None => f64::NEG_INFINITY,
        }
    }

    /// The closure of the vectors at `roots` (positions): every vector
    /// their plans continue with, as positions in increasing order.
    fn closure(&self, roots: impl IntoIterator<Item = usize>) -> Vec<bool> {
        let mut kept = vec![false; self.vectors.len()];
        let mut anchored = false;
        let mut stack: Vec<usize> = Vec::new();
        for i in roots {
            if !kept[i] {
                kept[i] = true;
                stack.push(i);
            }
        }
        // A worklist, not one pass from the newest down: a linked family
        // ([`LowerBound::push_family`]) has links to newer vectors too.
        while let Some(i) = stack.pop() {
            if let Some(next) = &self.vectors[i].successors {
                for id in next.ids() {
                    if id == ANCHOR {
                        if !anchored {
                            anchored = true;
                            for &j in &self.anchor_pos {
                                if !kept[j] {
                                    kept[j] = true;
                                    stack.push(j);
                                }
                            }
                        }
                    } else if let Some(j) = self.position(id) {
                        if !kept[j] {
                            kept[j] = true;
                            stack.push(j);
                        }
                    }
                }
            }
        }
        kept
    }

    /// Keeps the vectors whose ids `keep` says to keep, and every vector
    /// their plans continue with (so each kept vector stays an executable
    /// plan).
    pub fn retain(&mut self, mut keep: impl FnMut(u64) -> bool) {
        let mut roots: Vec<usize> = (0..self.vectors.len())
            .filter(|&i| keep(self.vectors[i].id))
            .collect();
        roots.extend(self.anchor_pos.iter().copied());
        let kept = self.closure(roots);
        self.keep(&kept);
    }

    /// Keeps the vectors at the positions where `kept` holds, in order.
    fn keep(&mut self, kept: &[bool]) {
        let mut flags: Vec<Vec<bool>> = vec![Vec::new(); self.blocks.len()];
        for (v, &k) in self.vectors.iter().zip(kept) {
            flags[v.block as usize].push(k);
        }
        for (block, flags) in self.blocks.iter_mut().zip(&flags) {
            if flags.iter().all(|&k| k) {
                continue;
            }
            let mut f = flags.iter();
            block.ids.retain(|_| *f.next().unwrap_or(&true));
            for column in &mut block.columns {
                let mut f = flags.iter();
                self.entries -= column.len();
                column.retain(|_| *f.next().unwrap_or(&true));
                self.entries += column.len();
            }
        }
        let mut f = kept.iter();
        self.vectors.retain(|_| *f.next().unwrap_or(&true));
        let anchors = std::mem::take(&mut self.anchors);
        if !anchors.is_empty() {
            self.set_anchors(anchors);
        }
        let mut next_slot = vec![0u32; self.blocks.len()];
        self.links = 0;
        for v in &mut self.vectors {
            v.slot = next_slot[v.block as usize];
            next_slot[v.block as usize] += 1;
            self.links += v.successors.as_ref().map_or(0, |s| s.links.len() + 1);
        }
    }

    /// Keeps the vectors whose ids `keep` says to keep, and nothing else:
    /// every kept vector is still the value of a plan (so the bound stays
    /// valid), but plans may now continue with vectors that are gone, so
    /// the exported policy acts greedily ([`AlphaPolicy::successors`] empty).
    /// The original SARSOP's pruning; for γ < 1, where greedy acting on the
    /// vectors is the usual policy, it keeps the set small.
    pub fn retain_values(&mut self, mut keep: impl FnMut(u64) -> bool) {
        let before = self.vectors.len();
        let kept: Vec<bool> = self.vectors.iter().map(|v| keep(v.id)).collect();
        self.keep(&kept);
        if self.vectors.len() < before {
            self.plans_broken = true;
        }
    }

    /// The point-based backup of the vectors chosen per observation:
    /// `α(s) = R(s,a) + γ Σ_{s'} T(s'|s,a) Σ_o O(o|s',a) α_{choice[o]}(s')`,
    /// dense, or on class `class` only (see the module doc: at discount 1).
    ///
    /// `choice[o]` indexes [`LowerBound::vectors`]; `g` is scratch of length
    /// `|S|`. Returns the values and their error bound.
    pub fn backup(
        &self,
        pomdp: &Pomdp,
        mags: &Magnitudes,
        a: u32,
        choice: &[usize],
        class: Option<u32>,
        g: &mut [f64],
    ) -> (Entries, f64) {
        let gamma = pomdp.discount;
        let obs = &pomdp.observation_probs[a as usize];
        let t = &pomdp.transitions[a as usize];
        let rewards = &pomdp.rewards[a as usize];
        let future = |s2: u32| -> f64 {
            obs.row(s2 as usize)
                .iter()
                .map(|(o, q)| q * self.entry(choice[o as usize], s2))
                .sum()
        };
        let values = match class {
            None => {
                for (s2, cell) in g.iter_mut().enumerate() {
                    *cell = future(s2 as u32);
                }
                Entries::Dense(
                    (0..pomdp.n_states())
                        .map(|s| rewards[s] + gamma * t.row(s).dot(g))
                        .collect(),
                )
            }
            Some(c) => Entries::Class(
                c,
                self.layout
                    .class(c)
                    .iter()
                    .map(|&s| {
                        let row = t.row(s as usize);
                        let sum: f64 = row.iter().map(|(s2, p)| p * future(s2)).sum();
                        rewards[s as usize] + gamma * sum
                    })
                    .collect(),
            ),
        };
        let (mut amax, mut err) = (0.0f64, 0.0f64);
        for &c in choice {
            amax = amax.max(self.vectors[c].amax);
            err = err.max(self.vectors[c].err);
        }
        let err =
            mags.alpha_backup_error(gamma, amax) + gamma * mags.mass * err * (1.0 + 4.0 * UNIT);
        (values, err)
    }

    /// The entries of a vector known on `support` (sorted) only, 0
    /// elsewhere: on the class of `support` when it has one (discount 1),
    /// else dense over `n` states.
    pub fn entries_on(&self, support: &[u32], values: &[f64], n: usize) -> Entries {
        match self.layout.class_of_states(support) {
            Some(c) => {
                let mut v = vec![0.0; self.layout.class(c).len()];
                for (&s, &x) in support.iter().zip(values) {
                    v[self.layout.local[s as usize] as usize] = x;
                }
                Entries::Class(c, v)
            }
            None => {
                let mut v = vec![0.0; n];
                for (&s, &x) in support.iter().zip(values) {
                    v[s as usize] = x;
                }
                Entries::Dense(v)
            }
        }
    }

    /// The lower-bound policy: the vectors and their plan links (none once
    /// pruning broke a plan: the policy is then greedy), without the
    /// bookkeeping.
    pub fn policy(&self) -> AlphaPolicy {
        self.export(&vec![true; self.vectors.len()])
    }

    /// The plan of the vector `id` alone: it and every vector its plan
    /// continues with (the whole policy when the plans are broken).
    pub fn plan_of(&self, id: u64) -> AlphaPolicy {
        match self.position(id) {
            Some(i) if !self.plans_broken => self.export(&self.closure([i])),
            _ => self.policy(),
        }
    }

    /// The vectors at the positions where `kept` holds (closed under the
    /// plan links unless the plans are broken), as a policy. Linear in the
    /// exported vectors times `|S| + |O|`.
    fn export(&self, kept: &[bool]) -> AlphaPolicy {
        let positions: Vec<usize> = (0..self.vectors.len()).filter(|&i| kept[i]).collect();
        let vectors = positions
            .iter()
            .map(|&i| AlphaVector {
                action: self.vectors[i].action,
                values: self.values(i),
            })
            .collect();
        if self.plans_broken {
            return AlphaPolicy {
                vectors,
                successors: Vec::new(),
            };
        }
        let n_obs = self.observations;
        // The index in the export of every kept vector, by position.
        let mut index = vec![u32::MAX; self.vectors.len()];
        for (k, &i) in positions.iter().enumerate() {
            index[i] = k as u32;
        }
        let of = |id: u64| -> u32 {
            let i = self.position(id).expect("retain keeps every successor");
            let k = index[i];
            debug_assert!(k != u32::MAX, "the export is closed under the plan links");
            k
        };
        let anchors: Vec<u32> = self.anchor_pos.iter().map(|&i| index[i]).collect();
        let successors = positions
            .iter()
            .map(|&i| {
                self.vectors[i].successors.as_ref().map(|next| {
                    let mut row = if next.default == ANCHOR {
                        anchors[..n_obs].to_vec()
                    } else {
                        vec![of(next.default); n_obs]
                    };
                    for &(o, id) in &next.links {
                        if (o as usize) < n_obs {
                            row[o as usize] = of(id);
                        }
                    }
                    row
                })
            })
            .collect();
        AlphaPolicy {
            vectors,
            successors,
        }
    }
}

/// The blind-policy vectors, one per action: `α_a ← R_a + γ T_a α_a`,
/// iterated from a valid start (see the module doc) until the largest change
/// is below `tolerance` or after `max_iterations` (a count, never the
/// clock: see `run.rs`).
pub fn blind(
    pomdp: &Pomdp,
    mags: &Magnitudes,
    tolerance: f64,
    max_iterations: usize,
) -> LowerBound {
    let n = pomdp.n_states();
    let gamma = pomdp.discount;
    let (start, start_err) = if gamma < 1.0 {
        let min_r = pomdp
            .rewards
            .iter()
            .flatten()
            .fold(f64::INFINITY, |m, &r| m.min(r));
        let c = min_r / (1.0 - gamma);
        (c, c.abs() * 8.0 * UNIT)
    } else {
        (0.0, 0.0)
    };
    let mut set = LowerBound::default();
    let mut next = vec![0.0; n];
    for a in 0..pomdp.n_actions() {
        let t = &pomdp.transitions[a];
        let r = &pomdp.rewards[a];
        let mut alpha = vec![start; n];
        let mut err = start_err;
        for _ in 0..max_iterations {
            let amax = alpha.iter().fold(0.0f64, |m, x| m.max(x.abs()));
            let mut change = 0.0f64;
            for (s, cell) in next.iter_mut().enumerate() {
                *cell = r[s] + gamma * t.row(s).dot(&alpha);
                change = change.max((*cell - alpha[s]).abs());
            }
            std::mem::swap(&mut alpha, &mut next);
            err =
                mags.alpha_backup_error(gamma, amax) + gamma * mags.mass * err * (1.0 + 4.0 * UNIT);
            if change <= tolerance {
                break;
            }
        }
        set.push_blind(a as u32, alpha, err);
    }
    set
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use crate::model::SparseMatrix;

    /// State 0 retries: action 0 ends in `done` (state 1) with 1/2, paying
    /// its probability, else stays; action 1 stays. Observation 0 at
    /// state 0, observation 1 at `done`. Also the model of the
    /// `graph_plan` and `memoryless` tests.
    pub(crate) fn retry() -> Pomdp {
        let stay = SparseMatrix::from_rows(2, vec![vec![(0, 1.0)], vec![(1, 1.0)]]);
        let go = SparseMatrix::from_rows(2, vec![vec![(0, 0.5), (1, 0.5)], vec![(1, 1.0)]]);
        let obs = SparseMatrix::from_rows(2, vec![vec![(0, 1.0)], vec![(1, 1.0)]]);
        Pomdp {
            states: vec!["s".into(), "done".into()],
            actions: vec!["go".into(), "wait".into()],
            observations: vec!["here".into(), "end".into()],
            discount: 1.0,
            transitions: vec![go, stay],
            observation_probs: vec![obs.clone(), obs],
            rewards: vec![vec![0.5, 0.0], vec![0.0, 0.0]],
            initial: vec![(0, 1.0)],
            ..Pomdp::default()
        }
    }

    /// The best vector by rows, as the set stored it before the columns:
    /// the reference the column scan must match bit for bit.
    fn best_by_rows(rows: &[(u64, Vec<f64>)], b: &[(u32, f64)]) -> (u64, f64) {
        let mut best = (u64::MAX, f64::NEG_INFINITY);
        for (id, values) in rows {
            let x: f64 = b.iter().map(|&(s, p)| p * values[s as usize]).sum();
            if x > best.1 || best.0 == u64::MAX {
                best = (*id, x);
            }
        }
        best
    }

    #[test]
    fn the_column_scan_is_the_row_scan_before_and_after_pruning() {
        use rand::{Rng, SeedableRng};
        let mut rng = rand::rngs::StdRng::seed_from_u64(7);
        let n = 37;
        let mut set = LowerBound::default();
        let mut rows = Vec::new();
        // More vectors than a scan chunk and a block, not a multiple of
        // either; every tenth a copy of the previous one (ties keep the
        // older vector).
        for k in 0..613 {
            let values: Vec<f64> = if k % 10 == 9 {
                rows.last()
                    .map(|(_, v): &(u64, Vec<f64>)| v.clone())
                    .expect("k > 0")
            } else {
                (0..n).map(|_| rng.random_range(0.0..1.0)).collect()
            };
            let id = set.push_blind(k % 3, values.clone(), 0.0);
            rows.push((id, values));
        }
        let beliefs: Vec<Vec<(u32, f64)>> = (0..50)
            .map(|_| {
                let mut b: Vec<(u32, f64)> = Vec::new();
                for s in 0..n as u32 {
                    if rng.random_bool(0.3) {
                        b.push((s, rng.random_range(0.01..1.0)));
                    }
                }
                let total: f64 = b.iter().map(|x| x.1).sum();
                b.iter_mut().for_each(|x| x.1 /= total);
                b
            })
            .filter(|b| !b.is_empty())
            .collect();
        let check = |set: &LowerBound, rows: &[(u64, Vec<f64>)]| {
            for b in &beliefs {
                let got = set.best_since(b, 0, None);
                let want = best_by_rows(rows, b);
                assert_eq!(got.0, want.0);
                assert_eq!(got.1.to_bits(), want.1.to_bits());
                let i = set.position(got.0).expect("in the set");
                assert_eq!(set.values(i), rows.iter().find(|r| r.0 == got.0).unwrap().1);
            }
        };
        check(&set, &rows);
        // Incremental: from a cached vector, only newer ones are read.
        let b = &beliefs[0];
        let (id, v) = best_by_rows(&rows[..300], b);
        assert_eq!(
            set.best_since(b, rows[300].0, Some((id, v))),
            best_by_rows(&rows, b)
        );
        // Pruning compacts the columns with the vectors.
        set.retain_values(|id| id % 3 != 1);
        rows.retain(|r| r.0 % 3 != 1);
        assert_eq!(set.len(), rows.len());
        check(&set, &rows);
    }

    #[test]
    fn pruning_keeps_a_linked_family_whole() {
        // A memoryless family over three observations: vector z continues
        // with vector o after observation o, so every member links to every
        // other, newer members included.
        let mut set = LowerBound::new(vec![(0, vec![0.0, 0.0], 0.0)]);
        let every = |k: u32| {
            (
                Link::Member(0),
                (0..3)
                    .filter(|&o| o != 0)
                    .map(|o| (o, Link::Member(o)))
                    .chain([(k, Link::Member(k))])
                    .collect::<std::collections::BTreeMap<_, _>>()
                    .into_iter()
                    .collect(),
            )
        };
        let ids = set.push_family(
            &[0, 1, 0],
            vec![
                Entries::Dense(vec![0.1, 0.0]),
                Entries::Dense(vec![0.2, 0.0]),
                Entries::Dense(vec![0.3, 0.0]),
            ],
            0.0,
            &[every(0), every(1), every(2)],
        );
        let first = ids[0];
        set.retain(|v| v == first);
        assert_eq!(
            set.len(),
            3,
            "the family stays whole, the blind vector goes"
        );
        let p = set.policy();
        assert!(p.has_plans());
    }

    #[test]
    fn pruning_keeps_the_vectors_plans_continue_with() {
        let mut set = LowerBound::new(vec![(0, vec![0.0, 0.0], 0.0), (1, vec![0.5, 0.0], 0.0)]);
        // A plan that continues with vector 1 after observation 0 and vector 0 after 1.
        let id = set.push_backup(1, Entries::Dense(vec![0.6, 0.2]), 0.0, &[1, 0], Some(0));
        let newest = set.push_backup(0, Entries::Dense(vec![0.7, 0.3]), 0.0, &[2, 2], Some(2));
        set.retain(|v| v == newest);
        assert_eq!(set.len(), 4, "the whole plan of the newest vector stays");
        set.retain(|v| v == id);
        assert_eq!(
            set.len(),
            3,
            "the newest vector goes, the plan of `id` stays"
        );
        let p = set.policy();
        assert!(p.has_plans());
        assert_eq!(p.successors[2], Some(vec![1, 0]));
        assert_eq!(p.next(2, 0), 1);
        assert_eq!(p.next(1, 0), 1, "a blind vector repeats itself");
    }

    #[test]
    fn pruning_without_plans_makes_the_policy_greedy() {
        let mut set = LowerBound::new(vec![(0, vec![0.0, 0.0], 0.0), (1, vec![0.5, 0.0], 0.0)]);
        let id = set.push_backup(1, Entries::Dense(vec![0.6, 0.2]), 0.0, &[1, 0], Some(0));
        set.retain_values(|v| v == id || v == 0);
        assert_eq!(set.len(), 2, "vector 1, which the plan uses, is gone");
        let p = set.policy();
        assert!(!p.has_plans(), "links to a pruned vector are not exported");
        assert_eq!(p.action(&[(0, 1.0)]), 1);
        // Nothing pruned: the plans stay.
        let mut whole = LowerBound::new(vec![(0, vec![0.0, 0.0], 0.0)]);
        whole.push_backup(0, Entries::Dense(vec![0.1, 0.1]), 0.0, &[0, 0], Some(0));
        whole.retain_values(|_| true);
        assert!(whole.policy().has_plans());
    }

    #[test]
    fn class_vectors_scan_as_their_dense_expansions() {
        use rand::{Rng, SeedableRng};
        let mut rng = rand::rngs::StdRng::seed_from_u64(11);
        // 14 states: classes 0..4 of three states each, two without class.
        let class_of: Vec<u32> = (0..14u32)
            .map(|s| if s < 12 { s % 4 } else { NONE })
            .collect();
        let mut classes = vec![Vec::new(); 4];
        let mut local = vec![0u32; 14];
        for (s, &c) in class_of.iter().enumerate() {
            if c != NONE {
                local[s] = classes[c as usize].len() as u32;
                classes[c as usize].push(s as u32);
            }
        }
        let layout = Layout {
            class_of,
            local,
            classes,
            observations: 4,
            any: true,
        };
        let mut set = LowerBound::default().with_layout(Arc::new(layout));
        for k in 0..300u32 {
            let entries = if k % 5 == 0 {
                Entries::Dense((0..14).map(|_| rng.random_range(0.0..1.0)).collect())
            } else {
                Entries::Class(k % 4, (0..3).map(|_| rng.random_range(0.0..1.0)).collect())
            };
            set.push(k % 2, entries, 0.0, None);
        }
        let dense: Vec<(u64, Vec<f64>)> = (0..set.len())
            .map(|i| (set.vectors()[i].id, set.values(i)))
            .collect();
        assert_eq!(dense[1].1[0], 0.0, "a class-1 vector is 0 on class 0");
        let check = |set: &LowerBound, dense: &[(u64, Vec<f64>)], rng: &mut rand::rngs::StdRng| {
            for _ in 0..60 {
                // Within one class, or across classes and unclassified states.
                let mut b: Vec<(u32, f64)> = Vec::new();
                let one = rng.random_bool(0.5);
                let c = rng.random_range(0..4u32);
                for s in 0..14u32 {
                    let inside = if one { s < 12 && s % 4 == c } else { true };
                    if inside && rng.random_bool(0.6) {
                        b.push((s, rng.random_range(0.01..1.0)));
                    }
                }
                if b.is_empty() {
                    continue;
                }
                let (id, v) = set.best_since(&b, 0, None);
                let want = dense
                    .iter()
                    .map(|(id, x)| (*id, b.iter().map(|&(s, p)| p * x[s as usize]).sum::<f64>()))
                    .fold(
                        (u64::MAX, f64::NEG_INFINITY),
                        |m, x| if x.1 > m.1 { x } else { m },
                    );
                assert!((v - want.1).abs() <= 1e-12, "{v} vs {want:?}");
                assert!(set.certified(id, &b) <= v);
                let i = set.position(id).expect("in the set");
                let x: f64 = b.iter().map(|&(s, p)| p * set.entry(i, s)).sum();
                assert!((x - v).abs() <= 1e-12);
            }
        };
        check(&set, &dense, &mut rng);
        set.retain_values(|id| id % 3 != 1);
        let dense: Vec<(u64, Vec<f64>)> = dense.into_iter().filter(|d| d.0 % 3 != 1).collect();
        assert_eq!(set.len(), dense.len());
        for (i, d) in dense.iter().enumerate() {
            assert_eq!(set.values(i), d.1, "compaction keeps every entry");
        }
        check(&set, &dense, &mut rng);
        assert_eq!(
            set.n_entries(),
            dense
                .iter()
                .map(|d| if d.0 % 5 == 0 { 14 } else { 3 })
                .sum::<usize>()
        );
    }
}
