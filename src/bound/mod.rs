//! An upper bound on `Pr^max(b0 ⊨ φ)` computed on φ itself, where the
//! reachability proxy overstates it.
//!
//! The proxy's upper bound (reach the accepting end components of the
//! product's underlying MDP) bounds φ for every formula, but it can be far
//! above the truth: on "guess" `G p` it is 1 for a value of ½
//! (`ltl-semantics.md` §1). This module bounds the value of φ directly.
//!
//! **Why it is sound, for every formula.** On the product POMDP (states
//! `(s, q)`, the model's observations, no success absorption), write
//! `W(b) = sup_σ Pr^σ_b(acc)` for the value of the Rabin acceptance from
//! belief `b`. Acceptance is prefix-independent once `q` is part of the
//! state, so `W` satisfies the Bellman equation `W = B W` with
//! `(B V)(b) = max_a Σ_z p(z | b, a) V(τ(b, a, z))` — no rewards, no end
//! components in the argument. And `W(y) = sup_σ Σ_s y(s) v_σ(s)` for a
//! fixed observation-based σ is linear in `y`, so `W` is convex and
//! positively homogeneous: the sawtooth of [`crate::solver::upper`]
//! (`UpperBound`) over corners `c(s) ≥ W(e_s)` and points `v_i ≥ W(b_i)` is
//! an upper bound on `W` everywhere (its module doc proves it for any such
//! function). `B` is monotone, so if `U ≥ W` then `B U ≥ B W = W`: a point
//! set by a backup of a sound upper bound is sound, at any depth, however
//! the beliefs were chosen. The corners are the product MDP's certified
//! values of "reach an accepting end component" (interval iteration from
//! above), which bound the POMDP's value at `e_s` since full observation
//! only helps. No end component is ever collapsed: that step (sound for the
//! proxy, a least fixpoint) would be unsound here.
//!
//! **When it is exact in the limit.** For a *safety* automaton — every run
//! that avoids the states with an empty language (the rejecting sink) is
//! accepted: `G p`, `G (p -> X q)` — `W` is the *greatest* fixpoint of `B`
//! with the sink at 0, and backups from above decrease to it; finite
//! horizons give upper bounds on the way ("guess": one backup at the belief
//! `{x, y}` gives ½). [`is_safety`] decides the shape exactly (a search for
//! a rejecting cycle among the non-sink states, as Streett emptiness). For
//! other formulas backups from above converge to the greatest fixpoint,
//! which may lie above `W`: still sound, and it helps where the loss is a
//! visible step (drone `G !det & GF b`: detection at the first step is
//! unavoidable with probability 1/96).
//!
//! **Search.** Upper-bound-only trials from `b0` (HSVI's exploration
//! without a lower bound): at each belief, back up, follow the action with
//! the largest bound and the observation with the largest
//! `p(z) · U(τ(b, a, z))`, stop at [`UpperConfig::max_depth`] or when the
//! path's weight is below [`UpperConfig::min_weight`], then back up the path
//! bottom-up. Cost: per backup `|A|` belief splits and one sawtooth
//! evaluation per child; the product exploration and one interval
//! iteration first. Bounded by [`UpperConfig::max_backups`], the
//! [`Budget`] (one unit per successor entry of a split) and its deadline.
//!
//! *Alternative rejected*: running SARSOP on a rewritten problem. Its
//! belief-graph fixpoint collapses end components and its settled-state
//! analysis fixes unrewarded states at 0, both right for reachability and
//! both unsound for a greatest fixpoint.

use web_time::Instant;

use crate::automaton::Dra;
use crate::graph::{interval_iteration, sound_expectation, IntervalConfig};
use crate::model::{Labels, Pomdp, SparseMatrix};
use crate::product::build::explore;
use crate::product::success::success_states;
use crate::product::{ProductConfig, ProductError};
use crate::search::{Budget, Cut};
use crate::solver::belief::{BeliefId, BeliefStore, Splitter};
use crate::solver::rounding::Magnitudes;
use crate::solver::upper::UpperBound;
use crate::util::rounding::l1_up;

