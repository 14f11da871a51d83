//! A certified upper bound over SARSOP's explored belief graph at discount 1:
//! optimistic value iteration on the graph's finite MDP, end components
//! collapsed, accepted only after an outward-rounded check.
//!
//! **Why.** At γ = 1 a backup from above never leaves an end component of
//! the belief graph: a belief that can loop back to itself with probability
//! 1 keeps `U(b) = U(b)`, so the sawtooth sticks at the initial bound
//! wherever beliefs loop (refuel-06 stalled at [0.64, 0.98]). The value of
//! the graph's finite MDP is its *least* fixpoint, which value iteration
//! from below reaches; this module computes it and proves the result sound.
//!
//! **Exact beliefs.** A stored belief is floating point: the true posterior
//! of a stored belief is almost never exactly another stored belief, so a
//! loop of the graph is rarely a loop of the true belief MDP (refuel-06:
//! 0.7/0.3 beliefs, two mixing steps, then a reset to a known state). So
//! each node `n` stands in `M` for an *exact belief* `β̂_n = β_n / |β_n|`, a
//! dyadic vector `β_n` ([`super::dyadic`]) fixed once: the root and any node
//! no parent gives one take their stored belief; every other node inherits
//! the exact posterior of the first expanded parent in node order (its
//! creator has a lower number), as long as its entries stay under
//! [`MAX_LIMBS`] limbs and its support is the stored one. Its distance
//! `d_n ≥ ‖b̂_n − β̂_n‖₁` is bounded from a float approximation with
//! generous rounding. The model is read as its rows normalised to sum 1
//! (as [`crate::graph::interval`] reads the MDP): `T̂ = T / ρ`, `Ô = O / σ`
//! with `ρ`, `σ` the exact row sums. An edge `(n, a, o) → c` is *exact* when
//! the exact posterior of `β̂_n` is exactly `β̂_c`: decided once per edge in
//! exact arithmetic (the states of `β_n` grouped by `ρ`, proportionality
//! cross-multiplied by the `σ`s, no division) and cached.
//!
//! **The finite MDP `M`.** Its nodes are the expanded beliefs. A child
//! that is not expanded is a *leaf* with a sound payoff, its sawtooth value
//! plus the merge slack, as in a plain backup. An expanded child `c` is
//! read as a plain backup reads it, with `c`'s value in `M` in place of its
//! sawtooth value: `p_o |b_c| (v(c) + L d_c) + p_o L · slack` (`L` the
//! values' Lipschitz constant, [`Magnitudes::value`]), and each action pays
//! the backup's rounding margin plus `|b_n| L d_n` for reading `b_n` in
//! place of `β̂_n`.
//!
//! **Why it is sound.** Let `V_k` be the `k`-step optimal value; it is
//! convex, homogeneous, monotone and `L`-Lipschitz like `V*`, so the plain
//! backup's argument (see [`super::upper`]) bounds `V_{k+1}(β̂_n)` by `n`'s
//! row of `M` evaluated at any `v` with `V_k(β̂_c) ≤ v(c)` on the children.
//! The exception is an *internal* action of an end component of the exact,
//! zero-reward edges: there `V_{k+1}(β̂_n) = Σ_o p_o V_k(β̂_c)` exactly,
//! with exact weights summing to at most 1 (the normalised rows), so it is
//! at most `v(n)` when `v` is constant on the component. Hence if `v ≥ 0`
//! satisfies `|b_n|↓ v(n) ≥ (n's row at v)` with outward rounding at every
//! node that is not a leaf, for every action but the internal ones, then by
//! induction `V_k(β̂_n) ≤ v(n)` for all `k`, and `V* = sup_k V_k ≤ v`
//! (rewards ≥ 0, discount 1: `V*` is the least fixpoint, reached from
//! below). A node that fails the check becomes a leaf with its sawtooth
//! value (a whole component at once), and the check is repeated on the
//! rest; what survives is sound. The new value is written back as a
//! sawtooth point at the stored belief, `|b_n|↑ (v(n) + L d_n)`, only where
//! it is lower.
//!
//! Loops that are not exact stay out of reach: a belief that drifts by
//! 10⁻¹⁷ a step may reach a different value after 10¹⁷ steps, and no
//! fixpoint over the rounded graph can know. A rewardless end component
//! that keeps an action which is not internal to an exact one can never
//! pass the check below its cap, so its nodes are leaves from the start
//! (`inexact_loops`).
//!
//! **How it is computed.** Optimistic value iteration (Hartmanns and
//! Kaminski, CAV 2020): Gauss–Seidel value iteration from below (from the
//! nodes' lower bounds) on the quotient by the maximal end components of
//! the exact edges ([`crate::graph::mec`]), on the inflated operator
//! `(1 + ε) B(x) + ε`, so that its fixpoint has `x − B(x) ≥ ε`: room for
//! the check's rounding; ε = 10⁻⁹, 10⁻⁷, 10⁻⁵ in turn, each warm-started
//! from the last, the first whose guess passes the check wins (capped at
//! the sawtooth value: a node at its cap is a leaf).
//!
//! **Cost and schedule.** A pass costs `O(edges)` per sweep and per check,
//! plus each new node's exact belief and each new edge's exactness once
//! (exact sums over the posterior's support, times the limbs). SARSOP runs a pass when the trials since the last one have done
//! at least as much work (backups × the graph's mean edges per node) as
//! that pass, and at least 8 trials: the pass takes at most about half of
//! the solver's work, and runs often while the graph is small and cheap.
//! The schedule counts work, not time, so runs reproduce.
//!
//! *Alternatives rejected*: HSVI-RP's fixpoint from below stopped on a small
//! change has no certificate; interval iteration from the sawtooth values
//! (what plain backups do) sticks at the end components it should collapse.

