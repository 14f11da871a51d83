//! Almost-sure winning belief supports per Rabin pair, and the controllers
//! that use them.
//!
//! The set of product states `(s, q)` the agent may be in — its *support*
//! `B` — is a function of what it has seen: `succ(B, a, z)` is the set of
//! `(s', δ(q, L(s) ∪ L(s, a)))` with `(s, q) ∈ B`, `T(s'|s,a) > 0` and
//! `O(z|s',a) > 0`. So a strategy on supports is observation based. Per Rabin
//! pair `i` ([`winning`], after `ltl-semantics.md` §4 and Chatterjee, Chmelík
//! & Tracol, JCSS 2016):
//!
//! ```text
//! W := reachable supports with no state in L_i
//! repeat
//!   Allow(B) := actions a with succ(B, a, z) ∈ W for every possible z; drop B if empty
//!   G := pairs ((s,q), B), B ∈ W, (s,q) ∈ B, moves under Allow(B) with T·O > 0
//!   W := supports all of whose pairs can reach a pair with q ∈ K_i in G
//! until W is stable
//! ```
//!
//! From `B ∈ W_i` the uniform strategy on `Allow_i(B)` keeps the run in
//! `W_i` (every successor support is in `W_i`), never visits `L_i`, and from
//! every pair reaches `K_i` with positive probability, so every BSCC of the
//! chain it induces meets `K_i` and misses `L_i`: φ holds with probability 1.
//! Randomisation matters: a deterministic memoryless choice can lose half
//! where the uniform one wins surely ("alternate", `tests/data/`).
//!
//! [`Supports::combine`] turns this into a finite-state controller with a
//! plan: follow the plan, track the support, and switch to `σ_i` as soon as
//! the support enters `W_i`. Whatever the plan, the result is an ordinary
//! controller, whose value [`crate::chain`] then proves.
//!
//! **Cost and caps.** Supports can be exponentially many; only the reachable
//! ones are built, breadth first, up to [`SupportConfig::max_supports`]
//! supports and [`SupportConfig::max_entries`] product states in all. A
//! support beyond the cap is treated as *not winning* (sound: it only shrinks
//! `W`), and the combined controller stops tracking there (it follows the
//! plan alone). Each fixpoint round is linear in the pair graph
//! (`Σ_B |B| · |A| · successors · observations`).

mod explore;
pub mod plan;

use explore::{Explorer, Guide};

pub use plan::winning_support_problem;

use std::collections::HashMap;

use web_time::Instant;

use crate::automaton::Dra;
use crate::controller::{Controller, Node};
use crate::letters::{LabelKinds, Letters};
use crate::model::Pomdp;
use crate::product::build::check_model;
use crate::product::ProductError;

/// Caps of the support exploration.
#[derive(Clone, Debug, PartialEq)]
pub struct SupportConfig {
    /// The most supports to build (default 10,000).
    pub max_supports: usize,
    /// The most product states over all supports (default 500,000): each
    /// fixpoint round walks every entry's moves, so this bounds its cost.
    pub max_entries: usize,
    /// The most nodes of a combined controller (default 200,000).
    pub max_nodes: usize,
    /// Stop exploring at this instant (checked every 64 supports; the
    /// supports beyond count as not winning, as beyond a cap).
    pub deadline: Option<Instant>,
}

impl Default for SupportConfig {
    fn default() -> SupportConfig {
        SupportConfig {
            max_supports: 10_000,
            max_entries: 500_000,
            max_nodes: 200_000,
            deadline: None,
        }
    }
}

/// A successor support: explored, beyond the cap, or empty (the
/// observation is impossible).
const OVER: u32 = u32::MAX;
const EMPTY: u32 = u32::MAX - 1;

/// The reachable supports and, per Rabin pair, the almost-sure winning ones.
#[derive(Clone, Debug)]
pub struct Supports {
    /// Product states `(s, q)`, indexed by the ids supports use.
    states: Vec<(u32, u32)>,
    /// `(s, q)` → its id in `states`.
    state_index: HashMap<(u32, u32), u32>,
    /// Supports as sorted product-state ids; support 0 is the initial one.
    members: Vec<Vec<u32>>,
    /// `succ[B][a · |Z| + z]`: the successor support, [`OVER`] or [`EMPTY`].
    succ: Vec<Vec<u32>>,
    /// Per pair, per support: the allowed actions (empty: not winning).
    allow: Vec<Vec<Vec<u32>>>,
    n_actions: usize,
    n_observations: usize,
    /// Whether the exploration hit a cap.
    pub truncated: bool,
    /// Seconds for exploration and fixpoints.
    pub seconds: f64,
}

