//! Which belief supports to build, and in what order: guided first, then
//! breadth first up to the caps.
//!
//! Building every reachable support breadth first spends the cap on the
//! supports near `b0` in every direction: drone [7,7] `G !det & GF b` has
//! 92,841 reachable supports, and a winning one appears only after 73,262
//! (`ltl-semantics.md` §4's fixpoint needs the supports a *winning*
//! strategy visits, not all of them). The fixpoint is sound on any partial
//! exploration in which some actions of a support are left unexplored: an
//! unexplored action counts as not allowed, so `Allow(B)` only holds
//! actions whose every successor was built and is winning. So the
//! exploration is ordered by what a winning strategy would play:
//!
//! 1. **the plan** (when given): the supports the plan's controller visits,
//!    each with the action the plan plays there;
//! 2. **the first safe action** of every support built: an action all of
//!    whose successor supports avoid the pair's `Fin` states and the
//!    automaton states with an empty language, the one closest (in the
//!    product MDP's graph, summed over the support) to the pair's `Inf`
//!    states. A support with no safe action has all its actions built
//!    (the support planner of [`super::plan`] may need them: one observation
//!    may still rule the losing states out). A state is to be avoided for
//!    pair `i` when it cannot be in a winning support of `i` at all: its
//!    automaton state is in `L_i` or has an empty language, or it cannot
//!    reach `K_i` without `L_i` in the product;
//! 3. **everything else**, breadth first, as far as the caps allow.
//!
//! Between steps 2 and 3 the fixpoint runs once; step 3 stops early when
//! the initial support is winning. Cost: per support built, its successors
//! under every action are computed (to rank them) but only the chosen
//! ones are interned; the distances are one backward search per pair over
//! the explored product.

use std::collections::{HashMap, VecDeque};

use web_time::Instant;

use super::{SupportConfig, EMPTY, OVER};
use crate::automaton::Dra;
use crate::controller::Controller;
use crate::letters::Letters;
use crate::model::Pomdp;
use crate::product::build::explore;
use crate::product::ProductConfig;

/// The supports built so far.
pub(super) struct Explorer<'a> {
    pub model: &'a Pomdp,
    pub dra: &'a Dra,
    pub letters: &'a Letters,
    pub config: &'a SupportConfig,
    /// Product states `(s, q)` by id.
    pub states: Vec<(u32, u32)>,
    /// `(s, q)` → id.
    pub state_index: HashMap<(u32, u32), u32>,
    /// Supports as sorted product-state ids; 0 is the initial one.
    pub members: Vec<Vec<u32>>,
    support_index: HashMap<Vec<u32>, u32>,
    /// `succ[B][a · |Z| + z]`: the successor support, [`OVER`] (not built:
    /// beyond a cap, or the action not explored) or [`EMPTY`].
    pub succ: Vec<Vec<u32>>,
    /// Whether action `a` of support `B` was explored (`B · |A| + a`).
    explored: Vec<bool>,
    entries: usize,
    /// Whether a cap or the deadline stopped the exploration.
    pub truncated: bool,
    n_a: usize,
    n_o: usize,
    /// Scratch: successor product states per observation.
    buckets: Vec<Vec<u32>>,
    /// The supports [`Explorer::safe_closure`] has ranked so far.
    closed: usize,
}

