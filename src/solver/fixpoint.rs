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
//! **The finite MDP `M`.** The model is read as its rows normalised to sum
//! 1 (as [`crate::graph::interval`] reads the MDP): `T̂ = T / ρ`, `Ô = O / σ`
//! with `ρ`, `σ` the exact row sums. A child `c` of `(n, a)` is an *exact
//! edge* when `c` is expanded and the exact unnormalised posterior
//! `ĵ(s') = Ô(o|s') Σ_s b_n(s) T̂(s'|s, a)` is exactly proportional to the
//! stored child `b_c`: decided once per edge in exact dyadic arithmetic
//! ([`super::dyadic`]; the states of `b_n` are grouped by `ρ` and the
//! proportionality is cross-multiplied by the `σ`s, so no division is
//! needed) and cached. Then the normalised belief `b̂_n = b_n / |b_n|`
//! moves to `b̂_c` with probability `w = |ĵ| / |b_n|`, exactly, in the true
//! belief MDP. `M`'s nodes are the expanded beliefs that exact edges touch
//! (a node without any is a plain backup of its leaves, which SARSOP does
//! anyway); every other child is a *leaf* with a sound payoff: its sawtooth
//! value plus the merge slack, as in a plain backup, with the backup's
//! rounding margin. So `M` is an exact piece of the true belief MDP with
//! sound payoffs where it ends.
//!
//! **Why it is sound.** Let `B` be `M`'s Bellman operator (exact weights,
//! payoffs as above). By induction on `k`, the `k`-step optimal value `V_k`
//! satisfies `V_k ≤ B^k(0)` on `M` (a backup of the true belief MDP along an
//! exact edge *is* `B`'s; along a leaf it is bounded by the payoff because
//! `V_{k-1} ≤ V*`); rewards are ≥ 0, so `V* = sup_k V_k ≤ lfp(B)`. By
//! Knaster–Tarski every `v ≥ 0` with `v ≥ B(v)` is above `lfp(B)`, hence
//! above `V*`. The candidate `v` is accepted only when that inequality holds
//! at every node, checked with outward rounding (weights rounded up from the
//! computed probability, its rounding and the row sums' lower bounds, sums
//! widened by `γₙ`, `|b_n|` rounded down), except for the *internal*
//! actions of an end component, where it holds exactly: `v` is constant on
//! each maximal end component of the exact, zero-reward edges, an internal
//! action's reward is exactly 0 and its exact weights sum to at most 1 (the
//! normalised rows), so its backup is at most `v`. A node that fails the check becomes a
//! leaf with its sawtooth value (a whole component at once), and the check is
//! repeated on the rest; what survives is sound. The new value of a node is
//! written back as a sawtooth point `|b_n|↑ · v(n)`, only where it is lower.
//!
//! Loops that are not exact (the true posterior only rounds to the stored
//! belief, or was merged with it within the store's tolerance) stay leaves:
//! a belief that drifts by 10⁻¹⁷ a step may reach a different value after
//! 10¹⁷ steps, and no fixpoint over the rounded graph can know.
//!
//! **How it is computed.** Optimistic value iteration (Hartmanns and
//! Kaminski, CAV 2020): Gauss–Seidel value iteration from below (from the
//! nodes' lower bounds) on the quotient by the maximal end components
//! ([`crate::graph::mec`]), until a sweep changes nothing by more than
//! 10⁻¹³ or the sweep cap; then the guesses `v = x(1 + ε) + ε` for
//! ε = 10⁻¹¹, 10⁻⁹, 10⁻⁷, 10⁻⁵, the first that passes the check wins
//! (capped at the sawtooth value: a node at its cap is a leaf).
//!
//! **Cost and schedule.** A pass costs `O(edges)` per sweep and per check,
//! plus the exactness of each new edge once (exact sums over the posterior's
//! support). SARSOP runs a pass when the trials since the last one have done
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
}

/// The exact sum of a model row and a float lower bound on it.
#[derive(Clone, Debug, Default)]
struct RowSum {
    exact: Dyadic,
    low: f64,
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
const EPSILONS: [f64; 4] = [1e-11, 1e-9, 1e-7, 1e-5];
/// Trials between passes at least.
const MIN_TRIALS: u64 = 8;

/// One node of `M`, with its actions.
struct MNode {
    /// The graph node.
    node: u32,
    /// `|b_n|` rounded down and up.
    l1_low: f64,
    l1_up: f64,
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

    /// The exact sum of row `s` of `matrix` (action `a`), cached, and a
    /// lower bound on it in floating point.
    fn row_sum(cache: &mut [Vec<Option<RowSum>>], a: usize, s: usize, row: &[f64]) -> RowSum {
        if cache[a][s].is_none() {
            let mut exact = Dyadic::zero();
            for &p in row {
                exact.add(&Dyadic::of(p));
            }
            let sum: f64 = row.iter().sum();
            let low = down(sum * (1.0 - gamma(row.len() + 1))).max(0.0);
            cache[a][s] = Some(RowSum { exact, low });
        }
        cache[a][s].clone().expect("cached")
    }