impl Supports {
    /// Reachable supports built.
    pub fn len(&self) -> usize {
        self.members.len()
    }

    /// Whether no support was built.
    pub fn is_empty(&self) -> bool {
        self.members.is_empty()
    }

    /// Product states over all supports.
    pub fn entries(&self) -> usize {
        self.members.iter().map(Vec::len).sum()
    }

    /// Winning supports of pair `i`.
    pub fn winning_count(&self, i: usize) -> usize {
        self.allow[i].iter().filter(|a| !a.is_empty()).count()
    }

    /// The id of product state `(s, q)`, if some support holds it.
    pub fn states_index(&self, s: u32, q: u32) -> Option<u32> {
        self.state_index.get(&(s, q)).copied()
    }

    /// Whether support `b` is winning for some pair: the first such pair.
    pub fn winning_pair(&self, b: u32) -> Option<usize> {
        if b >= EMPTY {
            return None;
        }
        (0..self.allow.len()).find(|&i| !self.allow[i][b as usize].is_empty())
    }

    /// Whether the initial support is almost-surely winning.
    pub fn initial_wins(&self) -> bool {
        self.winning_pair(0).is_some()
    }

    /// The product states `(model state, automaton state)` of support `b`.
    pub fn support(&self, b: u32) -> Vec<(u32, u32)> {
        self.members[b as usize]
            .iter()
            .map(|&p| self.states[p as usize])
            .collect()
    }

    /// The controller "follow `plan`, track the support, switch to the
    /// uniform strategy on `Allow_i` once the support is in `W_i`". `None`
    /// when it would exceed `max_nodes`.
    pub fn combine(&self, plan: &Controller, max_nodes: usize) -> Option<Controller> {
        let (n_a, n_o) = (self.n_actions, self.n_observations);
        if plan.n_actions != n_a || plan.n_observations != n_o {
            return None;
        }
        // Node keys: (plan node, support) while planning; (pair, support)
        // with the PAIR flag once switched; support OVER = not tracked.
        const SWITCHED: u32 = 1 << 31;
        let mut index: HashMap<(u32, u32), u32> = HashMap::new();
        let mut keys: Vec<(u32, u32)> = Vec::new();
        let key_of = |p: u32, b: u32| -> (u32, u32) {
            match self.winning_pair(b) {
                Some(i) => (SWITCHED | i as u32, b),
                None => (p, b),
            }
        };
        let first = key_of(plan.initial, 0);
        index.insert(first, 0);
        keys.push(first);
        let mut nodes: Vec<Node> = Vec::new();
        let mut next = 0;
        while next < keys.len() {
            let (p, b) = keys[next];
            next += 1;
            let act: Vec<(u32, f64)> = if p & SWITCHED != 0 {
                let allowed = &self.allow[(p & !SWITCHED) as usize][b as usize];
                let w = 1.0 / allowed.len() as f64;
                allowed.iter().map(|&a| (a, w)).collect()
            } else {
                plan.nodes[p as usize].act.clone()
            };
            let mut row = vec![0u32; n_a * n_o];
            for &(a, _) in &act {
                for z in 0..n_o {
                    let b2 = if b >= EMPTY {
                        OVER
                    } else {
                        self.succ[b as usize][a as usize * n_o + z]
                    };
                    let target = if p & SWITCHED != 0 {
                        match self.winning_pair(b2) {
                            // Allowed actions keep the support in W_i.
                            Some(_) => (p, b2),
                            // Impossible observation: any node will do.
                            None => keys[0],
                        }
                    } else {
                        let p2 = plan.successor(p, a, z as u32);
                        if b2 == EMPTY {
                            (p2, OVER)
                        } else {
                            key_of(p2, b2)
                        }
                    };
                    let id = match index.get(&target) {
                        Some(&id) => id,
                        None => {
                            if keys.len() >= max_nodes {
                                return None;
                            }
                            let id = keys.len() as u32;
                            index.insert(target, id);
                            keys.push(target);
                            id
                        }
                    };
                    row[a as usize * n_o + z] = id;
                }
            }
            nodes.push(Node { act, next: row });
        }
        Some(Controller {
            initial: 0,
            nodes,
            n_actions: n_a,
            n_observations: n_o,
        })
    }