/// Limits of the upper-bound search.
#[derive(Clone, Debug, PartialEq)]
pub struct UpperConfig {
    /// The most backups (default 20,000).
    pub max_backups: u64,
    /// The deepest belief of a trial (default 200).
    pub max_depth: usize,
    /// A trial stops where its path's probability times the bound there is
    /// below this share of the root's bound (default `1e-7`).
    pub min_weight: f64,
    /// Trials without improving the root by more than `1e-12` before the
    /// search stops (default 50).
    pub patience: u64,
    /// The most belief entries stored (default 4,000,000, ~50 MB): the
    /// trials stop there.
    pub max_entries: usize,
    /// Limits of the product exploration (default 2,000,000 states,
    /// 512 MiB).
    pub product: ProductConfig,
}

impl Default for UpperConfig {
    fn default() -> UpperConfig {
        UpperConfig {
            max_backups: 20_000,
            max_depth: 200,
            min_weight: 1e-7,
            patience: 50,
            max_entries: 4_000_000,
            product: ProductConfig {
                max_states: 2_000_000,
                max_bytes: 1 << 29,
                ..ProductConfig::default()
            },
        }
    }
}

/// What the search proved.
#[derive(Clone, Debug, PartialEq)]
pub struct UpperOutcome {
    /// A certified upper bound on `Pr^max(b0 ⊨ φ)`.
    pub upper: f64,
    /// The product MDP's bound at `b0`, before any backup.
    pub mdp_upper: f64,
    /// Whether φ's automaton is a safety automaton (the bound then
    /// converges to the value).
    pub safety: bool,
    /// Backups done.
    pub backups: u64,
    /// Beliefs stored.
    pub beliefs: usize,
    /// Why it stopped early, if it was cut.
    pub cut: Option<Cut>,
    /// Seconds.
    pub seconds: f64,
}

/// Whether `dra` is a safety automaton: every run that never enters a
/// state with an empty language is accepted (see the module doc).
pub fn is_safety(dra: &Dra) -> bool {
    let dead = empty_language(dra);
    let live: Vec<u32> = (0..dra.n_states as u32)
        .filter(|&q| !dead[q as usize])
        .collect();
    !has_rejecting_cycle(dra, &live)
}

/// The automaton's edges (any letter), deduplicated.
fn successors(dra: &Dra) -> Vec<Vec<u32>> {
    let l = dra.n_letters();
    (0..dra.n_states)
        .map(|q| {
            let mut v: Vec<u32> = dra.delta[q * l..(q + 1) * l].to_vec();
            v.sort_unstable();
            v.dedup();
            v
        })
        .collect()
}

/// The strongly connected components of the subgraph on `nodes` with a
/// cycle (more than one state, or a self-loop).
fn cyclic_components(succ: &[Vec<u32>], nodes: &[u32]) -> Vec<Vec<u32>> {
    let n = succ.len();
    let mut include = vec![false; n];
    nodes.iter().for_each(|&q| include[q as usize] = true);
    let mut offsets = vec![0usize];
    let mut targets = Vec::new();
    for row in succ {
        targets.extend(row.iter().copied().filter(|&t| include[t as usize]));
        offsets.push(targets.len());
    }
    let g = crate::graph::Digraph { offsets, targets };
    let sccs = crate::graph::strongly_connected_components(&g, &include);
    let mut members = vec![Vec::new(); sccs.count];
    for &q in nodes {
        members[sccs.component[q as usize] as usize].push(q);
    }
    members
        .into_iter()
        .filter(|c| c.len() > 1 || succ[c[0] as usize].contains(&c[0]))
        .collect()
}

/// Automaton states from which no run is accepted (no reachable cycle
/// satisfies a pair).
pub fn empty_language(dra: &Dra) -> Vec<bool> {
    let succ = successors(dra);
    let all: Vec<u32> = (0..dra.n_states as u32).collect();
    let mut good = vec![false; dra.n_states];
    for pair in &dra.pairs {
        let mut fin = vec![false; dra.n_states];
        pair.fin.iter().for_each(|&q| fin[q as usize] = true);
        let allowed: Vec<u32> = all.iter().copied().filter(|&q| !fin[q as usize]).collect();
        for c in cyclic_components(&succ, &allowed) {
            if c.iter().any(|q| pair.inf.contains(q)) {
                c.iter().for_each(|&q| good[q as usize] = true);
            }
        }
    }
    // Backward closure: states that reach a good cycle.
    let mut changed = true;
    while changed {
        changed = false;
        for q in 0..dra.n_states {
            if !good[q] && succ[q].iter().any(|&t| good[t as usize]) {
                good[q] = true;
                changed = true;
            }
        }
    }
    good.iter().map(|&g| !g).collect()
}

