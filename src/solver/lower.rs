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

use web_time::Instant;

use super::alpha::{AlphaPolicy, AlphaVector};
use super::graph_plan;
use super::rounding::{dot_with_error_by, l1_up, Magnitudes, UNIT};
use crate::model::Pomdp;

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
    /// Per observation, the id of the vector this plan continues with;
    /// `None` for a blind vector (it repeats its action).
    pub successors: Option<Vec<u64>>,
}

/// Where a vector of a linked family ([`LowerBound::push_family`]) goes on
/// after an observation.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Link {
    /// To another member of the family, by its index there.
    Member(u32),
    /// To a vector already in the set, by id.
    Vector(u64),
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
    /// `columns[s][i]`: the entry at state `s` of `vectors[i]` (see the
    /// module doc, "Layout").
    columns: Vec<Vec<f64>>,
    next_id: u64,
    /// Set once [`LowerBound::retain_values`] dropped a vector some plan
    /// continued with: the plan links are then incomplete and the policy
    /// is greedy.
    plans_broken: bool,
}

impl LowerBound {
    /// A set holding `vectors` (ids are reassigned).
    pub fn new(vectors: Vec<(u32, Vec<f64>, f64)>) -> LowerBound {
        let mut set = LowerBound::default();
        for (a, v, e) in vectors {
            set.push_blind(a, v, e);
        }
        set
    }

    /// Adds the vector of the blind plan "repeat `action`" and returns its id.
    pub fn push_blind(&mut self, action: u32, values: Vec<f64>, err: f64) -> u64 {
        self.push(action, values, err, None)
    }

    /// Adds the vectors of a memoryless observation policy, one per
    /// observation `z` with `policy[z]` set: "do `policy[z]`, then after
    /// observing `o` continue with the vector of `o`" (see [`memoryless`]).
    /// Returns the ids, `None` where the policy has no action.
    pub fn push_memoryless(
        &mut self,
        policy: &[Option<u32>],
        values: Vec<Vec<f64>>,
        err: f64,
    ) -> Vec<Option<u64>> {
        let mut ids = Vec::with_capacity(policy.len());
        let mut next = self.next_id;
        for a in policy {
            ids.push(a.map(|_| {
                next += 1;
                next - 1
            }));
        }
        // An observation without a vector never follows an action of the
        // family (see `memoryless`): link it to the first vector.
        let first = ids.iter().flatten().copied().next();
        let successors: Vec<u64> = ids.iter().map(|id| id.or(first).unwrap_or(0)).collect();
        for (a, v) in policy.iter().zip(values) {
            if let Some(a) = a {
                self.push(*a, v, err, Some(successors.clone()));
            }
        }
        ids
    }

    /// Adds a linked family: vector `k` is the plan "do `actions[k]`, then
    /// after observation `o` continue as `links[k][o]` says" (members may
    /// link to one another in cycles; see `graph_plan.rs`). Every
    /// `Link::Vector` must name a vector in the set. Returns the ids.
    pub fn push_family(
        &mut self,
        actions: &[u32],
        values: Vec<Vec<f64>>,
        err: f64,
        links: &[Vec<Link>],
    ) -> Vec<u64> {
        let base = self.next_id;
        let ids: Vec<u64> = (0..actions.len() as u64).map(|k| base + k).collect();
        for ((&a, v), l) in actions.iter().zip(values).zip(links) {
            let successors = l
                .iter()
                .map(|link| match *link {
                    Link::Member(j) => base + j as u64,
                    Link::Vector(id) => id,
                })
                .collect();
            self.push(a, v, err, Some(successors));
        }
        ids
    }

    /// Adds the vector a [`LowerBound::backup`] with `choice` computed (its
    /// plan continues with `choice[o]` after observation `o`) and returns its
    /// id.
    pub fn push_backup(
        &mut self,
        action: u32,
        values: Vec<f64>,
        err: f64,
        choice: &[usize],
    ) -> u64 {
        let successors = choice.iter().map(|&c| self.vectors[c].id).collect();
        self.push(action, values, err, Some(successors))
    }

    fn push(
        &mut self,
        action: u32,
        values: Vec<f64>,
        err: f64,
        successors: Option<Vec<u64>>,
    ) -> u64 {
        let amax = values.iter().fold(0.0f64, |m, x| m.max(x.abs()));
        let id = self.next_id;
        self.next_id += 1;
        if self.columns.is_empty() {
            self.columns = vec![Vec::new(); values.len()];
        }
        debug_assert_eq!(values.len(), self.columns.len(), "one entry per state");
        for (column, x) in self.columns.iter_mut().zip(values) {
            column.push(x);
        }
        self.vectors.push(Alpha {
            id,
            action,
            err,
            amax,
            successors,
        });
        id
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
        self.vectors
            .binary_search_by_key(&id, |v| v.id)
            .ok()
            .map(|i| &self.vectors[i])
    }