    /// The support strategy alone from the initial support: uniform on
    /// `Allow_i` of the first winning pair, one node per winning support.
    /// `None` when the initial support is not winning.
    pub fn strategy(&self) -> Option<Controller> {
        if !self.initial_wins() {
            return None;
        }
        // A plan that is never followed: the initial node switches at once.
        let dummy =
            crate::controller::memoryless(vec![(0, 1.0)], self.n_actions, self.n_observations);
        self.combine(&dummy, usize::MAX)
    }
}

/// Rounds of [`Explorer::repair`] before the breadth-first completion.
const REPAIRS: usize = 8;

/// [`winning`], with the exploration guided by `plan` (`explore.rs`: the
/// supports the plan visits first, then every support's first safe action,
/// then breadth first up to the caps).
pub fn winning_guided(
    model: &Pomdp,
    dra: &Dra,
    plan: Option<&Controller>,
    config: &SupportConfig,
) -> Result<Supports, ProductError> {
    let start = Instant::now();
    let letters = Letters::new(model, &dra.aps, LabelKinds::Both)?;
    check_model(model)?;
    let dead = crate::bound::empty_language(dra);
    let mut e = Explorer::new(model, dra, &letters, config);
    if let Some(plan) = plan {
        e.follow_plan(plan);
    }
    let guide = Guide::new(model, dra, &dead, config.max_entries);
    e.safe_closure(&guide);
    let mut allow = solve_pairs(&e);
    let initial_wins = |allow: &[Vec<Vec<u32>>]| allow.iter().any(|a| !a[0].is_empty());
    for _ in 0..REPAIRS {
        if initial_wins(&allow) || e.truncated || !e.repair(&guide, &allow) {
            break;
        }
        allow = solve_pairs(&e);
    }
    if !initial_wins(&allow) && !e.finished() {
        e.complete();
        allow = solve_pairs(&e);
    }
    let truncated = e.truncated;
    Ok(Supports {
        states: e.states,
        state_index: e.state_index,
        members: e.members,
        succ: e.succ,
        allow,
        n_actions: model.n_actions(),
        n_observations: model.n_observations(),
        truncated,
        seconds: start.elapsed().as_secs_f64(),
    })
}

/// Explores the reachable supports of `model ⊗ dra` and computes the
/// almost-sure winning ones of every Rabin pair.
pub fn winning(model: &Pomdp, dra: &Dra, config: &SupportConfig) -> Result<Supports, ProductError> {
    winning_guided(model, dra, None, config)
}

/// The fixpoint of every pair on the supports explored so far.
fn solve_pairs(e: &Explorer<'_>) -> Vec<Vec<Vec<u32>>> {
    let (model, dra) = (e.model, e.dra);
    dra.pairs
        .iter()
        .map(|pair| {
            let mut fin = vec![false; dra.n_states];
            let mut inf = vec![false; dra.n_states];
            pair.fin.iter().for_each(|&q| fin[q as usize] = true);
            pair.inf.iter().for_each(|&q| inf[q as usize] = true);
            let explored = Explored {
                model,
                dra,
                letters: e.letters,
                states: &e.states,
                state_index: &e.state_index,
                members: &e.members,
                succ: &e.succ,
            };
            fixpoint(&explored, &fin, &inf)
        })
        .collect()
}

/// The explored supports, as the fixpoint reads them.
struct Explored<'a> {
    model: &'a Pomdp,
    dra: &'a Dra,
    letters: &'a Letters,
    /// Product states by id.
    states: &'a [(u32, u32)],
    /// Product state → id.
    state_index: &'a HashMap<(u32, u32), u32>,
    /// Supports as sorted product-state ids.
    members: &'a [Vec<u32>],
    /// Successor supports per action and observation.
    succ: &'a [Vec<u32>],
}

