//! Searching small finite-state controllers directly, each evaluated
//! exactly: lower bounds on `Pr^max(b0 ⊨ φ)` that neither the plan nor the
//! belief supports give.
//!
//! The plan optimises the reachability proxy, which overstates φ when the
//! agent cannot see where it is (`ltl-semantics.md` §1), and the support
//! certificate of [`crate::support`] can be 0 where a small controller wins
//! surely: on a blind model with `F G p`, "alternate a1, a0" drains the
//! transient states geometrically, so no belief support is ever free of the
//! `Fin` states (§6, the almost-sure coBüchi case). The only general way to
//! certify such values is to name a controller and evaluate it exactly
//! ([`crate::chain`]); this module names many.
//!
//! **Families.** A [`Family`] has `memory` values `m` and one of two shapes:
//! - *Moore* (`reads_observation = false`): node `m` plays `γ(m)`; after
//!   action `a` and observation `z` it moves to `δ(m, a, z)`. With one
//!   memory value these are "always a" and "uniform".
//! - *observation-based*: node `(m, z)` (the memory and the last
//!   observation; a start symbol before the first) plays `γ(m, z)` and moves
//!   to `(δ(m, a, z'), z')`. With one memory value this is the memoryless
//!   observation-based strategy.
//!
//! Each `γ` is a deterministic action or the uniform distribution over all
//! actions (randomisation matters: `ltl-semantics.md` §4). Every controller
//! of a family is a [`Controller`] and is evaluated by [`chain::evaluate`],
//! so every value reported is certified whatever the search did to find it.
//!
//! **Search** (after PAYNT's inductive synthesis: a family of controllers
//! given by "holes" — the `γ` and `δ` entries — explored over their
//! assignments; Andriushchenko, Češka, Junges, Katoen, TACAS 2021/CAV 2021,
//! and SAYNT, its belief-seeded variant). A family whose distinct
//! assignments (counting only the `δ` entries of played actions) number at
//! most [`SearchConfig::exhaustive`] is enumerated completely, in order,
//! skipping assignments whose reachable part repeats one already evaluated.
//! Larger families are searched by local improvement: from seeds (the best
//! controller of the smaller families embedded, the plan projected onto the
//! family — the action it plays most often after each observation —, and
//! the support strategy likewise), change one hole at a time, keep a
//! strict improvement, and restart from a perturbed best when a whole pass
//! improves nothing. PAYNT's abstraction refinement (bounding whole
//! sub-families on a quotient MDP) was weighed and not built: its bounds
//! need a game or MDP solve per split, while here the families that matter
//! are small enough to enumerate, and the large ones are where no
//! enumeration helps anyway.
//!
//! **Cost and limits.** Every evaluation builds a chain of at most
//! `|S × Q| · nodes` states; the search stops at the [`Budget`]'s work or
//! deadline (checked between evaluations), at
//! [`SearchConfig::max_evaluations`], or as soon as a controller meets
//! `target` (no controller can do better than an upper bound). A cut search
//! says so ([`SearchOutcome::cut`]) and keeps the best it proved.

pub mod budget;

pub use budget::{Budget, Cut};

use std::collections::HashSet;

use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};

use crate::automaton::Dra;
use crate::chain::{self, Chain, ChainConfig, Evaluation};
use crate::controller::{Controller, Node};
use crate::model::{Distribution, Pomdp};

/// Limits of the search.
#[derive(Clone, Debug, PartialEq)]
pub struct SearchConfig {
    /// The most memory values of a family (default 3).
    pub max_memory: usize,
    /// Families with at most this many distinct assignments are enumerated
    /// completely (default 20,000).
    pub exhaustive: u64,
    /// The most controllers evaluated in all (default 200,000).
    pub max_evaluations: u64,
    /// Seed of the local search's random choices (default 0).
    pub seed: u64,
}

impl Default for SearchConfig {
    fn default() -> SearchConfig {
        SearchConfig {
            max_memory: 3,
            exhaustive: 20_000,
            max_evaluations: 200_000,
            seed: 0,
        }
    }
}