    /// The position of the vector with `id` in [`LowerBound::vectors`], if
    /// it was not pruned.
    pub fn position(&self, id: u64) -> Option<usize> {
        self.vectors.binary_search_by_key(&id, |v| v.id).ok()
    }

    /// The entries at state `s` of every vector, in set order.
    pub fn column(&self, s: u32) -> &[f64] {
        &self.columns[s as usize]
    }

    /// The values of the vector at position `i`, per state.
    pub fn values(&self, i: usize) -> Vec<f64> {
        self.columns.iter().map(|c| c[i]).collect()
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
        let (mut best, start) = match cached {
            Some((id, v)) if self.get(id).is_some() => {
                let start = self.vectors.partition_point(|x| x.id < since);
                ((id, v), start)
            }
            _ => ((u64::MAX, f64::NEG_INFINITY), 0),
        };
        if start >= self.vectors.len() {
            return best;
        }
        // The columns of `b`'s states, looked up once.
        let columns: Vec<(&[f64], f64)> = b
            .iter()
            .map(|&(s, p)| (self.columns[s as usize].as_slice(), p))
            .collect();
        let mut acc = [0.0f64; SCAN_CHUNK];
        let mut lo = start;
        while lo < self.vectors.len() {
            let hi = (lo + SCAN_CHUNK).min(self.vectors.len());
            let acc = &mut acc[..hi - lo];
            sums(&columns, lo, acc);
            for (v, &x) in self.vectors[lo..hi].iter().zip(acc.iter()) {
                if x > best.1 || best.0 == u64::MAX {
                    best = (v.id, x);
                }
            }
            lo = hi;
        }
        best
    }

    /// The largest entry at state `s` over the set (computed, not
    /// certified: for ranking, never a bound); `−∞` when empty.
    pub fn best_at_state(&self, s: u32) -> f64 {
        self.columns.get(s as usize).map_or(f64::NEG_INFINITY, |c| {
            c.iter().copied().fold(f64::NEG_INFINITY, f64::max)
        })
    }

    /// A certified lower bound at `b` from the vector `id`: its computed
    /// value minus its rounding error and that of the dot product.
    pub fn certified(&self, id: u64, b: &[(u32, f64)]) -> f64 {
        match self.position(id) {
            Some(i) => {
                let v = &self.vectors[i];
                let (x, e) = dot_with_error_by(b, |s| self.columns[s as usize][i]);
                x - e - v.err * l1_up(b) - f64::MIN_POSITIVE
            }
            None => f64::NEG_INFINITY,
        }
    }

    /// Keeps the vectors whose ids `keep` says to keep, and every vector
    /// their plans continue with (so each kept vector stays an executable
    /// plan).
    pub fn retain(&mut self, mut keep: impl FnMut(u64) -> bool) {
        let mut kept: Vec<bool> = self.vectors.iter().map(|v| keep(v.id)).collect();
        // A worklist, not one pass from the newest down: a linked family
        // ([`LowerBound::push_family`]) has links to newer vectors too.
        let mut stack: Vec<usize> = (0..kept.len()).filter(|&i| kept[i]).collect();
        while let Some(i) = stack.pop() {
            if let Some(next) = &self.vectors[i].successors {
                for id in next {
                    if let Ok(j) = self.vectors.binary_search_by_key(id, |v| v.id) {
                        if !kept[j] {
                            kept[j] = true;
                            stack.push(j);
                        }
                    }
                }
            }
        }
        self.keep(&kept);
    }