/// The fixpoint of one pair (`fin` = `L_i`, `inf` = `K_i` as flags over
/// automaton states): the allowed actions of every support (empty for
/// supports not in `W`).
///
/// The pair graph is built once (edges labelled by their support's action);
/// each round then only masks it. "An action stays allowed while all its
/// successor supports live" is maintained by a worklist over the supports'
/// predecessors, so a cascade of removals costs linear time in all.
fn fixpoint(g: &Explored<'_>, fin: &[bool], inf: &[bool]) -> Vec<Vec<u32>> {
    let Explored {
        model,
        dra,
        letters,
        states,
        state_index,
        members,
        succ,
    } = *g;
    let n_o = model.n_observations();
    let n_b = members.len();
    let n_a = model.n_actions();
    let mut alive: Vec<bool> = members
        .iter()
        .map(|m| m.iter().all(|&p| !fin[states[p as usize].1 as usize]))
        .collect();
    // Pair ids: offset of each support's members.
    let mut offset = Vec::with_capacity(n_b + 1);
    offset.push(0usize);
    for m in members {
        offset.push(offset.last().unwrap() + m.len());
    }
    let n_pairs = *offset.last().unwrap();
    let mut support_of = vec![0u32; n_pairs];
    for b in 0..n_b {
        support_of[offset[b]..offset[b + 1]].fill(b as u32);
    }
    let position = |b: usize, p: u32| -> usize {
        offset[b]
            + members[b]
                .binary_search(&p)
                .expect("successor in its support")
    };
    // Support-level predecessors: preds[t] holds (b, a) with a successor t.
    let mut preds: Vec<Vec<(u32, u32)>> = vec![Vec::new(); n_b];
    let mut allowed = vec![true; n_b * n_a];
    for b in 0..n_b {
        for a in 0..n_a {
            for &t in &succ[b][a * n_o..(a + 1) * n_o] {
                if t == EMPTY {
                    continue;
                }
                if t == OVER {
                    allowed[b * n_a + a] = false;
                } else {
                    preds[t as usize].push((b as u32, a as u32));
                }
            }
        }
    }
    // Reverse pair edges, labelled by the source's action, built once.
    let mut rev: Vec<Vec<(u32, u32)>> = vec![Vec::new(); n_pairs];
    for b in 0..n_b {
        for (j, &p) in members[b].iter().enumerate() {
            let (s, q) = states[p as usize];
            let me = (offset[b] + j) as u32;
            for a in 0..n_a {
                if !allowed[b * n_a + a] {
                    continue;
                }
                let obs = &model.observation_probs[a];
                for (s2, _) in model.transitions[a].row(s as usize).iter() {
                    let q2 = letters.after(dra, q, s, a as u32, s2);
                    for (z, _) in obs.row(s2 as usize).iter() {
                        let t = succ[b][a * n_o + z as usize] as usize;
                        let p2 = state_index[&(s2, q2)];
                        rev[position(t, p2)].push((me, a as u32));
                    }
                }
            }
        }
    }
    // Supports to propagate: dead ones whose predecessors must lose actions.
    let mut dead: Vec<u32> = (0..n_b as u32).filter(|&b| !alive[b as usize]).collect();
    let kill = |b: usize, alive: &mut Vec<bool>, dead: &mut Vec<u32>| {
        if alive[b] {
            alive[b] = false;
            dead.push(b as u32);
        }
    };
    for b in 0..n_b {
        if (0..n_a).all(|a| !allowed[b * n_a + a]) {
            kill(b, &mut alive, &mut dead);
        }
    }
    loop {
        // Allowed actions: successors stay alive (worklist).
        while let Some(t) = dead.pop() {
            for &(b, a) in &preds[t as usize] {
                let (b, a) = (b as usize, a as usize);
                if allowed[b * n_a + a] {
                    allowed[b * n_a + a] = false;
                    if alive[b] && (0..n_a).all(|x| !allowed[b * n_a + x]) {
                        kill(b, &mut alive, &mut dead);
                    }
                }
            }
        }
        // Pairs that reach K under the allowed actions of live supports.
        let mut good = vec![false; n_pairs];
        let mut queue: Vec<u32> = Vec::new();
        for x in 0..n_pairs {
            let b = support_of[x] as usize;
            let q = states[members[b][x - offset[b]] as usize].1;
            if alive[b] && inf[q as usize] {
                good[x] = true;
                queue.push(x as u32);
            }
        }
        while let Some(y) = queue.pop() {
            for &(x, a) in &rev[y as usize] {
                let b = support_of[x as usize] as usize;
                if !good[x as usize] && alive[b] && allowed[b * n_a + a as usize] {
                    good[x as usize] = true;
                    queue.push(x);
                }
            }
        }
        let before = dead.len();
        for b in 0..n_b {
            if alive[b] && !(offset[b]..offset[b + 1]).all(|x| good[x]) {
                kill(b, &mut alive, &mut dead);
            }
        }
        if dead.len() == before {
            break;
        }
    }
    (0..n_b)
        .map(|b| {
            if alive[b] {
                (0..n_a as u32)
                    .filter(|&a| allowed[b * n_a + a as usize])
                    .collect()
            } else {
                Vec::new()
            }
        })
        .collect()
}