use std::cmp::Ordering;

use super::dyadic::Dyadic;
use super::rounding::{down, gamma, up, Magnitudes};
use crate::graph::mec::{maximal_end_components, Mecs};
use crate::graph::MdpBuilder;
use crate::model::Pomdp;

/// A child of a belief node under one action.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Child {
    /// The observation.
    pub observation: u32,
    /// `p(o | b, a)` as computed.
    pub probability: f64,
    /// The child node.
    pub node: u32,
    /// L1 distance between the computed posterior and the stored belief it
    /// was merged with (0 for a fresh belief): the upper bound at the stored
    /// belief covers the posterior only up to `value · slack`.
    pub slack: f64,
}

/// The children of a belief node under one action.
#[derive(Clone, Debug)]
pub(crate) struct Edge {
    /// `R(·, a) · b` as computed.
    pub reward: f64,
    /// One child per observation of positive probability.
    pub children: Vec<Child>,
}

/// What a pass reads from the belief graph.
pub(crate) trait View {
    /// The number of nodes.
    fn n_nodes(&self) -> usize;
    /// The edges of node `n` (one per action), `None` if not expanded.
    fn edges(&self, n: u32) -> Option<&[Edge]>;
    /// A sound upper bound on `V*(b_n)` at the stored belief.
    fn upper(&self, n: u32) -> f64;
    /// A lower estimate of `V*(b_n)` (only a starting point).
    fn lower(&self, n: u32) -> f64;
    /// The stored belief of node `n`.
    fn belief(&self, n: u32) -> &[(u32, f64)];
}

/// What a pass found.
#[derive(Clone, Debug, Default)]
pub(crate) struct PassResult {
    /// `(node, value)`: a sound upper bound below the node's current one.
    pub improved: Vec<(u32, f64)>,
    /// Edge visits the pass made (its cost, for the schedule).
    pub work: u64,
    /// Nodes of `M`.
    pub nodes: usize,
    /// Children of `M`'s nodes.
    pub children: usize,
    /// Expanded nodes of the graph, and their children (a backup visits
    /// all of a node's children: the schedule's unit).
    pub graph_nodes: usize,
    /// See `graph_nodes`.
    pub graph_children: usize,
}

/// Cached row sums and edge exactness, and the schedule of the passes.
#[derive(Clone, Debug, Default)]
pub(crate) struct Fixpoint {
    /// Per action and state: the row sums of `T` and `O`, once computed.
    row_t: Vec<Vec<Option<RowSum>>>,
    row_o: Vec<Vec<Option<RowSum>>>,
    /// Per node, per action, per child: whether the edge is exact (see the
    /// module doc; a child that was unexpanded when this was computed is
    /// checked again later).
    exact: Vec<Option<Vec<Vec<Exact>>>>,
    /// Per node: its exact belief, once assigned (see the module doc).
    beliefs: Vec<Option<ExactBelief>>,
    /// Backups and trials at the last pass, its work and the graph's mean
    /// children per node then.
    last_backups: u64,
    last_trials: u64,
    last_work: u64,
    mean_children: f64,
    /// Passes run.
    pub passes: u64,
    /// Work of the exactness checks not yet charged to a pass.
    exact_work: u64,
    /// Bytes of the exact beliefs and flags held (see [`Fixpoint::bytes`]).
    held: usize,
}

/// A node's exact belief: a dyadic vector proportional to the belief the
/// node stands for in `M`, and how far that belief is from the stored one.
#[derive(Clone, Debug)]
struct ExactBelief {
    /// `(state, weight)`, sorted by state, every weight positive.
    weights: Vec<(u32, Dyadic)>,
    /// An upper bound on `‖b̂_n − β̂_n‖₁` (the stored belief normalised
    /// against the exact one normalised); 0 when `β` is the stored belief.
    distance: f64,
}

impl ExactBelief {
    /// Bytes held (an upper estimate).
    fn bytes(&self) -> usize {
        48 + self
            .weights
            .iter()
            .map(|w| 48 + 8 * w.1.limbs())
            .sum::<usize>()
    }
}