/// Whether some cycle among `nodes` is rejected (Streett emptiness: a
/// component that satisfies pair `i` has its rejected cycles outside `K_i`).
fn has_rejecting_cycle(dra: &Dra, nodes: &[u32]) -> bool {
    let succ = successors(dra);
    let mut work = vec![nodes.to_vec()];
    while let Some(set) = work.pop() {
        for c in cyclic_components(&succ, &set) {
            let satisfied = dra.pairs.iter().find(|p| {
                c.iter().all(|q| !p.fin.contains(q)) && c.iter().any(|q| p.inf.contains(q))
            });
            match satisfied {
                None => return true,
                Some(p) => work.push(c.into_iter().filter(|q| !p.inf.contains(q)).collect()),
            }
        }
    }
    false
}

/// The product POMDP `model ⊗ dra` (no success absorption, zero rewards,
/// the model's observations of the state entered) and its corners: the
/// product MDP's certified upper bounds on reaching an accepting end
/// component.
fn product_pomdp(
    model: &Pomdp,
    dra: &Dra,
    config: &ProductConfig,
) -> Result<(Pomdp, Vec<f64>), ProductError> {
    let raw = explore(model, dra, config)?;
    let success = success_states(&raw.mdp, &raw.aut_state, dra).success;
    let bounds = interval_iteration(&raw.mdp, &success, &IntervalConfig::default());
    let n = raw.mdp.n_states();
    let n_a = model.n_actions();
    let mut transitions = vec![SparseMatrix::with_cols(n); n_a];
    let mut observation_probs = vec![SparseMatrix::with_cols(model.n_observations()); n_a];
    let mut buf: Vec<(u32, f64)> = Vec::new();
    for p in 0..n {
        let s = raw.model_state[p] as usize;
        for (k, c) in raw.mdp.choices(p).enumerate() {
            buf.clear();
            buf.extend(
                raw.mdp
                    .successors(c)
                    .iter()
                    .copied()
                    .zip(raw.mdp.probabilities(c).iter().copied()),
            );
            transitions[k].push_row(&mut buf);
            buf.clear();
            buf.extend(model.observation_probs[k].row(s).iter());
            observation_probs[k].push_row(&mut buf);
        }
    }
    let pomdp = Pomdp {
        states: (0..n).map(|p| format!("p{p}")).collect(),
        actions: model.actions.clone(),
        observations: model.observations.clone(),
        discount: 1.0,
        transitions,
        observation_probs,
        rewards: vec![vec![0.0; n]; n_a],
        initial: raw.initial,
        labels: Labels::default(),
        terminal: Vec::new(),
    };
    Ok((pomdp, bounds.upper))
}

/// A certified upper bound on `Pr^max(b0 ⊨ φ)` by backups from above (see
/// the module doc); stops early once the bound is at most `stop_at` (the
/// certified lower bound: nothing left to prove).
pub fn objective_upper(
    model: &Pomdp,
    dra: &Dra,
    stop_at: f64,
    config: &UpperConfig,
    budget: &mut Budget,
) -> Result<UpperOutcome, ProductError> {
    let start = Instant::now();
    let safety = is_safety(dra);
    let (pomdp, corners) = product_pomdp(model, dra, &config.product)?;
    let zeros = vec![0.0; corners.len()];
    let mdp_upper = sound_expectation(&pomdp.initial, &zeros, &corners)
        .1
        .min(1.0);
    let mut mags = Magnitudes::of(&pomdp);
    mags.value = 1.0;
    let mut search = Trials {
        upper: UpperBound::new(corners, Vec::new(), mags),
        store: BeliefStore::new(1e-12),
        splitter: Splitter::new(&pomdp),
        pomdp: &pomdp,
        backups: 0,
        entries: 0,
    };
    budget.spend(pomdp.n_states() as u64);
    let (root, _) = search.store.intern(&pomdp.initial);
    let mut best = mdp_upper;
    let mut idle = 0u64;
    let mut cut = None;
    while best > stop_at + 1e-12 {
        if search.backups >= config.max_backups || idle >= config.patience {
            break;
        }
        if search.entries > config.max_entries {
            cut = Some(Cut::Work);
            break;
        }
        if budget.exhausted() {
            cut = budget.cut();
            break;
        }
        let spent = search.trial(root, config, best, budget);
        budget.spend(spent);
        let v = search.value(root).min(1.0);
        if v < best - 1e-12 {
            best = v;
            idle = 0;
        } else {
            idle += 1;
        }
    }
    Ok(UpperOutcome {
        upper: best.max(0.0),
        mdp_upper,
        safety,
        backups: search.backups,
        beliefs: search.store.len(),
        cut,
        seconds: start.elapsed().as_secs_f64(),
    })
}