/// A family of controllers (see the module doc).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Family {
    /// Memory values.
    pub memory: usize,
    /// Whether the action reads the last observation.
    pub reads_observation: bool,
}

impl std::fmt::Display for Family {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match (self.reads_observation, self.memory) {
            (true, 1) => write!(f, "memoryless observation-based"),
            (true, k) => write!(f, "{k} memory values × last observation"),
            (false, 1) => write!(f, "1 node"),
            (false, k) => write!(f, "{k} nodes"),
        }
    }
}

/// How a family was searched.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum How {
    /// Every distinct assignment.
    Exhaustive,
    /// Local improvement from seeds.
    Local,
}

impl std::fmt::Display for How {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            How::Exhaustive => "exhaustive",
            How::Local => "local",
        })
    }
}

/// The best controller found, with its certified value and chain.
#[derive(Clone, Debug)]
pub struct Found {
    /// The controller (its reachable nodes).
    pub controller: Controller,
    /// Its certified value.
    pub evaluation: Evaluation,
    /// Its chain.
    pub chain: Chain,
    /// The family it belongs to.
    pub family: Family,
    /// How that family was searched.
    pub how: How,
}

/// What one family's search did.
#[derive(Clone, Debug, PartialEq)]
pub struct FamilyRun {
    /// The family.
    pub family: Family,
    /// How it was searched.
    pub how: How,
    /// Controllers evaluated in it.
    pub evaluations: u64,
    /// The best certified lower bound in it (0 when none was evaluated).
    pub best: f64,
    /// Whether it was finished (enumerated completely, or local search
    /// ended at a local optimum for every restart).
    pub complete: bool,
}

/// The search's result.
#[derive(Clone, Debug)]
pub struct SearchOutcome {
    /// The best controller, when one was evaluated.
    pub best: Option<Found>,
    /// Controllers evaluated.
    pub evaluations: u64,
    /// Per family.
    pub families: Vec<FamilyRun>,
    /// Why the search stopped early, if it did.
    pub cut: Option<Cut>,
    /// Whether it stopped because a controller met the target.
    pub met_target: bool,
    /// The first evaluation error (a chain over its limits), if any.
    pub error: Option<chain::ChainError>,
}