/// Limbs an inherited exact belief may have per entry; beyond, the node
/// takes its stored belief as its exact one (a path that long is not a
/// short loop back to a known belief).
const MAX_LIMBS: usize = 24;

/// The exact sum of a model row.
#[derive(Clone, Debug, Default)]
struct RowSum {
    exact: Dyadic,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Exact {
    Unknown,
    Yes,
    No,
}

/// Sweeps of one pass's value iteration at most, and its edge visits.
const MAX_SWEEPS: usize = 20_000;
const MAX_PASS_WORK: u64 = 50_000_000;
/// The guesses' ε, tried in order.
const EPSILONS: [f64; 3] = [1e-9, 1e-7, 1e-5];
/// Trials between passes at least.
const MIN_TRIALS: u64 = 8;

/// One node of `M`, with its actions.
struct MNode {
    /// The graph node.
    node: u32,
    /// `|b_n|` rounded down and up.
    l1_low: f64,
    l1_up: f64,
    /// `‖b̂_n − β̂_n‖₁` at most (see [`ExactBelief`]).
    distance: f64,
    /// A sound bound on `V*(b̂_n)` from the sawtooth: `U(n) / |b_n|↓`.
    cap: f64,
    actions: Vec<MAction>,
}

struct MAction {
    /// A sound bound on the reward and the leaves' part of the backup
    /// (margin included).
    constant: f64,
    /// Exact children: `(M index, weight rounded up)`.
    exact: Vec<(u32, f64)>,
    /// Zero reward and every child exact: may be internal to an end
    /// component.
    eligible: bool,
    /// Internal to the node's maximal end component.
    internal: bool,
    /// Zero reward and every child in `M` (exact or not): may keep the run
    /// in `M` forever without reward.
    closed: bool,
}

impl Fixpoint {
    /// Caches sized for `pomdp`.
    pub fn new(pomdp: &Pomdp) -> Fixpoint {
        let (n, n_a) = (pomdp.n_states(), pomdp.n_actions());
        Fixpoint {
            row_t: vec![vec![None; n]; n_a],
            row_o: vec![vec![None; n]; n_a],
            ..Fixpoint::default()
        }
    }

    /// Bytes held between passes: exact beliefs, exactness flags, row sums
    /// (an upper estimate). A pass allocates its finite MDP on top, about
    /// [`Fixpoint::pass_bytes`].
    pub fn bytes(&self) -> usize {
        let rows: usize = self.row_t.iter().chain(&self.row_o).map(Vec::len).sum();
        self.held + rows * 48 + (self.beliefs.len() + self.exact.len()) * 32
    }

    /// Drops the exact beliefs and exactness flags (a later pass assigns
    /// them again: any assignment is sound, see the module doc).
    pub fn shrink(&mut self) {
        self.beliefs = Vec::new();
        self.exact = Vec::new();
        self.held = 0;
    }

    /// Whether a pass is due after `trials` trials and `backups` backups
    /// (see the module doc's schedule).
    pub fn due(&self, trials: u64, backups: u64) -> bool {
        if trials < self.last_trials + MIN_TRIALS {
            return false;
        }
        let done = (backups - self.last_backups) as f64 * self.mean_children.max(1.0);
        done >= self.last_work as f64
    }

    /// Records a pass's cost for the schedule.
    pub fn record(&mut self, trials: u64, backups: u64, result: &PassResult) {
        self.last_trials = trials;
        self.last_backups = backups;
        self.last_work = result.work;
        self.mean_children = result.graph_children as f64 / result.graph_nodes.max(1) as f64;
        self.passes += 1;
    }

    /// The exact sum of row `s` of `matrix` (action `a`), cached.
    fn row_sum(cache: &mut [Vec<Option<RowSum>>], a: usize, s: usize, row: &[f64]) -> RowSum {
        if cache[a][s].is_none() {
            let mut exact = Dyadic::zero();
            for &p in row {
                exact.add(&Dyadic::of(p));
            }
            cache[a][s] = Some(RowSum { exact });
        }
        cache[a][s].clone().expect("cached")
    }