/// The trial search's state.
struct Trials<'a> {
    upper: UpperBound,
    store: BeliefStore,
    splitter: Splitter,
    pomdp: &'a Pomdp,
    backups: u64,
    /// Belief entries stored.
    entries: usize,
}

impl Trials<'_> {
    /// The bound at a stored belief.
    fn value(&self, b: BeliefId) -> f64 {
        let y = self.store.get(b);
        self.upper.value_since(&self.store, y, 0, f64::INFINITY)
    }

    /// Backs up belief `b`: sets its point to `max_a Σ_z p_z U(b_az)` plus
    /// the rounding margin, and returns the best action's children (belief,
    /// probability, bound) with the work done.
    fn backup(&mut self, b: BeliefId) -> (Vec<(BeliefId, f64, f64)>, u64) {
        let n_a = self.pomdp.n_actions();
        let mut best = f64::NEG_INFINITY;
        let mut best_children = Vec::new();
        let mut work = 0u64;
        let y: Vec<(u32, f64)> = self.store.get(b).to_vec();
        for a in 0..n_a as u32 {
            let outcomes = self.splitter.split(self.pomdp, &y, a).to_vec();
            let mut q = 0.0;
            let mut children = Vec::with_capacity(outcomes.len());
            for o in &outcomes {
                let post = self.splitter.posterior(o).to_vec();
                work += post.len() as u64;
                let u = self
                    .upper
                    .value_since(&self.store, &post, 0, f64::INFINITY)
                    .min(1.0);
                q += o.probability * u;
                children.push((post, o.probability, u));
            }
            if q > best {
                best = q;
                best_children = children;
            }
        }
        let v = best + self.upper.margin(l1_up(&y));
        self.upper.set(&self.store, b, v);
        self.backups += 1;
        let children = best_children
            .into_iter()
            .map(|(post, p, u)| {
                let (id, new) = self.store.intern(&post);
                if new {
                    self.entries += post.len();
                }
                (id, p, u)
            })
            .collect();
        (children, work)
    }

    /// One trial from `root`; returns the work done.
    fn trial(&mut self, root: BeliefId, config: &UpperConfig, scale: f64, budget: &Budget) -> u64 {
        let mut path = vec![root];
        let mut weight = 1.0;
        let mut work = 0u64;
        let floor = config.min_weight * scale.max(1e-300);
        while path.len() <= config.max_depth {
            if work >= budget.left() {
                break;
            }
            let b = *path.last().expect("non-empty path");
            let (children, w) = self.backup(b);
            work += w;
            let Some(&(next, p, _)) = children
                .iter()
                .filter(|c| c.2 > 0.0)
                .max_by(|x, y| (x.1 * x.2).total_cmp(&(y.1 * y.2)))
            else {
                break;
            };
            weight *= p;
            if weight * self.value(next) < floor || path.contains(&next) {
                break;
            }
            path.push(next);
        }
        // Bottom-up, so each backup reads its children's new points.
        for &b in path.iter().rev() {
            let (_, w) = self.backup(b);
            work += w;
        }
        work
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::automaton::translate::translate;
    use crate::ltl;

    fn dra(text: &str) -> Dra {
        translate(&ltl::parse(text).unwrap()).unwrap()
    }

    #[test]
    fn safety_shapes_are_recognised() {
        for f in ["G p", "G (p -> X q)", "G !p & G (p -> X q)", "p & X G q"] {
            assert!(is_safety(&dra(f)), "{f}");
        }
        for f in ["F G p", "G F p", "F p", "G p & F q", "p U q"] {
            assert!(!is_safety(&dra(f)), "{f}");
        }
    }
}