/// Searches the families up to [`SearchConfig::max_memory`] for the
/// controller with the best certified value of φ; stops once one reaches
/// `target` (an upper bound on every controller's value). `seeds` are
/// controllers to project onto the families (the plan, the support
/// strategy).
pub fn search(
    model: &Pomdp,
    dra: &Dra,
    seeds: &[&Controller],
    target: f64,
    config: &SearchConfig,
    chain_config: &ChainConfig,
    budget: &mut Budget,
) -> SearchOutcome {
    let mut s = Searcher {
        model,
        dra,
        chain_config,
        target,
        max_evaluations: config.max_evaluations,
        out: SearchOutcome {
            best: None,
            evaluations: 0,
            families: Vec::new(),
            cut: None,
            met_target: false,
            error: None,
        },
        seen: HashSet::new(),
        rng: StdRng::seed_from_u64(config.seed),
    };
    let n_a = model.n_actions();
    let n_z = model.n_observations();
    if n_a == 0 || n_z == 0 {
        return s.out;
    }
    let mut families = vec![Family {
        memory: 1,
        reads_observation: true,
    }];
    for k in 2..=config.max_memory {
        families.push(Family {
            memory: k,
            reads_observation: false,
        });
        families.push(Family {
            memory: k,
            reads_observation: true,
        });
    }
    // Seeds, as memoryless observation-based assignments.
    let projected: Vec<Vec<Distribution>> = seeds
        .iter()
        .filter(|c| c.n_actions == n_a && c.n_observations == n_z)
        .map(|c| project(c))
        .collect();
    let mut best_params: Vec<(Space, Params)> = Vec::new();
    for (i, &family) in families.iter().enumerate() {
        if s.done(budget) {
            break;
        }
        let space = Space::new(family, n_a, n_z);
        let count = space.count(config.exhaustive.min(config.max_evaluations));
        s.seen.clear();
        let before = s.out.evaluations;
        let mut run = FamilyRun {
            family,
            how: How::Exhaustive,
            evaluations: 0,
            best: 0.0,
            complete: false,
        };
        // Later families keep a share of what is left.
        let mut part = budget.share(budget.left() / (families.len() - i) as u64 * 2);
        let mut family_best = None;
        if count.is_some() {
            run.complete = s.exhaustive(&space, &mut part, &mut family_best);
        } else {
            run.how = How::Local;
            let mut starts: Vec<Params> = best_params
                .iter()
                .filter_map(|(from, p)| space.embed(from, p))
                .collect();
            starts.extend(projected.iter().map(|act| space.playing(act)));
            if starts.is_empty() {
                starts.push(space.uniform());
            }
            run.complete = s.local(&space, starts, &mut part, &mut family_best);
        }
        budget.absorb(&part);
        if !run.complete && s.out.cut.is_none() && !s.out.met_target {
            // This family's share ran out (or the evaluations did).
            s.out.cut = part.cut().or(Some(Cut::Work));
        }
        run.evaluations = s.out.evaluations - before;
        if let Some((p, v)) = family_best {
            run.best = v;
            best_params.push((space, p));
        }
        s.out.families.push(run);
    }
    if s.out.cut.is_none() && !s.out.met_target {
        s.out.cut = budget.cut();
    }
    // The best again at full precision, when screening left it open.
    if let Some(found) = &mut s.out.best {
        if !found.evaluation.converged {
            if let Ok((e, ch)) = chain::evaluate(model, dra, &found.controller, chain_config) {
                budget.spend(evaluation_work(&e, chain_config.max_work));
                if e.lower >= found.evaluation.lower {
                    found.evaluation = e;
                    found.chain = ch;
                }
            }
        }
    }
    s.out
}

/// A family's holes and options.
#[derive(Clone, Debug)]
struct Space {
    family: Family,
    n_a: usize,
    n_z: usize,
    /// The action distributions a `γ` hole may take.
    options: Vec<Distribution>,
}

/// One assignment of a family's holes.
#[derive(Clone, Debug, PartialEq, Eq, Hash)]
struct Params {
    /// `γ`: per Moore node, or per (memory, last observation or start).
    gamma: Vec<u16>,
    /// `δ[(m · |A| + a) · |Z| + z]`: the next memory value.
    delta: Vec<u16>,
}

impl Space {
    fn new(family: Family, n_a: usize, n_z: usize) -> Space {
        let mut options: Vec<Distribution> = (0..n_a as u32).map(|a| vec![(a, 1.0)]).collect();
        if n_a > 1 {
            let w = 1.0 / n_a as f64;
            options.push((0..n_a as u32).map(|a| (a, w)).collect());
        }
        Space {
            family,
            n_a,
            n_z,
            options,
        }
    }

    /// `γ` holes.
    fn n_gamma(&self) -> usize {
        if self.family.reads_observation {
            self.family.memory * (self.n_z + 1)
        } else {
            self.family.memory
        }
    }

    /// The memory value of `γ` hole `g`.
    fn memory_of(&self, g: usize) -> usize {
        if self.family.reads_observation {
            g / (self.n_z + 1)
        } else {
            g
        }
    }

    /// The `δ` holes that matter under `gamma`: those of actions played at
    /// their memory value (none with one memory value).
    fn live_delta(&self, gamma: &[u16]) -> Vec<usize> {
        let k = self.family.memory;
        if k == 1 {
            return Vec::new();
        }
        let mut played = vec![false; k * self.n_a];
        for (g, &o) in gamma.iter().enumerate() {
            let m = self.memory_of(g);
            for &(a, _) in &self.options[o as usize] {
                played[m * self.n_a + a as usize] = true;
            }
        }
        let mut live = Vec::new();
        for (ma, &p) in played.iter().enumerate() {
            if p {
                live.extend((0..self.n_z).map(|z| ma * self.n_z + z));
            }
        }
        live
    }