    /// Keeps the vectors at the positions where `kept` holds, in order.
    fn keep(&mut self, kept: &[bool]) {
        let mut flags = kept.iter();
        self.vectors.retain(|_| *flags.next().unwrap_or(&true));
        for column in &mut self.columns {
            let mut flags = kept.iter();
            column.retain(|_| *flags.next().unwrap_or(&true));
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
    /// `α(s) = R(s,a) + γ Σ_{s'} T(s'|s,a) Σ_o O(o|s',a) α_{choice[o]}(s')`.
    ///
    /// `choice[o]` indexes [`LowerBound::vectors`]; `g` is scratch of length
    /// `|S|`. Returns the values and their error bound.
    pub fn backup(
        &self,
        pomdp: &Pomdp,
        mags: &Magnitudes,
        a: u32,
        choice: &[usize],
        g: &mut [f64],
    ) -> (Vec<f64>, f64) {
        let gamma = pomdp.discount;
        let obs = &pomdp.observation_probs[a as usize];
        for (s2, cell) in g.iter_mut().enumerate() {
            *cell = obs
                .row(s2)
                .iter()
                .map(|(o, q)| q * self.columns[s2][choice[o as usize]])
                .sum();
        }
        let t = &pomdp.transitions[a as usize];
        let rewards = &pomdp.rewards[a as usize];
        let values: Vec<f64> = (0..pomdp.n_states())
            .map(|s| rewards[s] + gamma * t.row(s).dot(g))
            .collect();
        let (mut amax, mut err) = (0.0f64, 0.0f64);
        for &c in choice {
            amax = amax.max(self.vectors[c].amax);
            err = err.max(self.vectors[c].err);
        }
        let err =
            mags.alpha_backup_error(gamma, amax) + gamma * mags.mass * err * (1.0 + 4.0 * UNIT);
        (values, err)
    }

    /// The lower-bound policy: the vectors and their plan links (none once
    /// pruning broke a plan: the policy is then greedy), without the
    /// bookkeeping.
    pub fn policy(&self) -> AlphaPolicy {
        let vectors = self
            .vectors
            .iter()
            .enumerate()
            .map(|(i, v)| AlphaVector {
                action: v.action,
                values: self.values(i),
            })
            .collect();
        if self.plans_broken {
            return AlphaPolicy {
                vectors,
                successors: Vec::new(),
            };
        }
        let index = |id: &u64| {
            self.vectors
                .binary_search_by_key(id, |v| v.id)
                .expect("retain keeps every successor") as u32
        };
        let successors = self
            .vectors
            .iter()
            .map(|v| {
                v.successors
                    .as_ref()
                    .map(|next| next.iter().map(index).collect())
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
/// is below `tolerance`, `max_iterations` or `deadline`.
pub fn blind(
    pomdp: &Pomdp,
    mags: &Magnitudes,
    tolerance: f64,
    max_iterations: usize,
    deadline: Option<Instant>,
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
        for it in 0..max_iterations {
            let amax = alpha.iter().fold(0.0f64, |m, x| m.max(x.abs()));
            let mut change = 0.0f64;
            for (s, cell) in next.iter_mut().enumerate() {
                *cell = r[s] + gamma * t.row(s).dot(&alpha);
                change = change.max((*cell - alpha[s]).abs());
            }
            std::mem::swap(&mut alpha, &mut next);
            err =
                mags.alpha_backup_error(gamma, amax) + gamma * mags.mass * err * (1.0 + 4.0 * UNIT);
            if change <= tolerance
                || (it % 16 == 15 && deadline.is_some_and(|d| Instant::now() >= d))
            {
                break;
            }
        }
        set.push_blind(a as u32, alpha, err);
    }
    set
}

/// Per observation `z`, the states where `z` can be seen (some action `a`
/// with `O(z | s, a) > 0`), sorted.
pub fn observable_states(pomdp: &Pomdp) -> Vec<Vec<u32>> {
    let mut seen: Vec<Vec<u32>> = vec![Vec::new(); pomdp.n_observations()];
    for obs in &pomdp.observation_probs {
        for s in 0..pomdp.n_states() {
            for (o, q) in obs.row(s).iter() {
                if q > 0.0 && seen[o as usize].last() != Some(&(s as u32)) {
                    seen[o as usize].push(s as u32);
                }
            }
        }
    }
    for z in &mut seen {
        z.sort_unstable();
        z.dedup();
    }
    seen
}

/// The values of a memoryless observation policy at discount 1: `policy[z]`
/// is the action after observation `z`, and vector `z` is the plan "do
/// `policy[z]`, then continue with vector `o` after observing `o`", forever.
///
/// **Why it is sound.** The plan is a controller with one member per
/// observation, evaluated by `graph_plan::evaluate`: Jacobi value
/// iteration from 0, where the `k`-th iterate
/// is exactly (up to its rounding, bounded in `err` as for the blind
/// vectors) the value of that plan cut after `k` steps, and rewards are ≥ 0
/// at γ = 1, so it is below the value of the plan itself, which never stops.
/// Entries are computed only at states where `z` can be observed (any
/// `(s, a)` with `O(z | s, a) > 0`); elsewhere they stay 0, below any plan's
/// value. Every observation that can follow an action of the family has a
/// vector, so the plan links are closed.
///
/// **Why.** At γ = 1 a backup adds one step to a plan; where the optimal
/// behaviour loops (search until found) the point-based plans grow only as
/// deep as the trials go, while a memoryless policy is a plan of unbounded
/// depth from the start: Storm's cut-off values (Bork et al., 2022) use the
/// same idea for the frontier of its belief exploration.
///
/// Returns `None` when the policy has no action for an observation that can
/// follow one of its actions (then its links would not close).
pub fn memoryless(
    pomdp: &Pomdp,
    mags: &Magnitudes,
    policy: &[Option<u32>],
    tolerance: f64,
    max_work: u64,
) -> Option<(Vec<Vec<f64>>, f64)> {
    debug_assert!(pomdp.discount >= 1.0);
    let n = pomdp.n_states();
    let seen = observable_states(pomdp);
    // Closed links: every observation after a policy action has an action.
    for a in policy.iter().flatten() {
        let obs = &pomdp.observation_probs[*a as usize];
        for s in 0..n {
            if obs
                .row(s)
                .iter()
                .any(|(o, q)| q > 0.0 && policy[o as usize].is_none())
            {
                return None;
            }
        }
    }
    // The plan is a controller with one member per observation that has an
    // action, each linked to the member of the observation that follows.
    let member: Vec<Option<u32>> = policy
        .iter()
        .scan(0u32, |next, a| {
            Some(a.map(|_| {
                *next += 1;
                *next - 1
            }))
        })
        .collect();
    let links: Vec<Link> = member
        .iter()
        .map(|m| Link::Member(m.unwrap_or(0)))
        .collect();
    let members: Vec<graph_plan::Member> = policy
        .iter()
        .zip(seen)
        .filter_map(|(a, support)| {
            a.map(|action| graph_plan::Member {
                support,
                action,
                links: links.clone(),
            })
        })
        .collect();
    let (values, err) = graph_plan::evaluate(
        pomdp,
        mags,
        &LowerBound::default(),
        &members,
        tolerance,
        max_work,
    );
    let mut values = values.into_iter();
    let x = member
        .iter()
        .map(|m| match m {
            Some(_) => values.next().expect("one vector per member"),
            None => vec![0.0; n],
        })
        .collect();
    Some((x, err))
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use crate::model::SparseMatrix;

    /// State 0 retries: action 0 ends in `done` (state 1) with 1/2, paying
    /// its probability, else stays; action 1 stays. Observation 0 at
    /// state 0, observation 1 at `done`. Also the model of
    /// `graph_plan`'s test.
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
    fn a_memoryless_plan_is_below_its_value_and_closes_its_links() {
        let pomdp = retry();
        let mags = Magnitudes::of(&pomdp);
        // Retrying forever wins surely: value 1, every truncation below.
        let (x, err) = memoryless(&pomdp, &mags, &[Some(0), Some(1)], 1e-12, 1_000_000).unwrap();
        assert!(x[0][0] <= 1.0 + err && x[0][0] >= 1.0 - 1e-9, "{x:?}");
        assert_eq!(x[0][1], 0.0, "observation 0 is never seen at done");
        assert_eq!(x[1][1], 0.0, "done pays nothing");
        // Waiting forever wins nothing.
        let (y, _) = memoryless(&pomdp, &mags, &[Some(1), Some(1)], 1e-12, 1_000_000).unwrap();
        assert_eq!(y[0][0], 0.0);
        // A policy without an action for an observation its actions lead
        // to has no closed plan.
        assert!(memoryless(&pomdp, &mags, &[Some(0), None], 1e-12, 1_000_000).is_none());
        let mut set = LowerBound::default();
        let ids = set.push_memoryless(&[Some(0), Some(1)], x, err);
        let policy = set.policy();
        assert_eq!(ids, vec![Some(0), Some(1)]);
        assert_eq!(policy.successors[0], Some(vec![0, 1]));
    }

    #[test]
    fn pruning_keeps_a_linked_family_whole() {
        // A memoryless family over three observations: vector z continues
        // with vector o after observation o, so every member links to every
        // other, newer members included.
        let mut set = LowerBound::new(vec![(0, vec![0.0, 0.0], 0.0)]);
        let ids = set.push_memoryless(
            &[Some(0), Some(1), Some(0)],
            vec![vec![0.1, 0.0], vec![0.2, 0.0], vec![0.3, 0.0]],
            0.0,
        );
        let first = ids[0].expect("has an action");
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
        let id = set.push_backup(1, vec![0.6, 0.2], 0.0, &[1, 0]);
        let newest = set.push_backup(0, vec![0.7, 0.3], 0.0, &[2, 2]);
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
        let id = set.push_backup(1, vec![0.6, 0.2], 0.0, &[1, 0]);
        set.retain_values(|v| v == id || v == 0);
        assert_eq!(set.len(), 2, "vector 1, which the plan uses, is gone");
        let p = set.policy();
        assert!(!p.has_plans(), "links to a pruned vector are not exported");
        assert_eq!(p.action(&[(0, 1.0)]), 1);
        // Nothing pruned: the plans stay.
        let mut whole = LowerBound::new(vec![(0, vec![0.0, 0.0], 0.0)]);
        whole.push_backup(0, vec![0.1, 0.1], 0.0, &[0, 0]);
        whole.retain_values(|_| true);
        assert!(whole.policy().has_plans());
    }
}