    /// The exact successor weights `N(s')` of `beta` under action `a`, up to
    /// a positive factor: the states of `beta` are grouped by their exact row
    /// sum ρ, then `Σ_s β(s) T(s'|s) / ρ_s = N(s') / Π_k ρ_k` with
    /// `N(s') = Σ_k A_k(s') Π_{l≠k} ρ_l`, `A_k` the group sums. `None` if a
    /// row sums to 0.
    fn successors(
        &mut self,
        pomdp: &Pomdp,
        a: usize,
        beta: &[(u32, Dyadic)],
    ) -> Option<Vec<(u32, Dyadic)>> {
        let t = &pomdp.transitions[a];
        let mut groups: Vec<(Dyadic, std::collections::BTreeMap<u32, Dyadic>)> = Vec::new();
        for (s, p) in beta {
            let row = t.row(*s as usize);
            let rho = Fixpoint::row_sum(&mut self.row_t, a, *s as usize, row.vals).exact;
            if rho.is_zero() {
                return None;
            }
            let k = match groups
                .iter()
                .position(|g| g.0.compare(&rho) == Ordering::Equal)
            {
                Some(k) => k,
                None => {
                    groups.push((rho, Default::default()));
                    groups.len() - 1
                }
            };
            for (s2, q) in row.iter() {
                groups[k].1.entry(s2).or_default().add(&p.times(q));
            }
        }
        let mut succ: std::collections::BTreeMap<u32, Dyadic> = Default::default();
        for (k, (_, sums)) in groups.iter().enumerate() {
            let mut coef = Dyadic::of(1.0);
            for (l, (rho, _)) in groups.iter().enumerate() {
                if l != k {
                    coef = coef.mul(rho);
                }
            }
            for (&s2, d) in sums {
                succ.entry(s2).or_default().add(&d.mul(&coef));
            }
        }
        Some(succ.into_iter().filter(|(_, d)| !d.is_zero()).collect())
    }

    /// `(s', O(o|s') N(s'), σ_{s'})` on the support of the posterior of
    /// observation `o` (σ the exact observation row sums): the posterior is
    /// proportional to `O(o|s') N(s') / σ_{s'}`.
    fn joint(
        &mut self,
        pomdp: &Pomdp,
        a: usize,
        succ: &[(u32, Dyadic)],
        o: u32,
    ) -> Vec<(u32, Dyadic, Dyadic)> {
        let obs = &pomdp.observation_probs[a];
        let mut joint = Vec::new();
        for (s2, d) in succ {
            let row = obs.row(*s2 as usize);
            let q = row.iter().find(|&(x, _)| x == o).map_or(0.0, |e| e.1);
            if q > 0.0 {
                let sigma = Fixpoint::row_sum(&mut self.row_o, a, *s2 as usize, row.vals).exact;
                joint.push((*s2, d.times(q), sigma));
            }
        }
        joint
    }

    /// Whether every observation of positive exact probability after
    /// `succ` has its child among `children` (a computed probability could
    /// underflow to 0: then the children miss mass).
    fn covered(pomdp: &Pomdp, a: usize, succ: &[(u32, Dyadic)], children: &[Child]) -> bool {
        let seen: std::collections::BTreeSet<u32> =
            children.iter().map(|c| c.observation).collect();
        succ.iter().all(|(s2, _)| {
            pomdp.observation_probs[a]
                .row(*s2 as usize)
                .iter()
                .all(|(o, q)| q <= 0.0 || seen.contains(&o))
        })
    }

    /// Whether the posterior `joint` is exactly proportional to `beta`:
    /// `j(s') σ_t β(t) = j(t) σ_{s'} β(s')` for the first state `t`.
    fn proportional(joint: &[(u32, Dyadic, Dyadic)], beta: &[(u32, Dyadic)]) -> bool {
        if joint.is_empty()
            || joint.len() != beta.len()
            || joint.iter().zip(beta).any(|(j, c)| j.0 != c.0)
        {
            return false;
        }
        let (j0, sigma0, c0) = (&joint[0].1, &joint[0].2, &beta[0].1);
        let left0 = sigma0.mul(c0);
        joint.iter().zip(beta).all(|((_, j, sigma), (_, c))| {
            j.mul(&left0).compare(&j0.mul(&sigma.mul(c))) == Ordering::Equal
        })
    }

    /// The posterior `joint` as a dyadic vector up to a positive factor:
    /// `O(o|s') N(s') Π_{σ' ≠ σ_{s'}} σ'` over the distinct row sums.
    /// `None` when an entry would exceed [`MAX_LIMBS`].
    fn posterior(joint: &[(u32, Dyadic, Dyadic)]) -> Option<Vec<(u32, Dyadic)>> {
        let mut sigmas: Vec<&Dyadic> = Vec::new();
        for (_, _, sigma) in joint {
            if !sigmas.iter().any(|x| x.compare(sigma) == Ordering::Equal) {
                sigmas.push(sigma);
            }
        }
        let mut out = Vec::with_capacity(joint.len());
        for (s2, j, sigma) in joint {
            let mut w = j.clone();
            for x in &sigmas {
                if x.compare(sigma) != Ordering::Equal {
                    w = w.mul(x);
                }
            }
            out.push((*s2, w));
        }
        // Only the direction counts: a common factor (the probabilities of
        // a loop, say) comes out before the size cap applies.
        if out.iter().any(|w| w.1.limbs() > MAX_LIMBS / 2) {
            super::dyadic::reduce_common(&mut out);
        }
        if out.iter().any(|w| w.1.limbs() > MAX_LIMBS) {
            return None;
        }
        Some(out)
    }

