//! The explored belief graph's own policy as a lower-bound plan of unbounded
//! depth (discount 1).
//!
//! **What it is.** SARSOP's graph, read as a finite-state controller: each
//! *member* (an expanded belief node) does one action, and after each
//! observation goes on to another member (the child node, when expanded) or
//! to the plan of an α-vector already in the set (the child's best vector,
//! when the child is a leaf). Where the graph loops — a child merged with a
//! belief seen before, a belief that comes back exactly — the controller
//! loops too, so it is a plan of unbounded depth, where a backup adds one
//! step at a time: at γ = 1 the point-based plans grow only as deep as the
//! trials go. This is the "explored graph's own policy, evaluated exactly"
//! that Storm's under-approximation uses.
//!
//! **Why it is sound.** [`Evaluation`] computes the controller's value on the
//! model itself, per (member, state), by Jacobi iteration from 0: the `k`-th
//! iterate is (up to its rounding, bounded as for every α-vector) the value
//! of the controller cut after `k` member steps, with the leaves' plans
//! valued by their vectors, which are below those plans' values. Rewards are
//! ≥ 0 at γ = 1, so every iterate is below the value of the controller that
//! never stops. The beliefs play no part in the values: a child merged with
//! a nearby belief only changes which member comes next, never what the
//! value claims. Entries are computed at the states of the member's belief;
//! elsewhere they stay 0, below any plan's value, and an observation the
//! belief cannot produce links to any valid vector. The result goes into
//! the set as one linked family ([`super::lower::LowerBound::push_family`]).
//!
//! **A direct solve first.** Where each strongly connected component of the
//! controller's chain has at most [`DIRECT_PAIRS`] (member, state) pairs of
//! positive value, its value is one LU solve of `(I − P) x = c − ε` per
//! component (in reverse topological order), then checked pair by pair with
//! outward rounding (`x ≤ B(x)`, `x` zero where no payoff is reachable):
//! what passes is below the exact value, with no error term (the proof is
//! at [`Evaluation`]'s `solve_direct`). Sweeps converge at the rate of the
//! slowest loop: a memoryless plan on `gridworld:10` took 65 million terms.
//!
//! **Cost.** One sweep visits every (member, state, successor, observation);
//! the caller caps the members ([`MAX_ENTRIES`] dense entries in all) and
//! the work, and runs a pass at geometrically spaced backup counts, so the
//! passes take a bounded share of the run and their vectors a bounded
//! share of the memory.

use std::collections::HashSet;

use super::lower::{Link, LowerBound};
use super::rounding::{Magnitudes, UNIT};
use crate::model::Pomdp;
use crate::util::rounding::{down, gamma};
use crate::util::scc::{strongly_connected_components, Digraph, Sccs};

/// The most entries (members × states of their supports) one family may
/// hold.
pub const MAX_ENTRIES: usize = 4_000_000;

/// The most pairs of positive value one strongly connected component of a
/// controller's chain may have for its value to come from dense linear
/// solves, one per component ([`Evaluation::solve_direct`]: a factorisation
/// of `n³/3` operations, about 0.1 s at this size) instead of sweeps.
const DIRECT_PAIRS: usize = 1024;

/// One node of the controller.
#[derive(Clone, Debug)]
pub struct Member {
    /// The states of the member's belief, sorted: where its entries are
    /// computed.
    pub support: Vec<u32>,
    /// The action it takes.
    pub action: u32,
    /// What comes next after an observation not in `links`.
    pub default: Link,
    /// `(observation, what comes next)`, sorted by observation.
    pub links: Vec<(u32, Link)>,
}

impl Member {
    /// What comes next after observation `o`.
    pub fn next(&self, o: u32) -> Link {
        match self.links.binary_search_by_key(&o, |l| l.0) {
            Ok(i) => self.links[i].1,
            Err(_) => self.default,
        }
    }
}