    /// The number of assignments (live `δ` holes only), when at most `limit`.
    fn count(&self, limit: u64) -> Option<u64> {
        let n_opt = self.options.len() as u64;
        let gammas = n_opt.checked_pow(self.n_gamma() as u32)?;
        if gammas > limit {
            return None;
        }
        let k = self.family.memory as u64;
        let mut total = 0u64;
        let mut gamma = vec![0u16; self.n_gamma()];
        loop {
            let live = self.live_delta(&gamma).len() as u32;
            total = total.checked_add(k.checked_pow(live)?)?;
            if total > limit {
                return None;
            }
            if !increment(&mut gamma, self.options.len() as u16) {
                return Some(total);
            }
        }
    }

    fn uniform(&self) -> Params {
        Params {
            gamma: vec![(self.options.len() - 1) as u16; self.n_gamma()],
            delta: vec![0; self.family.memory * self.n_a * self.n_z],
        }
    }

    /// The assignment playing `act[z]` after observation `z` (the last entry
    /// at the start), rounded to the nearest option, memory kept at 0.
    fn playing(&self, act: &[Distribution]) -> Params {
        let option_of = |d: &Distribution| -> u16 {
            if d.len() == 1 {
                d[0].0 as u16
            } else {
                (self.options.len() - 1) as u16
            }
        };
        let mut p = self.uniform();
        let k = self.family.memory;
        if self.family.reads_observation {
            for m in 0..k {
                for (zt, d) in act.iter().enumerate().take(self.n_z + 1) {
                    p.gamma[m * (self.n_z + 1) + zt] = option_of(d);
                }
            }
        } else if let Some(start) = act.last() {
            p.gamma.fill(option_of(start));
        }
        p
    }

    /// `p` of the family `from` as an assignment of this family with the
    /// same controller, when this family contains it.
    fn embed(&self, from: &Space, p: &Params) -> Option<Params> {
        let (f, t) = (from.family, self.family);
        if f.memory > t.memory || (f.reads_observation && !t.reads_observation) {
            return None;
        }
        let mut q = self.uniform();
        for m in 0..t.memory {
            let src = m.min(f.memory - 1);
            for zt in 0..=self.n_z {
                let g_to = if t.reads_observation {
                    m * (self.n_z + 1) + zt
                } else if zt == 0 {
                    m
                } else {
                    continue;
                };
                let g_from = if f.reads_observation {
                    src * (self.n_z + 1) + zt
                } else {
                    src
                };
                q.gamma[g_to] = p.gamma[g_from];
            }
            for a in 0..self.n_a {
                for z in 0..self.n_z {
                    q.delta[(m * self.n_a + a) * self.n_z + z] =
                        p.delta[(src * self.n_a + a) * self.n_z + z];
                }
            }
        }
        Some(q)
    }

    /// The controller of `p`, restricted to its reachable nodes.
    fn controller(&self, p: &Params) -> Controller {
        let (n_a, n_z) = (self.n_a, self.n_z);
        let k = self.family.memory;
        let delta = |m: usize, a: usize, z: usize| p.delta[(m * n_a + a) * n_z + z] as usize;
        let (nodes, initial) = if self.family.reads_observation {
            let id = |m: usize, zt: usize| (m * (n_z + 1) + zt) as u32;
            let nodes = (0..k)
                .flat_map(|m| (0..=n_z).map(move |zt| (m, zt)))
                .map(|(m, zt)| Node {
                    act: self.options[p.gamma[m * (n_z + 1) + zt] as usize].clone(),
                    next: (0..n_a)
                        .flat_map(|a| (0..n_z).map(move |z| (a, z)))
                        .map(|(a, z)| id(delta(m, a, z), z))
                        .collect(),
                })
                .collect();
            (nodes, id(0, n_z))
        } else {
            let nodes = (0..k)
                .map(|m| Node {
                    act: self.options[p.gamma[m] as usize].clone(),
                    next: (0..n_a)
                        .flat_map(|a| (0..n_z).map(move |z| (a, z)))
                        .map(|(a, z)| delta(m, a, z) as u32)
                        .collect(),
                })
                .collect();
            (nodes, 0)
        };
        let full = Controller {
            initial,
            nodes,
            n_actions: n_a,
            n_observations: n_z,
        };
        let keep = full.reachable_nodes();
        full.restrict(&keep)
    }
}