    /// The stored belief as an exact one (distance 0).
    fn own(b: &[(u32, f64)]) -> ExactBelief {
        ExactBelief {
            weights: b
                .iter()
                .filter(|e| e.1 > 0.0)
                .map(|&(s, p)| (s, Dyadic::of(p)))
                .collect(),
            distance: 0.0,
        }
    }

    /// An inherited exact belief with its distance to the stored `b`, or
    /// `None` when the two supports differ (then the node keeps its own).
    fn inherited(weights: Vec<(u32, Dyadic)>, b: &[(u32, f64)]) -> Option<ExactBelief> {
        if weights.len() != b.len() || weights.iter().zip(b).any(|(w, e)| w.0 != e.0) {
            return None;
        }
        let shift = weights.iter().map(|w| w.1.top()).max()?;
        let approx: Vec<f64> = weights.iter().map(|w| w.1.approx_scaled(shift)).collect();
        let total: f64 = approx.iter().sum();
        let b_total: f64 = b.iter().map(|e| e.1).sum();
        // A tiny entry could have lost its relative accuracy to underflow.
        if total <= 0.0 || b_total <= 0.0 || approx.iter().any(|&q| q < 1e-280 * total) {
            return None;
        }
        // Each approximation is within a relative 2^-52 of the exact entry,
        // each sum and quotient adds its own: a relative (n + 8) u on every
        // normalised entry covers them, generously.
        let n = b.len();
        let mut d = 0.0;
        for (q, e) in approx.iter().zip(b) {
            d += (e.1 / b_total - q / total).abs();
        }
        let distance = up(up(d * (1.0 + gamma(n + 2))) + 4.0 * gamma(n + 8));
        Some(ExactBelief { weights, distance })
    }

    /// Assigns exact beliefs to the children of expanded node `n` that have
    /// none yet, from `n`'s own (see the module doc).
    fn assign_children(&mut self, pomdp: &Pomdp, view: &impl View, n: u32) {
        let edges = view.edges(n).expect("expanded");
        let Some(beta) = self.beliefs[n as usize].clone() else {
            return;
        };
        for (a, e) in edges.iter().enumerate() {
            if e.children
                .iter()
                .all(|c| self.beliefs[c.node as usize].is_some())
            {
                continue;
            }
            let succ = self.successors(pomdp, a, &beta.weights);
            for c in &e.children {
                let slot = c.node as usize;
                if self.beliefs[slot].is_some() {
                    continue;
                }
                let b = view.belief(c.node);
                let inherited = succ
                    .as_ref()
                    .and_then(|succ| {
                        Fixpoint::posterior(&self.joint(pomdp, a, succ, c.observation))
                    })
                    .and_then(|w| Fixpoint::inherited(w, b));
                self.exact_work += 16 * b.len() as u64 * (1 + beta.weights.len() as u64);
                let exact = inherited.unwrap_or_else(|| Fixpoint::own(b));
                self.held += exact.bytes();
                self.beliefs[slot] = Some(exact);
            }
        }
    }

    /// The exactness of every child of `(n, a)` between exact beliefs (see
    /// the module doc); a child not expanded is `Unknown`.
    fn exactness(
        &mut self,
        pomdp: &Pomdp,
        view: &impl View,
        n: u32,
        a: usize,
        edge: &Edge,
    ) -> Vec<Exact> {
        let mut out = vec![Exact::No; edge.children.len()];
        let beta = self.beliefs[n as usize].clone().expect("assigned");
        let Some(succ) = self.successors(pomdp, a, &beta.weights) else {
            return out;
        };
        if !Fixpoint::covered(pomdp, a, &succ, &edge.children) {
            return out;
        }
        for (k, c) in edge.children.iter().enumerate() {
            if view.edges(c.node).is_none() {
                out[k] = Exact::Unknown;
                continue;
            }
            let joint = self.joint(pomdp, a, &succ, c.observation);
            let child = self.beliefs[c.node as usize].as_ref().expect("assigned");
            out[k] = if Fixpoint::proportional(&joint, &child.weights) {
                Exact::Yes
            } else {
                Exact::No
            };
        }
        out
    }