/// Sets each member's `support` to the states it can be in: the pairs
/// `starts` (member, state) and every pair the controller reaches from them
/// on the model (after the member's action, a successor state with an
/// observation that links to another member).
pub fn fill_supports(pomdp: &Pomdp, members: &mut [Member], starts: &[(u32, u32)]) {
    let mut seen: HashSet<(u32, u32)> = HashSet::new();
    let mut stack: Vec<(u32, u32)> = Vec::new();
    for &(k, s) in starts {
        if seen.insert((k, s)) {
            stack.push((k, s));
        }
    }
    while let Some((k, s)) = stack.pop() {
        let m = &members[k as usize];
        let a = m.action as usize;
        for (s2, _) in pomdp.transitions[a].row(s as usize).iter() {
            for (o, q) in pomdp.observation_probs[a].row(s2 as usize).iter() {
                if q <= 0.0 {
                    continue;
                }
                if let Link::Member(j) = m.next(o) {
                    if seen.insert((j, s2)) {
                        stack.push((j, s2));
                    }
                }
            }
        }
    }
    for m in members.iter_mut() {
        m.support.clear();
    }
    for (k, s) in seen {
        members[k as usize].support.push(s);
    }
    for m in members.iter_mut() {
        m.support.sort_unstable();
    }
}

/// The entry of member `m`'s values `x` at state `s` (0 outside its
/// support).
pub fn value_at(m: &Member, x: &[f64], s: u32) -> f64 {
    match m.support.binary_search(&s) {
        Ok(i) => x[i],
        Err(_) => 0.0,
    }
}

/// Where a resolved link goes: a member, a vector of the set (by position),
/// or the anchor of the observation.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Target {
    Member(usize),
    Leaf(usize),
    Anchor,
}

/// An evaluation of a controller in progress: the Jacobi sweeps of the module doc,
/// which may stop after any member and go on at the next call, so
/// that a large controller is evaluated over several units of work. The
/// set's vectors must keep their positions meanwhile (no pruning).
#[derive(Clone, Debug)]
pub struct Evaluation {
    links: Vec<(Target, Vec<(u32, Target)>)>,
    x: Vec<Vec<f64>>,
    fresh: Vec<Vec<f64>>,
    err: f64,
    leaf_amax: f64,
    leaf_err: f64,
    /// The member the current sweep goes on with, and its largest change.
    next: usize,
    change: f64,
    work: u64,
    tolerance: f64,
    max_work: u64,
    done: bool,
    /// Whether the direct solve ([`Evaluation::solve_direct`]) was tried.
    tried_direct: bool,
}

impl Evaluation {
    /// Starts evaluating `members` against `lower` (their leaves).
    pub fn new(
        pomdp: &Pomdp,
        lower: &LowerBound,
        members: &[Member],
        tolerance: f64,
        max_work: u64,
    ) -> Evaluation {
        let (mut leaf_amax, mut leaf_err) = (0.0f64, 0.0f64);
        let mut anchored = false;
        let mut resolve = |link: Link| -> Target {
            match link {
                Link::Member(j) => Target::Member(j as usize),
                Link::Vector(id) => {
                    let i = lower
                        .position(id)
                        .expect("a leaf links to a vector in the set");
                    let v = &lower.vectors()[i];
                    leaf_amax = leaf_amax.max(v.amax);
                    leaf_err = leaf_err.max(v.err);
                    Target::Leaf(i)
                }
                Link::Anchor => {
                    anchored = true;
                    Target::Anchor
                }
            }
        };
        let links = members
            .iter()
            .map(|m| {
                (
                    resolve(m.default),
                    m.links.iter().map(|&(o, l)| (o, resolve(l))).collect(),
                )
            })
            .collect();
        if anchored {
            for o in 0..pomdp.n_observations() as u32 {
                let v = &lower.vectors()[lower.anchor_position(o)];
                leaf_amax = leaf_amax.max(v.amax);
                leaf_err = leaf_err.max(v.err);
            }
        }
        let x: Vec<Vec<f64>> = members.iter().map(|m| vec![0.0; m.support.len()]).collect();
        Evaluation {
            links,
            fresh: x.clone(),
            x,
            err: 0.0,
            leaf_amax,
            leaf_err,
            next: 0,
            change: 0.0,
            work: 0,
            tolerance,
            max_work,
            done: members.is_empty(),
            tried_direct: false,
        }
    }