/// Edge visits of a screening evaluation's interval iteration at most.
const SCREEN_WORK: u64 = 1_000_000;

/// The work an evaluation is charged: its chain's states and transitions,
/// and its interval iteration's cap when it did not converge (it then
/// used all of it; a converged one is charged nothing for it: a chain that
/// converges quickly costs little, and a slow one hits the cap).
fn evaluation_work(e: &Evaluation, max_work: u64) -> u64 {
    let built = (e.states + e.transitions) as u64;
    if e.converged {
        built
    } else {
        built + max_work
    }
}

/// The mixed-radix successor of `digits` (each below `radix`); false after
/// the last.
fn increment(digits: &mut [u16], radix: u16) -> bool {
    for d in digits.iter_mut() {
        *d += 1;
        if *d < radix {
            return true;
        }
        *d = 0;
    }
    false
}

/// A controller's signature for "already evaluated": its reachable part,
/// played moves only.
fn signature(c: &Controller) -> Vec<u64> {
    let mut v = vec![c.initial as u64];
    for n in &c.nodes {
        v.push(n.act.len() as u64);
        for &(a, p) in &n.act {
            v.push(a as u64);
            v.push(p.to_bits());
            let row = a as usize * c.n_observations;
            v.extend(
                n.next[row..row + c.n_observations]
                    .iter()
                    .map(|&m| m as u64),
            );
        }
    }
    v
}

/// The action `c` plays most often right after each observation (over its
/// reachable nodes; the initial node's for the start, last).
fn project(c: &Controller) -> Vec<Distribution> {
    let n_z = c.n_observations;
    let n_a = c.n_actions;
    let mut counts = vec![vec![0.0f64; n_a]; n_z];
    for n in c.reachable_nodes() {
        let node = &c.nodes[n as usize];
        for &(a, _) in &node.act {
            for (z, row) in counts.iter_mut().enumerate() {
                let m = node.next[a as usize * n_z + z] as usize;
                for &(b, p) in &c.nodes[m].act {
                    row[b as usize] += p;
                }
            }
        }
    }
    let argmax = |row: &[f64]| -> Option<u32> {
        let best = row.iter().copied().fold(0.0f64, f64::max);
        (best > 0.0).then(|| row.iter().position(|&x| x == best).unwrap_or(0) as u32)
    };
    let start = &c.nodes[c.initial as usize].act;
    let start = if start.len() == 1 {
        start.clone()
    } else {
        (0..n_a as u32).map(|a| (a, 1.0 / n_a as f64)).collect()
    };
    let mut out: Vec<Distribution> = counts
        .iter()
        .map(|row| match argmax(row) {
            Some(a) => vec![(a, 1.0)],
            None => start.clone(),
        })
        .collect();
    out.push(start);
    out
}

/// The search's state across families.
struct Searcher<'a> {
    model: &'a Pomdp,
    dra: &'a Dra,
    chain_config: &'a ChainConfig,
    target: f64,
    max_evaluations: u64,
    out: SearchOutcome,
    /// Signatures evaluated in the current family.
    seen: HashSet<Vec<u64>>,
    rng: StdRng,
}