    /// The exactness of every child of `(b, a)` under the normalised model
    /// (see the module doc); a child not expanded is `Unknown`.
    fn exactness(
        &mut self,
        pomdp: &Pomdp,
        view: &impl View,
        b: &[(u32, f64)],
        a: usize,
        edge: &Edge,
    ) -> Vec<Exact> {
        let t = &pomdp.transitions[a];
        let obs = &pomdp.observation_probs[a];
        let mut out = vec![Exact::No; edge.children.len()];
        // Group the states of `b` by their exact row sum ρ: then
        // Σ_s b(s) T(s'|s) / ρ_s = N(s') / Π_k ρ_k with
        // N(s') = Σ_k A_k(s') Π_{l≠k} ρ_l, A_k the group sums.
        let mut groups: Vec<(Dyadic, std::collections::BTreeMap<u32, Dyadic>)> = Vec::new();
        for &(s, p) in b {
            let row = t.row(s as usize);
            let rho = Fixpoint::row_sum(&mut self.row_t, a, s as usize, row.vals).exact;
            if rho.is_zero() {
                return out;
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
            let bp = Dyadic::of(p);
            for (s2, q) in row.iter() {
                groups[k].1.entry(s2).or_default().add(&bp.times(q));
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
        let succ: Vec<(u32, Dyadic)> = succ.into_iter().collect();
        // Every observation of positive exact probability must have its
        // child (a computed probability could underflow to 0): else the
        // children miss mass, and no edge of this action is called exact.
        let seen: std::collections::BTreeSet<u32> =
            edge.children.iter().map(|c| c.observation).collect();
        let covered = succ.iter().all(|(s2, d)| {
            d.is_zero()
                || obs
                    .row(*s2 as usize)
                    .iter()
                    .all(|(o, q)| q <= 0.0 || seen.contains(&o))
        });
        if !covered {
            return out;
        }
        // An exact posterior is within rounding of the stored child, so a
        // child merged from farther away cannot be exact.
        let near = 64.0 * gamma(2 * pomdp.n_states() + 8);
        for (k, c) in edge.children.iter().enumerate() {
            if view.edges(c.node).is_none() {
                out[k] = Exact::Unknown;
                continue;
            }
            if c.slack > near {
                continue;
            }
            let bc = view.belief(c.node);
            out[k] = if self.child_exact(obs, a, &succ, c.observation, bc) {
                Exact::Yes
            } else {
                Exact::No
            };
        }
        out
    }

    /// Whether `O(o|s') N(s') / σ_{s'}` (σ the observation row sums) is
    /// exactly proportional to `bc`.
    fn child_exact(
        &mut self,
        obs: &crate::model::SparseMatrix,
        a: usize,
        succ: &[(u32, Dyadic)],
        o: u32,
        bc: &[(u32, f64)],
    ) -> bool {
        // (s', O(o|s') N(s'), σ_{s'}) on the posterior's support.
        let mut joint: Vec<(u32, Dyadic, Dyadic)> = Vec::with_capacity(bc.len());
        for (s2, d) in succ {
            let row = obs.row(*s2 as usize);
            let q = row.iter().find(|&(x, _)| x == o).map_or(0.0, |e| e.1);
            if q > 0.0 && !d.is_zero() {
                let sigma = Fixpoint::row_sum(&mut self.row_o, a, *s2 as usize, row.vals).exact;
                joint.push((*s2, d.times(q), sigma));
            }
        }
        if joint.is_empty()
            || joint.len() != bc.len()
            || joint.iter().zip(bc).any(|(j, c)| j.0 != c.0)
        {
            return false;
        }
        // j(s') σ_t bc(t) = j(t) σ_{s'} bc(s') for the first state t.
        let (j0, sigma0, c0) = (&joint[0].1, &joint[0].2, bc[0].1);
        let left0 = sigma0.times(c0);
        joint.iter().zip(bc).all(|((_, j, sigma), &(_, c))| {
            j.mul(&left0).compare(&j0.mul(&sigma.times(c))) == Ordering::Equal
        })
    }

    /// The smallest float lower bound of the row sums of `states` in
    /// `cache` (action `a`).
    fn least_row_sum(
        cache: &mut [Vec<Option<RowSum>>],
        matrix: &crate::model::SparseMatrix,
        a: usize,
        states: &[(u32, f64)],
    ) -> f64 {
        states
            .iter()
            .map(|&(s, _)| Fixpoint::row_sum(cache, a, s as usize, matrix.row(s as usize).vals).low)
            .fold(f64::INFINITY, f64::min)
    }

    /// The exactness flags of node `n`'s edges, computing what is unknown.
    fn flags(&mut self, pomdp: &Pomdp, view: &impl View, n: u32) -> Vec<Vec<bool>> {
        let edges = view.edges(n).expect("expanded");
        if self.exact.len() <= n as usize {
            self.exact.resize(n as usize + 1, None);
        }
        let b = view.belief(n);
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
                let terms: usize = b
                    .iter()
                    .map(|&(s, _)| pomdp.transitions[a].row(s as usize).len())
                    .sum::<usize>()
                    + e.children
                        .iter()
                        .map(|c| view.belief(c.node).len())
                        .sum::<usize>();
                self.exact_work += EXACT_COST * terms as u64;
                let fresh = self.exactness(pomdp, view, b, a, e);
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
        let mut in_m = vec![false; n_graph];
        let mut all_flags: Vec<Option<Vec<Vec<bool>>>> = vec![None; n_graph];
        for n in 0..n_graph as u32 {
            if let Some(edges) = view.edges(n) {
                let flags = self.flags(pomdp, view, n);
                let children: usize = edges.iter().map(|e| e.children.len()).sum();
                result.work += children as u64;
                result.graph_children += children;
                result.graph_nodes += 1;
                for (a, e) in edges.iter().enumerate() {
                    for (k, c) in e.children.iter().enumerate() {
                        if flags[a][k] {
                            in_m[n as usize] = true;
                            in_m[c.node as usize] = true;
                        }
                    }
                }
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
        let w_up = 1.0 + gamma(2 * pomdp.n_states() + 8);
        let mut m: Vec<MNode> = Vec::with_capacity(members.len());
        for &n in &members {
            let b = view.belief(n);
            let sum: f64 = b.iter().map(|e| e.1).sum();
            let l1_low = down(sum * (1.0 - gamma(b.len() + 1)));
            let l1_up = up(sum * (1.0 + gamma(b.len() + 1)));
            let flags = all_flags[n as usize].take().expect("expanded");
            let margin = mags.upper_margin(l1_up);
            let edges = view.edges(n).expect("expanded");
            let mut actions = Vec::with_capacity(edges.len());
            for (a, e) in edges.iter().enumerate() {
                let mut constant = e.reward;
                let mut exact = Vec::new();
                let rho = if flags[a].iter().any(|&f| f) {
                    Fixpoint::least_row_sum(&mut self.row_t, &pomdp.transitions[a], a, b)
                } else {
                    1.0
                };
                for (k, c) in e.children.iter().enumerate() {
                    let i = index[c.node as usize];
                    if flags[a][k] && i != u32::MAX {
                        // The normalised model's weight: the computed
                        // probability, its rounding, and the row sums.
                        let sigma = Fixpoint::least_row_sum(
                            &mut self.row_o,
                            &pomdp.observation_probs[a],
                            a,
                            view.belief(c.node),
                        );
                        exact.push((i, up(up(c.probability * w_up) / (rho * sigma))));
                    } else {
                        constant += c.probability * (view.upper(c.node) + value * c.slack);
                    }
                }
                let zero = b.iter().all(|&(s, _)| pomdp.rewards[a][s as usize] == 0.0);
                let eligible = zero && exact.len() == e.children.len();
                result.children += e.children.len();
                actions.push(MAction {
                    constant: constant + margin,
                    exact,
                    eligible,
                    internal: false,
                });
            }
            m.push(MNode {
                node: n,
                l1_low,
                l1_up,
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
        // Value iteration from below.
        let mut x = vec![0.0f64; classes];
        let mut cap = vec![0.0f64; classes];
        for (i, node) in m.iter().enumerate() {
            let start = (view.lower(node.node) / node.l1_up).max(0.0);
            let c = class(i);
            x[c] = x[c].max(start.min(node.cap));
            cap[c] = cap[c].max(node.cap);
        }
        let top = cap.iter().fold(0.0f64, |a, &b| a.max(b));
        let per_sweep = result.children.max(1) as u64;
        let sweeps = ((MAX_PASS_WORK / per_sweep) as usize).clamp(4, MAX_SWEEPS);
        for _ in 0..sweeps {
            result.work += per_sweep;
            let mut change = 0.0f64;
            for i in (0..m.len()).rev() {
                let c = class(i);
                let q = best_backup(&m[i], &|j| x[class(j as usize)]).min(top);
                if q > x[c] {
                    change = change.max(q - x[c]);
                    x[c] = q;
                }
            }
            if change <= 1e-13 * (1.0 + top) {
                break;
            }
        }
        // The guesses, then the check.
        let mut accepted: Option<(Vec<f64>, Vec<bool>)> = None;
        for (k, &eps) in EPSILONS.iter().enumerate() {
            let v: Vec<f64> = (0..m.len())
                .map(|i| (x[class(i)] * (1.0 + eps) + eps).min(m[i].cap))
                .collect();
            let leaf = capped(&m, &mecs, &v);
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
                let point = up(v[i] * node.l1_up);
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