    /// The same evaluation without the direct solve: sweeps from 0 only.
    pub fn sweeps_only(mut self) -> Evaluation {
        self.tried_direct = true;
        self
    }

    fn target(&self, k: usize, o: u32) -> Target {
        let (default, l) = &self.links[k];
        match l.binary_search_by_key(&o, |e| e.0) {
            Ok(i) => l[i].1,
            Err(_) => *default,
        }
    }

    /// Goes on for about `chunk` term evaluations (whole members); returns
    /// whether the evaluation is done.
    pub fn run(
        &mut self,
        pomdp: &Pomdp,
        mags: &Magnitudes,
        lower: &LowerBound,
        members: &[Member],
        chunk: u64,
    ) -> bool {
        if !self.tried_direct {
            self.tried_direct = true;
            if let Some((x, cost)) = self.solve_direct(pomdp, lower, members) {
                self.x = x;
                self.err = 0.0;
                self.work += cost;
                self.done = true;
                return true;
            }
        }
        let until = self.work.saturating_add(chunk);
        while !self.done && self.work < until {
            let k = self.next;
            let m = &members[k];
            let a = m.action as usize;
            let (t, obs, r) = (
                &pomdp.transitions[a],
                &pomdp.observation_probs[a],
                &pomdp.rewards[a],
            );
            for (i, &s) in m.support.iter().enumerate() {
                let mut v = r[s as usize];
                for (s2, p) in t.row(s as usize).iter() {
                    let g: f64 = obs
                        .row(s2 as usize)
                        .iter()
                        .map(|(o, q)| {
                            q * match self.target(k, o) {
                                Target::Member(j) => value_at(&members[j], &self.x[j], s2),
                                Target::Leaf(l) => lower.entry(l, s2),
                                Target::Anchor => lower.entry(lower.anchor_position(o), s2),
                            }
                        })
                        .sum();
                    v += p * g;
                    self.work += 1 + obs.row(s2 as usize).len() as u64;
                }
                self.change = self.change.max((v - self.x[k][i]).abs());
                self.fresh[k][i] = v;
            }
            self.next += 1;
            if self.next == members.len() {
                // A sweep is complete.
                let amax = self
                    .x
                    .iter()
                    .flatten()
                    .fold(self.leaf_amax, |m, v| m.max(v.abs()));
                std::mem::swap(&mut self.x, &mut self.fresh);
                self.err = mags.alpha_backup_error(1.0, amax)
                    + mags.mass * self.err.max(self.leaf_err) * (1.0 + 4.0 * UNIT);
                self.done = self.change <= self.tolerance || self.work >= self.max_work;
                self.next = 0;
                self.change = 0.0;
            }
        }
        self.done
    }