impl Searcher<'_> {
    fn best_value(&self) -> f64 {
        self.out.best.as_ref().map_or(0.0, |f| f.evaluation.lower)
    }

    /// Whether to stop: target met, evaluations or budget spent.
    fn done(&mut self, budget: &mut Budget) -> bool {
        if self.out.met_target {
            return true;
        }
        if self.out.evaluations >= self.max_evaluations {
            self.out.cut.get_or_insert(Cut::Work);
            return true;
        }
        budget.exhausted()
    }

    /// Evaluates `p` unless its controller was seen: its certified lower
    /// bound, recording it as the best when it is.
    fn evaluate(&mut self, space: &Space, p: &Params, budget: &mut Budget) -> Option<f64> {
        let c = space.controller(p);
        if !self.seen.insert(signature(&c)) {
            return None;
        }
        // Screening precision: the interval iteration is capped at
        // `SCREEN_WORK` edge visits (a capped bracket is still sound, only
        // wider); the best is evaluated again in full at the end.
        // Under a deadline, no chain larger than the time left can build
        // (at a conservative 250,000 states a second: a chain cannot be
        // stopped once started).
        let by_time = budget
            .seconds_left()
            .map_or(usize::MAX, |t| (t * 250_000.0).max(1.0) as usize);
        let config = ChainConfig {
            max_states: self
                .chain_config
                .max_states
                .min(budget.left().max(1) as usize)
                .min(by_time),
            max_work: self.chain_config.max_work.min(SCREEN_WORK),
            ..self.chain_config.clone()
        };
        self.out.evaluations += 1;
        match chain::evaluate(self.model, self.dra, &c, &config) {
            Err(e) => {
                budget.spend(config.max_states as u64);
                if self.out.error.is_none() {
                    self.out.error = Some(e);
                }
                None
            }
            Ok((e, ch)) => {
                budget.spend(evaluation_work(&e, config.max_work));
                let v = e.lower;
                if self.out.best.is_none() || v > self.best_value() + 1e-12 {
                    self.out.best = Some(Found {
                        controller: c,
                        evaluation: e,
                        chain: ch,
                        family: space.family,
                        how: How::Exhaustive,
                    });
                    if v >= self.target - 1e-9 {
                        self.out.met_target = true;
                    }
                }
                Some(v)
            }
        }
    }

    /// Notes that the best came from this family and method.
    fn credit(&mut self, space: &Space, how: How, before: Option<f64>) {
        if let Some(f) = &mut self.out.best {
            if before.is_none_or(|b| f.evaluation.lower > b) && f.family == space.family {
                f.how = how;
            }
        }
    }

    /// Enumerates every assignment; true when it finished.
    fn exhaustive(
        &mut self,
        space: &Space,
        budget: &mut Budget,
        family_best: &mut Option<(Params, f64)>,
    ) -> bool {
        let before = self.out.best.as_ref().map(|f| f.evaluation.lower);
        let k = space.family.memory as u16;
        let mut gamma = vec![0u16; space.n_gamma()];
        let mut finished = false;
        'outer: loop {
            let live = space.live_delta(&gamma);
            let mut digits = vec![0u16; live.len()];
            loop {
                if self.done(budget) {
                    break 'outer;
                }
                let mut p = Params {
                    gamma: gamma.clone(),
                    delta: vec![0; space.family.memory * space.n_a * space.n_z],
                };
                for (&h, &d) in live.iter().zip(&digits) {
                    p.delta[h] = d;
                }
                if let Some(v) = self.evaluate(space, &p, budget) {
                    if family_best.as_ref().is_none_or(|(_, b)| v > *b + 1e-12) {
                        *family_best = Some((p, v));
                    }
                }
                if !increment(&mut digits, k) {
                    break;
                }
            }
            if !increment(&mut gamma, space.options.len() as u16) {
                finished = true;
                break;
            }
        }
        self.credit(space, How::Exhaustive, before);
        finished
    }

    /// Local improvement from `starts`; true when every restart ended at a
    /// local optimum within the budget.
    fn local(
        &mut self,
        space: &Space,
        starts: Vec<Params>,
        budget: &mut Budget,
        family_best: &mut Option<(Params, f64)>,
    ) -> bool {
        const RESTARTS: usize = 4;
        let before = self.out.best.as_ref().map(|f| f.evaluation.lower);
        let mut queue: Vec<Params> = starts;
        let mut restarts = 0;
        let mut complete = true;
        while let Some(start) = queue.pop() {
            if self.done(budget) {
                complete = false;
                break;
            }
            let mut current = start;
            let mut value = match self.evaluate(space, &current, budget) {
                Some(v) => v,
                None => {
                    // Seen already (or failed): climb from it anyway, at the
                    // family's best value known for it.
                    family_best
                        .as_ref()
                        .filter(|(p, _)| *p == current)
                        .map_or(-1.0, |(_, v)| *v)
                }
            };
            loop {
                let mut holes: Vec<(bool, usize)> =
                    (0..space.n_gamma()).map(|g| (true, g)).collect();
                holes.extend(
                    space
                        .live_delta(&current.gamma)
                        .into_iter()
                        .map(|h| (false, h)),
                );
                // A random order, so restarts explore differently.
                for i in (1..holes.len()).rev() {
                    let j = self.rng.random_range(0..=i);
                    holes.swap(i, j);
                }
                let mut improved = false;
                'holes: for &(is_gamma, h) in &holes {
                    let radix = if is_gamma {
                        space.options.len() as u16
                    } else {
                        space.family.memory as u16
                    };
                    let now = if is_gamma {
                        current.gamma[h]
                    } else {
                        current.delta[h]
                    };
                    for x in 0..radix {
                        if x == now {
                            continue;
                        }
                        if self.done(budget) {
                            complete = false;
                            break 'holes;
                        }
                        let mut cand = current.clone();
                        if is_gamma {
                            cand.gamma[h] = x;
                        } else {
                            cand.delta[h] = x;
                        }
                        if let Some(v) = self.evaluate(space, &cand, budget) {
                            if v > value + 1e-12 {
                                current = cand;
                                value = v;
                                improved = true;
                                break 'holes;
                            }
                        }
                    }
                }
                if family_best.as_ref().is_none_or(|(_, b)| value > *b + 1e-12) && value >= 0.0 {
                    *family_best = Some((current.clone(), value));
                }
                if !complete || !improved {
                    break;
                }
            }
            if !complete {
                break;
            }
            if queue.is_empty() && restarts < RESTARTS {
                restarts += 1;
                if let Some((p, _)) = family_best.as_ref() {
                    let mut q = p.clone();
                    for _ in 0..1 + restarts {
                        if self.rng.random_bool(0.5) || space.family.memory == 1 {
                            let g = self.rng.random_range(0..q.gamma.len());
                            q.gamma[g] = self.rng.random_range(0..space.options.len() as u16);
                        } else {
                            let h = self.rng.random_range(0..q.delta.len());
                            q.delta[h] = self.rng.random_range(0..space.family.memory as u16);
                        }
                    }
                    queue.push(q);
                }
            }
        }
        self.credit(space, How::Local, before);
        complete
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn families_count_only_live_memory_updates() {
        // Two actions (three options), one observation, two Moore nodes:
        // per node a deterministic action has one live δ entry, the uniform
        // option two; Σ over the 9 γ assignments of 2^live.
        let s = Space::new(
            Family {
                memory: 2,
                reads_observation: false,
            },
            2,
            1,
        );
        // live per node: 1,1,2 → per γ pair 2^(l0+l1).
        let per = [1u32, 1, 2];
        let expected: u64 = per
            .iter()
            .flat_map(|&x| per.iter().map(move |&y| 2u64.pow(x + y)))
            .sum();
        assert_eq!(s.count(1_000_000), Some(expected));
        assert_eq!(s.count(10), None);
    }

    #[test]
    fn an_embedded_assignment_is_the_same_controller() {
        let small = Space::new(
            Family {
                memory: 1,
                reads_observation: true,
            },
            2,
            2,
        );
        let big = Space::new(
            Family {
                memory: 2,
                reads_observation: true,
            },
            2,
            2,
        );
        let p = Params {
            gamma: vec![0, 1, 2],
            delta: vec![0; 4],
        };
        let q = big.embed(&small, &p).unwrap();
        assert_eq!(
            signature(&small.controller(&p)),
            signature(&big.controller(&q))
        );
        assert!(small.embed(&big, &q).is_none());
    }
}