impl<'a> Explorer<'a> {
    pub fn new(
        model: &'a Pomdp,
        dra: &'a Dra,
        letters: &'a Letters,
        config: &'a SupportConfig,
    ) -> Explorer<'a> {
        let (n_a, n_o) = (model.n_actions(), model.n_observations());
        let mut e = Explorer {
            model,
            dra,
            letters,
            config,
            states: Vec::new(),
            state_index: HashMap::new(),
            members: Vec::new(),
            support_index: HashMap::new(),
            succ: Vec::new(),
            explored: Vec::new(),
            entries: 0,
            truncated: false,
            n_a,
            n_o,
            buckets: vec![Vec::new(); n_o],
            closed: 0,
        };
        let mut b0: Vec<u32> = model
            .initial
            .iter()
            .map(|&(s, _)| e.state(s, letters.start(dra, s)))
            .collect();
        b0.sort_unstable();
        b0.dedup();
        e.intern_support(b0);
        e
    }

    fn state(&mut self, s: u32, q: u32) -> u32 {
        let states = &mut self.states;
        *self.state_index.entry((s, q)).or_insert_with(|| {
            states.push((s, q));
            states.len() as u32 - 1
        })
    }

    /// The id of support `m`, building it when the caps allow.
    fn intern_support(&mut self, m: Vec<u32>) -> u32 {
        if let Some(&id) = self.support_index.get(&m) {
            return id;
        }
        if self.members.len() >= self.config.max_supports
            || self.entries + m.len() > self.config.max_entries
        {
            self.truncated = true;
            return OVER;
        }
        let id = self.members.len() as u32;
        self.entries += m.len();
        self.support_index.insert(m.clone(), id);
        self.members.push(m);
        self.succ.push(vec![OVER; self.n_a * self.n_o]);
        self.explored.extend(std::iter::repeat_n(false, self.n_a));
        id
    }

    /// The successor supports of `b` under `a`, per observation (sorted
    /// product-state ids; empty when the observation cannot occur).
    fn successors(&mut self, b: u32, a: usize) -> Vec<Vec<u32>> {
        let obs = &self.model.observation_probs[a];
        let members = self.members[b as usize].clone();
        for p in members {
            let (s, q) = self.states[p as usize];
            for (s2, _) in self.model.transitions[a].row(s as usize).iter() {
                let q2 = self.letters.after(self.dra, q, s, a as u32, s2);
                let id = self.state(s2, q2);
                for (z, _) in obs.row(s2 as usize).iter() {
                    self.buckets[z as usize].push(id);
                }
            }
        }
        self.buckets
            .iter_mut()
            .map(|bucket| {
                bucket.sort_unstable();
                bucket.dedup();
                std::mem::take(bucket)
            })
            .collect()
    }

    /// Builds the successors of `b` under `a` (once).
    fn expand_with(&mut self, b: u32, a: usize, next: Vec<Vec<u32>>) {
        let k = b as usize * self.n_a + a;
        if self.explored[k] {
            return;
        }
        self.explored[k] = true;
        for (z, m) in next.into_iter().enumerate() {
            let id = if m.is_empty() {
                EMPTY
            } else {
                self.intern_support(m)
            };
            self.succ[b as usize][a * self.n_o + z] = id;
        }
    }

    fn expand(&mut self, b: u32, a: usize) {
        if !self.explored[b as usize * self.n_a + a] {
            let next = self.successors(b, a);
            self.expand_with(b, a, next);
        }
    }

    fn past(&self, deadline: Option<Instant>) -> bool {
        deadline.is_some_and(|d| Instant::now() >= d)
    }

    /// Step 1: the supports the plan visits, with the plan's actions.
    pub fn follow_plan(&mut self, plan: &Controller) {
        if plan.n_actions != self.n_a || plan.n_observations != self.n_o {
            return;
        }
        let mut seen: HashMap<(u32, u32), ()> = HashMap::new();
        let mut queue = VecDeque::from([(plan.initial, 0u32)]);
        seen.insert((plan.initial, 0), ());
        let mut steps = 0usize;
        while let Some((n, b)) = queue.pop_front() {
            steps += 1;
            if steps % 64 == 0 && self.past(self.config.deadline) {
                self.truncated = true;
                return;
            }
            if seen.len() > self.config.max_supports {
                return;
            }
            for &(a, _) in &plan.nodes[n as usize].act {
                self.expand(b, a as usize);
                for z in 0..self.n_o {
                    let t = self.succ[b as usize][a as usize * self.n_o + z];
                    if t >= EMPTY {
                        continue;
                    }
                    let key = (plan.successor(n, a, z as u32), t);
                    if seen.insert(key, ()).is_none() {
                        queue.push_back(key);
                    }
                }
            }
        }
    }

    /// Step 2: from every support built (those built meanwhile included),
    /// the first safe action, or every action where none is safe.
    pub fn safe_closure(&mut self, guide: &Guide) {
        while self.closed < self.members.len() {
            if self.closed % 64 == 63 && self.past(self.config.deadline) {
                self.truncated = true;
                return;
            }
            let b = self.closed as u32;
            self.closed += 1;
            let mut best: Option<(u64, usize, Vec<Vec<u32>>)> = None;
            let mut unsafe_actions = Vec::new();
            for a in 0..self.n_a {
                let succ = self.successors(b, a);
                match guide.score(&self.states, &succ) {
                    Some(score) if best.as_ref().is_none_or(|x| score < x.0) => {
                        best = Some((score, a, succ))
                    }
                    Some(_) => {}
                    None => unsafe_actions.push((a, succ)),
                }
            }
            match best {
                Some((_, a, succ)) => self.expand_with(b, a, succ),
                None => {
                    for (a, succ) in unsafe_actions {
                        self.expand_with(b, a, succ);
                    }
                }
            }
        }
    }

    /// Repairs the supports that are not winning for any pair (`allow`,
    /// from the fixpoint) but hold no bad state: each gets its best safe
    /// action not yet explored; then the closure goes on from the supports
    /// this built. Returns whether anything was explored.
    pub fn repair(&mut self, guide: &Guide, allow: &[Vec<Vec<u32>>]) -> bool {
        let mut any = false;
        let n_b = self.members.len();
        for b in 0..n_b {
            if b % 64 == 63 && self.past(self.config.deadline) {
                self.truncated = true;
                return any;
            }
            if allow.iter().any(|a| b < a.len() && !a[b].is_empty())
                || !guide.alive(&self.states, &self.members[b])
            {
                continue;
            }
            let mut best: Option<(u64, usize, Vec<Vec<u32>>)> = None;
            for a in 0..self.n_a {
                if self.explored[b * self.n_a + a] {
                    continue;
                }
                let succ = self.successors(b as u32, a);
                if let Some(score) = guide.score(&self.states, &succ) {
                    if best.as_ref().is_none_or(|x| score < x.0) {
                        best = Some((score, a, succ));
                    }
                }
            }
            if let Some((_, a, succ)) = best {
                self.expand_with(b as u32, a, succ);
                any = true;
            }
        }
        self.safe_closure(guide);
        any
    }

    /// Step 3: every remaining action of every support, breadth first,
    /// until the caps or the deadline.
    pub fn complete(&mut self) {
        let mut next = 0usize;
        while next < self.members.len() {
            if next % 64 == 63 && self.past(self.config.deadline) {
                self.truncated = true;
                return;
            }
            let b = next as u32;
            next += 1;
            for a in 0..self.n_a {
                self.expand(b, a);
            }
        }
    }

    /// Whether every action of every support was explored.
    pub fn finished(&self) -> bool {
        self.explored.iter().all(|&e| e)
    }
}