    /// The controller's values by linear solves, verified: `None` when a
    /// strongly connected component of its chain has more than
    /// [`DIRECT_PAIRS`] pairs of positive value, or no guess passes the check
    /// (then the sweeps go on as before).
    ///
    /// The controller's value is the least fixpoint of `B(x) = c + P x` on
    /// the (member, state) pairs, `c` the rewards plus the leaves' payoffs
    /// (their vectors' entries less their error bound: below the leaves'
    /// plans' values). Any `x ≥ 0` that is 0 on the pairs that reach no
    /// positive `c` and satisfies `x ≤ B(x)` is below that fixpoint: `x ≤
    /// Bᵏ(x) = Σ_{j<k} Pʲ c + Pᵏ x`, and `Pᵏ x → 0` from every pair of finite
    /// value (a run that stays among pairs of positive value for ever would
    /// collect reward for ever). So the guess, the solution of
    /// `(I − P) x = c − ε` (a margin `ε` at every pair, for the check's
    /// rounding) clipped at 0, is checked pair by pair with every sum
    /// rounded down, and is then a sound value with no error term: the
    /// exact value the sweeps approach from below, where a slowly mixing
    /// loop made them take 65 million terms on `gridworld:10`.
    fn solve_direct(
        &self,
        pomdp: &Pomdp,
        lower: &LowerBound,
        members: &[Member],
    ) -> Option<(Vec<Vec<f64>>, u64)> {
        let mut offset = Vec::with_capacity(members.len() + 1);
        offset.push(0usize);
        for m in members {
            offset.push(offset.last().expect("pushed") + m.support.len());
        }
        let n = *offset.last().expect("pushed");
        if n == 0 || n > 64 * DIRECT_PAIRS {
            return None;
        }
        // Each pair's row: the constant part (reward and leaves, rounded
        // down) and its successors among the pairs.
        let mut constant = vec![0.0f64; n];
        let mut terms = vec![0usize; n];
        let mut rows: Vec<Vec<(u32, f64)>> = vec![Vec::new(); n];
        let leaf = |l: usize, s2: u32| (down(lower.entry(l, s2) - self.leaf_err)).max(0.0);
        for (k, m) in members.iter().enumerate() {
            let a = m.action as usize;
            let (t, obs) = (&pomdp.transitions[a], &pomdp.observation_probs[a]);
            for (i, &s) in m.support.iter().enumerate() {
                let id = offset[k] + i;
                let mut c = pomdp.rewards[a][s as usize];
                let mut count = 1;
                for (s2, p) in t.row(s as usize).iter() {
                    for (o, q) in obs.row(s2 as usize).iter() {
                        let w = p * q;
                        if w <= 0.0 {
                            continue;
                        }
                        count += 1;
                        match self.target(k, o) {
                            Target::Member(j) => {
                                if let Ok(i2) = members[j].support.binary_search(&s2) {
                                    rows[id].push(((offset[j] + i2) as u32, w));
                                }
                            }
                            Target::Leaf(l) => c += w * leaf(l, s2),
                            Target::Anchor => c += w * leaf(lower.anchor_position(o), s2),
                        }
                    }
                }
                if !(c >= 0.0 && c.is_finite()) {
                    return None;
                }
                constant[id] = c;
                terms[id] = count;
            }
        }
        // The pairs that reach a positive constant (the others are 0).
        let mut preds: Vec<Vec<u32>> = vec![Vec::new(); n];
        for (i, row) in rows.iter().enumerate() {
            for &(j, _) in row {
                preds[j as usize].push(i as u32);
            }
        }
        let mut live = vec![false; n];
        let mut stack: Vec<u32> = (0..n as u32)
            .filter(|&i| constant[i as usize] > 0.0)
            .collect();
        for &i in &stack {
            live[i as usize] = true;
        }
        while let Some(j) = stack.pop() {
            for &i in &preds[j as usize] {
                if !live[i as usize] {
                    live[i as usize] = true;
                    stack.push(i);
                }
            }
        }
        if !live.iter().any(|&l| l) {
            // No pair reaches a positive payoff: the value is 0.
            let zeros = members.iter().map(|m| vec![0.0; m.support.len()]).collect();
            return Some((zeros, n as u64));
        }
        // One dense solve per strongly connected component of the live pairs, in reverse
        // topological order (a component's successors outside it are solved before it).
        let successors: Vec<Vec<u32>> = rows
            .iter()
            .map(|r| r.iter().map(|e| e.0).collect())
            .collect();
        let sccs = strongly_connected_components(&Digraph::from_adjacency(&successors), &live);
        let mut components: Vec<Vec<usize>> = vec![Vec::new(); sccs.count];
        for (i, &c) in sccs.component.iter().enumerate() {
            if c != Sccs::NONE {
                components[c as usize].push(i);
            }
        }
        if components.iter().any(|c| c.len() > DIRECT_PAIRS) {
            return None;
        }
        // One attempt: the factorisations and a pass over the rows. Each
        // margin ε is one attempt (a component's matrix does not depend on
        // ε, but keeping every factorisation could hold up to 64 of 8 MB).
        let attempt = components
            .iter()
            .map(|c| (c.len() as u64).pow(3) / 3)
            .sum::<u64>()
            + rows.iter().map(|r| r.len() as u64).sum::<u64>();
        if attempt > self.max_work {
            return None;
        }
        let mut local = vec![usize::MAX; n];
        let mut cost = 0u64;
        for eps in [1e-12, 1e-10, 1e-8] {
            if cost + attempt > self.max_work {
                return None;
            }
            cost += attempt;
            let mut x = vec![0.0f64; n];
            for pairs in &components {
                for (k, &i) in pairs.iter().enumerate() {
                    local[i] = k;
                }
                let size = pairs.len();
                let mut a = nalgebra::DMatrix::<f64>::identity(size, size);
                let mut rhs = nalgebra::DVector::<f64>::zeros(size);
                for (k, &i) in pairs.iter().enumerate() {
                    let mut b = constant[i] - eps;
                    for &(j, w) in &rows[i] {
                        let j = j as usize;
                        if sccs.component[j] == sccs.component[i] {
                            a[(k, local[j])] -= w;
                        } else {
                            b += w * x[j];
                        }
                    }
                    rhs[k] = b;
                }
                let sol = a.lu().solve(&rhs)?;
                for (k, &i) in pairs.iter().enumerate() {
                    x[i] = sol[k].max(0.0);
                }
            }
            if x.iter().any(|v| !v.is_finite()) {
                return None;
            }
            // `x ≤ B(x)` at every pair, `B` rounded down: a sum of
            // nonnegative terms, each a product of three numbers.
            let holds = (0..n).all(|i| {
                if x[i] == 0.0 {
                    return true;
                }
                let sum = rows[i]
                    .iter()
                    .fold(constant[i], |acc, &(j, w)| acc + w * x[j as usize]);
                x[i] <= down(sum * (1.0 - gamma(terms[i] + 4)))
            });
            if holds {
                let values = members
                    .iter()
                    .enumerate()
                    .map(|(k, _)| x[offset[k]..offset[k + 1]].to_vec())
                    .collect();
                return Some((values, cost));
            }
        }
        None
    }