    /// The exactness flags of node `n`'s edges, computing what is unknown.
    fn flags(&mut self, pomdp: &Pomdp, view: &impl View, n: u32) -> Vec<Vec<bool>> {
        let edges = view.edges(n).expect("expanded");
        if self.exact.len() <= n as usize {
            self.exact.resize(n as usize + 1, None);
        }
        let limbs = self.beliefs[n as usize].as_ref().map_or(1, |x| {
            x.weights.iter().map(|w| w.1.limbs()).max().unwrap_or(1)
        });
        let mut cached = self.exact[n as usize].take().unwrap_or_else(|| {
            edges
                .iter()
                .map(|e| vec![Exact::Unknown; e.children.len()])
                .collect()
        });
        for (a, e) in edges.iter().enumerate() {
            let unknown = cached[a]
                .iter()
                .enumerate()
                .any(|(k, &x)| x == Exact::Unknown && view.edges(e.children[k].node).is_some());
            if unknown {
                // Exact arithmetic costs about this many edge visits per
                // term (limb operations, tree lookups).
                const EXACT_COST: u64 = 16;
                let beta = &self.beliefs[n as usize].as_ref().expect("assigned").weights;
                let terms: usize = beta
                    .iter()
                    .map(|&(s, _)| pomdp.transitions[a].row(s as usize).len())
                    .sum::<usize>()
                    + e.children
                        .iter()
                        .map(|c| view.belief(c.node).len())
                        .sum::<usize>();
                self.exact_work += EXACT_COST * (terms * limbs) as u64;
                let fresh = self.exactness(pomdp, view, n, a, e);
                for (k, x) in fresh.into_iter().enumerate() {
                    if cached[a][k] == Exact::Unknown {
                        cached[a][k] = x;
                    }
                }
            }
        }
        let flags = cached
            .iter()
            .map(|v| v.iter().map(|&x| x == Exact::Yes).collect())
            .collect();
        if self.exact[n as usize].is_none() {
            self.held += cached.iter().map(|v| 24 + v.len()).sum::<usize>() + 24;
        }
        self.exact[n as usize] = Some(cached);
        flags
    }