/// What ranks actions: per pair, the product states to avoid and the
/// distance of every product state to the pair's `Inf` states.
pub(super) struct Guide {
    /// Per pair: `(s, q)` → steps to a `K_i` state avoiding `L_i`, over the
    /// product's graph (`u32::MAX`: never; absent: not in the product).
    distance: Vec<HashMap<(u32, u32), u32>>,
    /// Per pair, per automaton state: in `L_i` or with an empty language.
    bad: Vec<Vec<bool>>,
}

impl Guide {
    /// Distances over the product reachable from `b0` (at most `max_states`
    /// states: beyond, no guidance, only breadth-first order).
    pub fn new(model: &Pomdp, dra: &Dra, dead: &[bool], max_states: usize) -> Guide {
        let config = ProductConfig {
            max_states,
            ..ProductConfig::default()
        };
        // Over the limit (or any other failure) there is no guidance, only
        // the breadth-first order.
        let product = explore(model, dra, &config).ok();
        let mut distance = Vec::new();
        let mut bad = Vec::new();
        for pair in &dra.pairs {
            let mut fin = dead.to_vec();
            pair.fin.iter().for_each(|&q| fin[q as usize] = true);
            let mut dist = HashMap::new();
            if let Some(p) = &product {
                let n = p.mdp.n_states();
                let mut d = vec![u32::MAX; n];
                let mut queue = VecDeque::new();
                for (x, dx) in d.iter_mut().enumerate() {
                    let q = p.aut_state[x];
                    if pair.inf.contains(&q) && !fin[q as usize] {
                        *dx = 0;
                        queue.push_back(x as u32);
                    }
                }
                while let Some(y) = queue.pop_front() {
                    for &c in p.mdp.predecessors(y as usize) {
                        let x = p.mdp.state_of(c as usize) as usize;
                        if d[x] == u32::MAX && !fin[p.aut_state[x] as usize] {
                            d[x] = d[y as usize] + 1;
                            queue.push_back(x as u32);
                        }
                    }
                }
                for (x, &dx) in d.iter().enumerate() {
                    dist.insert((p.model_state[x], p.aut_state[x]), dx);
                }
            }
            distance.push(dist);
            bad.push(fin);
        }
        Guide { distance, bad }
    }

    /// Whether `(s, q)` cannot be in a winning support of pair `i`: its
    /// automaton state is in `L_i` or has an empty language, or it cannot
    /// reach `K_i` avoiding `L_i` in the product.
    fn is_bad(&self, i: usize, (s, q): (u32, u32)) -> bool {
        self.bad[i][q as usize] || self.distance[i].get(&(s, q)) == Some(&u32::MAX)
    }

    /// Whether some pair has no bad state in `members`.
    fn alive(&self, states: &[(u32, u32)], members: &[u32]) -> bool {
        (0..self.bad.len()).any(|i| members.iter().all(|&p| !self.is_bad(i, states[p as usize])))
    }

    /// The score of playing `a` at a support whose successors are `succ`
    /// (lower is better): `None` when the action is not safe for any pair.
    fn score(&self, states: &[(u32, u32)], succ: &[Vec<u32>]) -> Option<u64> {
        let mut best: Option<u64> = None;
        for i in 0..self.bad.len() {
            let mut total = 0u64;
            let mut safe = true;
            'z: for m in succ {
                for &p in m {
                    let sq = states[p as usize];
                    if self.is_bad(i, sq) {
                        safe = false;
                        break 'z;
                    }
                    // Absent: the product was too large to guide.
                    total += self.distance[i].get(&sq).copied().unwrap_or(0) as u64;
                }
            }
            if safe && best.is_none_or(|b| total < b) {
                best = Some(total);
            }
        }
        best
    }
}