    /// The values (the last complete sweep) and their error bound.
    pub fn finish(self) -> (Vec<Vec<f64>>, f64) {
        (self.x, self.err)
    }
}

/// The values of the controller `members` (one vector per member, aligned
/// with its support) and a bound on how far they may exceed the exact
/// values; see the module doc. Stops when a sweep changes no entry by more
/// than `tolerance`, or after `max_work` term evaluations (any iterate is
/// sound).
#[cfg(test)]
pub fn evaluate(
    pomdp: &Pomdp,
    mags: &Magnitudes,
    lower: &LowerBound,
    members: &[Member],
    tolerance: f64,
    max_work: u64,
) -> (Vec<Vec<f64>>, f64) {
    debug_assert!(pomdp.discount >= 1.0);
    let mut e = Evaluation::new(pomdp, lower, members, tolerance, max_work);
    while !e.run(pomdp, mags, lower, members, u64::MAX) {}
    e.finish()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::solver::lower::tests::retry;

    #[test]
    fn a_looping_controller_is_valued_from_below_and_kept_whole() {
        let pomdp = retry();
        let mags = Magnitudes::of(&pomdp);
        let layout = crate::solver::lower::Layout::dense(2, 2);
        let mut set = LowerBound::default().with_layout(std::sync::Arc::new(layout));
        let zero = set.push_blind(1, vec![0.0, 0.0], 0.0);
        // Member k goes and, while still `here`, hands over to member
        // k + 1 (mod 3): a loop of three, exact value 1 in `s`.
        let members: Vec<Member> = (0..3)
            .map(|k| Member {
                support: vec![0],
                action: 0,
                default: Link::Vector(zero),
                links: vec![(0, Link::Member((k + 1) % 3))],
            })
            .collect();
        let (x, err) = evaluate(&pomdp, &mags, &set, &members, 1e-12, 1_000_000);
        for (v, m) in x.iter().zip(&members) {
            assert!(v[0] <= 1.0 + err && v[0] >= 1.0 - 1e-9, "{x:?}");
            assert_eq!(value_at(m, v, 1), 0.0, "`done` is outside the supports");
        }
        // Cut short (below the direct solve's cost too), the value is that
        // of a truncated controller: lower.
        let (y, _) = evaluate(&pomdp, &mags, &set, &members, 0.0, 10);
        assert!(y[0][0] > 0.0 && y[0][0] < 0.9, "{y:?}");
        let actions: Vec<u32> = members.iter().map(|m| m.action).collect();
        let links: Vec<(Link, Vec<(u32, Link)>)> = members
            .iter()
            .map(|m| (m.default, m.links.clone()))
            .collect();
        let entries = members
            .iter()
            .zip(&x)
            .map(|(m, v)| set.entries_on(&m.support, v, 2))
            .collect();
        let ids = set.push_family(&actions, entries, err, &links);
        // Keeping the first member keeps the others (newer vectors, the
        // third reached only through the second) and the leaf, so the plan
        // stays executable.
        set.retain(|id| id == ids[0]);
        assert_eq!(set.len(), 4);
        let policy = set.policy();
        assert_eq!(policy.successors[1], Some(vec![2, 0]));
        assert_eq!(policy.successors[3], Some(vec![1, 0]));
    }

    #[test]
    fn a_slowly_mixing_loop_is_solved_directly_and_a_fruitless_one_is_zero() {
        // Retrying succeeds with probability 10⁻⁴ a step (and pays it):
        // value 1, which sweeps from 0 approach at a rate 1 − 10⁻⁴.
        let mut pomdp = retry();
        pomdp.transitions[0] = crate::model::SparseMatrix::from_rows(
            2,
            vec![vec![(0, 1.0 - 1e-4), (1, 1e-4)], vec![(1, 1.0)]],
        );
        pomdp.rewards[0] = vec![1e-4, 0.0];
        let mags = Magnitudes::of(&pomdp);
        let mut set = LowerBound::default().with_layout(std::sync::Arc::new(
            crate::solver::lower::Layout::dense(2, 2),
        ));
        let zero = set.push_blind(1, vec![0.0, 0.0], 0.0);
        let looping = |action| Member {
            support: vec![0],
            action,
            default: Link::Vector(zero),
            links: vec![(0, Link::Member(0))],
        };
        let (x, err) = evaluate(&pomdp, &mags, &set, &[looping(0)], 1e-12, 40_000);
        assert_eq!(err, 0.0, "a verified solution has no error term");
        assert!(x[0][0] <= 1.0 && x[0][0] >= 1.0 - 1e-6, "{x:?}");
        // The sweeps alone, within the same work, stay far below.
        let mut sweeps = Evaluation::new(&pomdp, &set, &[looping(0)], 1e-12, 40_000).sweeps_only();
        while !sweeps.run(&pomdp, &mags, &set, &[looping(0)], u64::MAX) {}
        assert!(sweeps.finish().0[0][0] < 0.99);
        // Waiting for ever reaches no payoff: exactly 0.
        let (y, err) = evaluate(&pomdp, &mags, &set, &[looping(1)], 1e-12, 1_000_000);
        assert_eq!((y, err), (vec![vec![0.0]], 0.0));
    }
}