    /// One pass over the graph (see the module doc).
    pub fn pass(&mut self, pomdp: &Pomdp, mags: &Magnitudes, view: &impl View) -> PassResult {
        let mut result = PassResult::default();
        let n_graph = view.n_nodes();
        self.exact_work = 0;
        // `M` is the part of the graph that exact edges touch: a node with
        // none is a plain backup of its leaves, which SARSOP's own backups
        // already do.
        // Exact beliefs first, in node order: a node's creator has a lower
        // number, so a child inherits from it (or from the first parent in
        // that order); a node no parent gave one keeps its stored belief.
        if self.beliefs.len() < n_graph {
            self.beliefs.resize(n_graph, None);
        }
        for n in 0..n_graph as u32 {
            if self.beliefs[n as usize].is_none() {
                let exact = Fixpoint::own(view.belief(n));
                self.held += exact.bytes();
                self.beliefs[n as usize] = Some(exact);
            }
            if view.edges(n).is_some() {
                self.assign_children(pomdp, view, n);
            }
        }
        let mut in_m = vec![false; n_graph];
        let mut all_flags: Vec<Option<Vec<Vec<bool>>>> = vec![None; n_graph];
        for n in 0..n_graph as u32 {
            if let Some(edges) = view.edges(n) {
                let flags = self.flags(pomdp, view, n);
                let children: usize = edges.iter().map(|e| e.children.len()).sum();
                result.work += children as u64;
                result.graph_children += children;
                result.graph_nodes += 1;
                in_m[n as usize] = true;
                all_flags[n as usize] = Some(flags);
            }
        }
        result.work += std::mem::take(&mut self.exact_work);
        let mut index = vec![u32::MAX; n_graph];
        let mut members: Vec<u32> = Vec::new();
        for n in 0..n_graph as u32 {
            if in_m[n as usize] {
                index[n as usize] = members.len() as u32;
                members.push(n);
            }
        }
        if members.is_empty() {
            return result;
        }
        let value = mags.value;
        let mut m: Vec<MNode> = Vec::with_capacity(members.len());
        for &n in &members {
            let b = view.belief(n);
            let sum: f64 = b.iter().map(|e| e.1).sum();
            let l1_low = down(sum * (1.0 - gamma(b.len() + 1)));
            let l1_up = up(sum * (1.0 + gamma(b.len() + 1)));
            let flags = all_flags[n as usize].take().expect("expanded");
            let distance = self.beliefs[n as usize]
                .as_ref()
                .expect("assigned")
                .distance;
            // The backup's rounding, and the Lipschitz term between the
            // stored belief and the exact one.
            let margin = mags.upper_margin(l1_up) + up(l1_up * value * distance);
            let edges = view.edges(n).expect("expanded");
            let mut actions = Vec::with_capacity(edges.len());
            for (a, e) in edges.iter().enumerate() {
                let mut constant = e.reward;
                let mut succ = Vec::new();
                for c in &e.children {
                    let i = index[c.node as usize];
                    constant += c.probability * value * c.slack;
                    if i == u32::MAX {
                        // Not expanded: a leaf at its sawtooth value.
                        constant += c.probability * view.upper(c.node);
                    } else {
                        // As a plain backup reads the child: its value at
                        // the stored belief, `|b_c| (v(c) + L d_c)`.
                        let bc = view.belief(c.node);
                        let sum_c: f64 = bc.iter().map(|e| e.1).sum();
                        let l1c = up(sum_c * (1.0 + gamma(bc.len() + 1)));
                        let d_c = self.beliefs[c.node as usize]
                            .as_ref()
                            .expect("assigned")
                            .distance;
                        constant += c.probability * l1c * value * d_c;
                        succ.push((i, up(c.probability * l1c)));
                    }
                }
                let zero = b.iter().all(|&(s, _)| pomdp.rewards[a][s as usize] == 0.0);
                let all_exact = e
                    .children
                    .iter()
                    .enumerate()
                    .all(|(k, c)| flags[a][k] && index[c.node as usize] != u32::MAX);
                result.children += e.children.len();
                actions.push(MAction {
                    constant: up(constant * (1.0 + gamma(2 * e.children.len() + 4))) + margin,
                    exact: succ.clone(),
                    eligible: zero && all_exact,
                    internal: false,
                    closed: zero && succ.len() == e.children.len(),
                });
            }
            m.push(MNode {
                node: n,
                l1_low,
                l1_up,
                distance,
                cap: up(view.upper(n) / l1_low),
                actions,
            });
        }
        result.nodes = m.len();
        let mecs = end_components(&mut m);
        let classes = m.len() + mecs.count;
        let class = |i: usize| -> usize {
            let c = mecs.component[i];
            if c == Mecs::NONE {
                i
            } else {
                m.len() + c as usize
            }
        };
        // Value iteration from below on the inflated operator
        // `B_ε(x) = (1 + ε) B(x) + ε`, whose fixpoint `x` has
        // `x − B(x) ≥ ε`: room for the check's rounding. A larger ε starts
        // from the last `x` (the inflated fixpoints grow with ε).
        let mut x = vec![0.0f64; classes];
        let mut cap = vec![0.0f64; classes];
        for (i, node) in m.iter().enumerate() {
            let start = (view.lower(node.node) / node.l1_up).max(0.0);
            let c = class(i);
            x[c] = x[c].max(start.min(node.cap));
            cap[c] = cap[c].max(node.cap);
        }
        let top = cap.iter().fold(0.0f64, |a, &b| a.max(b));
        // Nodes of a rewardless loop that is not exact: no value below
        // their cap passes the check there, and value iteration on the
        // inflated operator would only creep up to it. Leaves from the start.
        let fixed = inexact_loops(&m, &mecs);
        for (i, &f) in fixed.iter().enumerate() {
            if f {
                x[class(i)] = cap[class(i)];
            }
        }
        let per_sweep = result.children.max(1) as u64;
        let sweeps = ((MAX_PASS_WORK / per_sweep) as usize).clamp(4, MAX_SWEEPS);
        let mut accepted: Option<(Vec<f64>, Vec<bool>)> = None;
        for (k, &eps) in EPSILONS.iter().enumerate() {
            for _ in 0..sweeps {
                result.work += per_sweep;
                let mut change = 0.0f64;
                for i in (0..m.len()).rev() {
                    if fixed[i] {
                        continue;
                    }
                    let c = class(i);
                    let q = best_backup(&m[i], &|j| x[class(j as usize)]);
                    let q = ((1.0 + eps) * q + eps).min(top);
                    if q > x[c] {
                        change = change.max(q - x[c]);
                        x[c] = q;
                    }
                }
                if change <= 1e-3 * eps {
                    break;
                }
            }
            let v: Vec<f64> = (0..m.len()).map(|i| x[class(i)].min(m[i].cap)).collect();
            let mut leaf = capped(&m, &mecs, &v);
            for (l, &f) in leaf.iter_mut().zip(&fixed) {
                *l |= f;
            }
            let last = k + 1 == EPSILONS.len();
            let (v, leaf, failures) = settle(&m, &mecs, v, leaf, last, &mut result.work);
            if failures == 0 {
                accepted = Some((v, leaf));
                break;
            }
        }
        if let Some((v, leaf)) = accepted {
            for (i, node) in m.iter().enumerate() {
                if leaf[i] {
                    continue;
                }
                let point = up(up(v[i] + up(value * node.distance)) * node.l1_up);
                if point < view.upper(node.node) {
                    result.improved.push((node.node, point));
                }
            }
        }
        result
    }
}

/// Marks the internal actions of `m`'s maximal end components (over the
/// eligible actions) and returns the decomposition.
fn end_components(m: &mut [MNode]) -> Mecs {
    let mut builder = MdpBuilder::new();
    let mut choice_of: Vec<(usize, usize)> = Vec::new();
    for (i, node) in m.iter().enumerate() {
        for (a, act) in node.actions.iter().enumerate() {
            if !act.eligible {
                continue;
            }
            let mut succ: Vec<(u32, f64)> = act.exact.clone();
            succ.sort_by_key(|e| e.0);
            succ.dedup_by(|x, y| {
                if x.0 == y.0 {
                    y.1 += x.1;
                    true
                } else {
                    false
                }
            });
            builder.push_choice(a as u32, succ);
            choice_of.push((i, a));
        }
        builder.finish_state();
    }
    let mdp = builder.build();
    let mecs = maximal_end_components(&mdp, &vec![true; m.len()]);
    for (choice, &(i, a)) in choice_of.iter().enumerate() {
        if mecs.stays[choice] {
            m[i].actions[a].internal = true;
        }
    }
    mecs
}

/// `max_a` of the non-internal actions' backups at `node` (floating point,
/// for the value iteration; not a bound), normalised by `|b|`.
fn best_backup(node: &MNode, value: &impl Fn(u32) -> f64) -> f64 {
    let mut best = 0.0f64;
    for act in &node.actions {
        if act.internal {
            continue;
        }
        let q: f64 = act.constant + act.exact.iter().map(|&(j, w)| w * value(j)).sum::<f64>();
        best = best.max(q / node.l1_low);
    }
    best
}

/// Whether the outward-rounded check `|b|↓ · v(i) ≥ backup(v)` holds for
/// every non-internal action of node `i` (leaves' values are their caps).
fn holds(m: &[MNode], v: &[f64], i: usize) -> bool {
    let node = &m[i];
    let lhs = down(node.l1_low * v[i]);
    node.actions.iter().all(|act| {
        if act.internal {
            return true;
        }
        let mut s = act.constant;
        for &(j, w) in &act.exact {
            s += w * v[j as usize];
        }
        let s = up(s * (1.0 + gamma(2 * act.exact.len() + 4)));
        lhs >= s
    })
}

/// The nodes of the maximal end components over the `closed` actions
/// (rewardless, all children in `M`) that keep an action which is not
/// internal to an exact component: a loop the check cannot pass below the
/// cap (see the module doc), with every member of the exact components
/// they touch.
fn inexact_loops(m: &[MNode], mecs: &Mecs) -> Vec<bool> {
    let mut builder = MdpBuilder::new();
    let mut choice_of: Vec<(usize, usize)> = Vec::new();
    for (i, node) in m.iter().enumerate() {
        for (a, act) in node.actions.iter().enumerate() {
            if act.closed {
                let mut succ: Vec<(u32, f64)> = act.exact.clone();
                succ.sort_by_key(|e| e.0);
                succ.dedup_by_key(|e| e.0);
                builder.push_choice(a as u32, succ);
                choice_of.push((i, a));
            }
        }
        builder.finish_state();
    }
    let loops = maximal_end_components(&builder.build(), &vec![true; m.len()]);
    let mut bad = vec![false; loops.count];
    for (choice, &(i, a)) in choice_of.iter().enumerate() {
        if loops.stays[choice] && !m[i].actions[a].internal {
            bad[loops.component[i] as usize] = true;
        }
    }
    let mut fixed: Vec<bool> = (0..m.len())
        .map(|i| {
            let c = loops.component[i];
            c != Mecs::NONE && bad[c as usize]
        })
        .collect();
    spread(mecs, &mut fixed);
    fixed
}

/// The nodes to treat as leaves from the start: those at their cap (their
/// sawtooth value), with their whole end component.
fn capped(m: &[MNode], mecs: &Mecs, v: &[f64]) -> Vec<bool> {
    let mut leaf: Vec<bool> = (0..m.len()).map(|i| v[i] >= m[i].cap).collect();
    spread(mecs, &mut leaf);
    leaf
}

/// Makes every member of a component with a leaf a leaf.
fn spread(mecs: &Mecs, leaf: &mut [bool]) {
    let mut hit = vec![false; mecs.count];
    for (i, &l) in leaf.iter().enumerate() {
        let c = mecs.component[i];
        if l && c != Mecs::NONE {
            hit[c as usize] = true;
        }
    }
    for (i, l) in leaf.iter_mut().enumerate() {
        let c = mecs.component[i];
        if c != Mecs::NONE && hit[c as usize] {
            *l = true;
        }
    }
}

/// Checks the candidate `v` (leaves at their caps). With `prune`, failing
/// nodes become leaves (with their component) and the check repeats until
/// nothing fails; returns the values, the leaves and the failures left.
fn settle(
    m: &[MNode],
    mecs: &Mecs,
    mut v: Vec<f64>,
    mut leaf: Vec<bool>,
    prune: bool,
    work: &mut u64,
) -> (Vec<f64>, Vec<bool>, usize) {
    for i in 0..m.len() {
        if leaf[i] {
            v[i] = m[i].cap;
        }
    }
    loop {
        let failing: Vec<usize> = (0..m.len())
            .filter(|&i| !leaf[i] && !holds(m, &v, i))
            .collect();
        *work += m.iter().map(|n| n.actions.len() as u64).sum::<u64>();
        if failing.is_empty() || !prune {
            return (v, leaf, failing.len());
        }
        for i in failing {
            leaf[i] = true;
        }
        spread(mecs, &mut leaf);
        for i in 0..m.len() {
            if leaf[i] {
                v[i] = m[i].cap;
            }
        }
    }
}
