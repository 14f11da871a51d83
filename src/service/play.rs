//! Play the agent: a student picks the actions, the page samples the outcomes, and at every
//! step each action shows certified bounds on `Pr^max(φ)` from the history seen so far.
//!
//! **Where it fits.** After a check (its certificate included), [`PlayContext::new`] gathers
//! what the bounds need: the model, the automaton (stepped through [`crate::letters`], as the
//! product and the chains do), the map from `(model state, automaton state)` to the
//! reachability problem's states, and — when the proxy is not exact — the certified
//! controller's chain with the certified value of every chain state
//! ([`crate::chain::state_values`], and [`crate::chain::exact_state_values`] for small chains).
//! [`PlayContext::play`] replays an episode from its seed and the actions played (so a link with
//! the seed and the actions replays it) and answers the last step's options.
//!
//! **The belief** is over `(s, q)` — model state and automaton state — and is the agent's own:
//! the conditional distribution given the actions and observations. It is kept as intervals
//! (every operation rounded outward, [`crate::solver::rounding`]'s `down`/`up`, the model's stored numbers
//! taken as its probabilities, as the chains take them), and as exact fractions (the model's
//! decimals read as the fractions they denote, [`crate::chain::exact`]) while they fit in
//! `i128`. When the proxy is exact, an entry also remembers whether its history has passed a
//! success state (φ then holds whatever follows).
//!
//! **The bounds of action `a` at belief `b`** (`β_z` = the joint of `a`'s successor and
//! observation `z`, unnormalised, so `Σ_z` is over what the agent may see next):
//! - upper: `Σ_z P(z|b,a)·U(b'_az)` with `U` the check's certified upper bound
//!   ([`Check::upper_at`]), which bounds `Pr^max(φ)` from any belief over product states since
//!   every run satisfying φ reaches the proxy's success states. `U` is read at the float
//!   posterior `y` and widened by `‖x − y‖₁` for the true posterior `x` (the value is
//!   1-Lipschitz in the belief's L1 norm: it is a supremum of `Σ_s x(s)·v(s)` with
//!   `v ∈ [0, 1]`); mass whose history passed success (proxy exact) or that the problem does not
//!   hold counts 1, mass in an automaton state that accepts nothing counts 0;
//! - lower, proxy exact: `Σ_z L(β_z)` with `L` the α-vectors' certified lower bound
//!   ([`Check::lower_at`]): "play `a`, then the solver's best plan for what you see" — a plan
//!   reaching success, which implies φ; mass that already passed success counts 1;
//! - lower, proxy not exact: `Σ_z max_n Σ_(s,q) β_z(s,q)·v_lo(s,q,n)`, `v_lo` the certified
//!   lower value of the chain state `(s,q,n)` of the certificate's controller (0 for a triple
//!   its chain never reached): "play `a`, observe `z`, then run the certified controller from
//!   its best node for the belief `b'_az`" is itself a finite-state controller, so this is its
//!   exact value, bounded from below. With exact fractions the same sum is computed exactly
//!   (guess, `G p`: both first actions are worth exactly 1/2).
//!
//! **Sampling and judging** follow `pomcheck simulate` ([`crate::policy::ControllerRunner`]):
//! one generator seeded with the seed draws the initial state, then per step a number for the
//! action (used when the controller moves, drawn and unused when the student does, so both
//! keep the stream aligned), the successor and the observation, from the model's rows. The
//! episode ends where the run is decided: a state from which φ cannot hold any more (an
//! automaton state that accepts nothing, or a `Prob0` state of the product: a sink); with an
//! exact proxy, a success state (φ holds whatever follows); otherwise a bottom SCC of the
//! certified controller's chain at the controller's current node — accepting or rejecting,
//! decided for the controller playing on, as `simulate` judges its runs. The controller's node
//! follows the controller's own moves while the actions played are ones it plays, and
//! otherwise jumps to the best node for the belief (the node the lower bound assumed). A run
//! that the controller plays from the start is therefore exactly the first episode of
//! `pomcheck simulate --seed S --episodes 1`. Episodes still open after `max_steps` steps are
//! cut off (not satisfied, as `simulate` counts them).
//!
//! Cost: building the context builds and solves the controller's chain once (what the
//! certificate did); a reply replays `t` belief updates and evaluates every action's
//! successors once (`O(|A| · |supp b| · successors · observations)`, plus one look-up per
//! chain state of each successor pair).
//!
//! *Alternative rejected*: bounds from the α-vectors alone whatever the formula. Where the
//! proxy is not exact they bound only the proxy: on guess they would promise 1 where the truth
//! is 1/2.

use std::collections::HashMap;
use std::sync::Arc;

use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};
use serde::Serialize;

use super::outward::{ceil_text, floor_text};
use crate::automaton::Dra;
use crate::chain::exact::rationalize;
use crate::chain::{self, Chain, ChainConfig, Fraction};
use crate::controller::Controller;
use crate::letters::{LabelKinds, Letters};
use crate::model::Pomdp;
use crate::pipeline::{Check, Prepared};
use crate::policy::sample;
use crate::solver::rounding;
use crate::util::scc::components;

/// Decimals of the printed bounds.
pub const DIGITS: usize = 6;

/// One step of a played episode (the rollout view's fields, so it draws the same way).
#[derive(Clone, Debug, Serialize)]
pub struct PlayStep {
    /// The true model state.
    pub model_state: u32,
    /// The automaton state.
    pub automaton_state: u32,
    /// The observation received on arriving here (`None` at the first step).
    pub observation: Option<u32>,
    /// The action played from here (`None` at the last step).
    pub action: Option<u32>,
    /// Who chose it: `you` or `controller`.
    pub by: Option<&'static str>,
    /// The agent's belief over model states (the marginal of its belief over model and
    /// automaton states), sparse.
    pub belief: Vec<(u32, f64)>,
    /// The agent's belief over automaton states (what it knows of the automaton's run: the
    /// automaton reads labels of states it may not see).
    pub automaton_belief: Vec<(u32, f64)>,
    /// The certified controller's node here (proxy not exact).
    pub node: Option<u32>,
}

/// One action's certified bounds at the current belief.
#[derive(Clone, Debug, Serialize)]
pub struct ActionBounds {
    /// The action's index.
    pub action: u32,
    /// Its name.
    pub name: String,
    /// A certified lower bound on `Pr^max(φ)` given the history, when this action is played now.
    pub lower: f64,
    /// A certified upper bound on it.
    pub upper: f64,
    /// The lower bound as an exact fraction, when the belief and the controller's values are
    /// exact (`1/2`).
    pub lower_exact: Option<String>,
    /// `lower` rounded down to [`DIGITS`] decimals.
    pub lower_text: String,
    /// `upper` rounded up to [`DIGITS`] decimals.
    pub upper_text: String,
}

/// How a played episode ended.
#[derive(Clone, Debug, Serialize)]
pub struct PlayEnding {
    /// Whether the run satisfies φ (a cut-off run counts as not).
    pub satisfied: bool,
    /// `success`, `sink`, `accepting_bscc`, `rejecting_bscc`, `cut` or `lost`.
    pub kind: &'static str,
    /// Why, in a sentence.
    pub reason: String,
}

/// A played episode and the choice at its last step.
#[derive(Clone, Debug, Serialize)]
pub struct PlayReply {
    /// The seed.
    pub seed: u64,
    /// The steps, from the initial one.
    pub steps: Vec<PlayStep>,
    /// The actions played, by name, in order (with the seed: the episode).
    pub actions: Vec<String>,
    /// The options at the last step (empty once the episode has ended).
    pub options: Vec<ActionBounds>,
    /// What the controller would do at the last step: `(action name, probability)`.
    pub controller_choice: Vec<(String, f64)>,
    /// The best of the options: `[max lower, max upper]`, rounded outward.
    pub value_text: (String, String),
    /// The best lower bound as an exact fraction, when known.
    pub value_exact: Option<String>,
    /// How the episode ended, once it has.
    pub ending: Option<PlayEnding>,
    /// What the lower bounds are the values of.
    pub lower_means: String,
    /// What the upper bounds bound.
    pub upper_means: String,
    /// `plan` (proxy exact), `controller` or `none` (no controller certified).
    pub mode: &'static str,
    /// Whether the belief is still held as exact fractions.
    pub exact_belief: bool,
    /// The step limit.
    pub max_steps: usize,
}

/// The certified controller and its chain's values (proxy not exact).
struct ControllerValues {
    name: String,
    controller: Controller,
    chain: Chain,
    lower: Vec<f64>,
    exact: Option<Vec<Fraction>>,
    /// `(s, q)` → its chain states `(node, chain state)`.
    by_pair: HashMap<(u32, u32), Vec<(u32, u32)>>,
}

enum Mode {
    /// The proxy is exact: the α-vectors bound φ from below, success decides.
    Plan,
    /// The certified controller bounds φ from below.
    Controller(Box<ControllerValues>),
    /// Nothing certified: lower bounds are 0.
    Unbounded,
}

/// What playing needs, built once per finished check (see the module doc).
pub struct PlayContext {
    prepared: Arc<Prepared>,
    dra: Dra,
    letters: Letters,
    /// Product pair → reachability problem state (on the shortcut, `(s, 0)`).
    index: HashMap<(u32, u32), u32>,
    shortcut: bool,
    /// Automaton states from which no continuation is accepted.
    dead: Vec<bool>,
    mode: Mode,
}

/// One belief entry: a pair `(s, q)`, whether its history passed success (proxy exact), and its
/// probability as an interval and, while it fits, a fraction.
#[derive(Clone, Debug)]
struct Entry {
    s: u32,
    q: u32,
    won: bool,
    lo: f64,
    hi: f64,
    exact: Option<Fraction>,
}

/// `x` (the result of one operation on non-negative numbers) lowered past its rounding error.
fn down(x: f64) -> f64 {
    rounding::down(x).max(0.0)
}
/// `x` raised past its rounding error.
fn up(x: f64) -> f64 {
    rounding::up(x)
}
fn sum_down(xs: impl Iterator<Item = f64>) -> f64 {
    xs.fold(0.0, |acc, x| down(acc + x))
}
fn sum_up(xs: impl Iterator<Item = f64>) -> f64 {
    xs.fold(0.0, |acc, x| up(acc + x))
}

/// `a ≥ b`, `None` on overflow.
fn at_least(a: Fraction, b: Fraction) -> Option<bool> {
    Some(a.num.checked_mul(b.den)? >= b.num.checked_mul(a.den)?)
}

/// The automaton states from which no infinite word is accepted: per Rabin pair, the good
/// states lie in a cycle that avoids the pair's `fin` and meets its `inf`; a state is alive when
/// it reaches a good state.
fn dead_states(dra: &Dra) -> Vec<bool> {
    let n = dra.n_states;
    let letters = dra.n_letters();
    let succ: Vec<Vec<u32>> = (0..n)
        .map(|q| {
            let mut v: Vec<u32> = dra.delta[q * letters..(q + 1) * letters].to_vec();
            v.sort_unstable();
            v.dedup();
            v
        })
        .collect();
    let mut good = vec![false; n];
    for pair in &dra.pairs {
        let mut fin = vec![false; n];
        for &q in &pair.fin {
            fin[q as usize] = true;
        }
        let restricted: Vec<Vec<u32>> = (0..n)
            .map(|q| {
                if fin[q] {
                    Vec::new()
                } else {
                    succ[q]
                        .iter()
                        .copied()
                        .filter(|&t| !fin[t as usize])
                        .collect()
                }
            })
            .collect();
        let comp = components(&restricted);
        let mut size = HashMap::new();
        for &c in &comp {
            *size.entry(c).or_insert(0usize) += 1;
        }
        let cyclic = |q: usize| size[&comp[q]] > 1 || restricted[q].contains(&(q as u32));
        let mut good_comp = std::collections::HashSet::new();
        for &q in &pair.inf {
            let q = q as usize;
            if !fin[q] && cyclic(q) {
                good_comp.insert(comp[q]);
            }
        }
        for q in 0..n {
            if !fin[q] && good_comp.contains(&comp[q]) {
                good[q] = true;
            }
        }
    }
    // Alive: reaches a good state (backwards search).
    let mut pred: Vec<Vec<u32>> = vec![Vec::new(); n];
    for (q, row) in succ.iter().enumerate() {
        for &t in row {
            pred[t as usize].push(q as u32);
        }
    }
    let mut alive = good.clone();
    let mut stack: Vec<u32> = (0..n as u32).filter(|&q| alive[q as usize]).collect();
    while let Some(t) = stack.pop() {
        for &q in &pred[t as usize] {
            if !alive[q as usize] {
                alive[q as usize] = true;
                stack.push(q);
            }
        }
    }
    alive.iter().map(|&a| !a).collect()
}

impl PlayContext {
    /// The context of a finished check: `dra` is the formula's automaton (the product's, or on
    /// the shortcut the one translated for the drawing), `controller` the certificate's
    /// controller and its name (used when the proxy is not exact), `config` the chains' limits.
    pub fn new(
        check: &Check,
        dra: &Dra,
        controller: Option<(&str, &Controller)>,
        config: &ChainConfig,
    ) -> Result<PlayContext, String> {
        if check.pomdp().discount < 1.0 {
            return Err(
                "play bounds Pr^max(φ), a check at discount 1 (this one is discounted)".into(),
            );
        }
        let prepared = check.prepared().clone();
        let model = &prepared.model;
        let letters = Letters::new(model, &dra.aps, LabelKinds::Both).map_err(|e| e.to_string())?;
        let problem = &prepared.problem;
        let index = problem
            .origin
            .iter()
            .enumerate()
            .filter_map(|(i, o)| o.map(|pair| (pair, i as u32)))
            .collect();
        let mode = if problem.proxy_exact {
            Mode::Plan
        } else if let Some((name, c)) = controller {
            let chain = chain::build(model, dra, c, config).map_err(|e| e.to_string())?;
            let values = chain::state_values(&chain, config);
            let exact = chain::exact_state_values(&chain);
            let mut by_pair: HashMap<(u32, u32), Vec<(u32, u32)>> = HashMap::new();
            for (i, &(s, q, n)) in chain.triple.iter().enumerate() {
                by_pair.entry((s, q)).or_default().push((n, i as u32));
            }
            Mode::Controller(Box::new(ControllerValues {
                name: name.to_string(),
                controller: c.clone(),
                chain,
                lower: values.lower,
                exact,
                by_pair,
            }))
        } else {
            Mode::Unbounded
        };
        Ok(PlayContext {
            shortcut: problem.stats.shortcut,
            dead: dead_states(dra),
            prepared,
            dra: dra.clone(),
            letters,
            index,
            mode,
        })
    }

    fn model(&self) -> &Pomdp {
        &self.prepared.model
    }

    /// The reachability problem's state of a live pair, if it has one.
    fn problem_state(&self, s: u32, q: u32) -> Option<u32> {
        let key = if self.shortcut { (s, 0) } else { (s, q) };
        self.index.get(&key).copied()
    }

    /// Whether a live pair is a success state of the problem.
    fn is_success(&self, s: u32, q: u32) -> bool {
        self.problem_state(s, q)
            .is_some_and(|i| self.prepared.problem.success[i as usize])
    }

    /// The initial belief.
    fn initial(&self) -> Vec<Entry> {
        self.model()
            .initial
            .iter()
            .map(|&(s, p)| {
                let q = self.letters.start(&self.dra, s);
                Entry {
                    s,
                    q,
                    won: matches!(self.mode, Mode::Plan) && self.is_success(s, q),
                    lo: p,
                    hi: p,
                    exact: rationalize(p),
                }
            })
            .collect()
    }

    /// The joint of `a`'s successors and observations from `b`, unnormalised, grouped by
    /// observation (in observation order).
    fn joint(&self, b: &[Entry], a: u32) -> Vec<(u32, Vec<Entry>)> {
        let model = self.model();
        let plan = matches!(self.mode, Mode::Plan);
        let mut at: HashMap<(u32, u32, u32, bool), usize> = HashMap::new();
        let mut out: Vec<(u32, Entry)> = Vec::new();
        for e in b {
            for (s2, t) in model.transitions[a as usize].row(e.s as usize).iter() {
                let q2 = self.letters.after(&self.dra, e.q, e.s, a, s2);
                let won = e.won || (plan && self.is_success(s2, q2));
                let rt = rationalize(t);
                for (z, o) in model.observation_probs[a as usize].row(s2 as usize).iter() {
                    let lo = down(down(e.lo * t) * o);
                    let hi = up(up(e.hi * t) * o);
                    let exact = (|| e.exact?.checked_mul(rt?)?.checked_mul(rationalize(o)?))();
                    match at.get(&(z, s2, q2, won)) {
                        Some(&i) => {
                            let x = &mut out[i].1;
                            x.lo = down(x.lo + lo);
                            x.hi = up(x.hi + hi);
                            x.exact = (|| x.exact?.checked_add(exact?))();
                        }
                        None => {
                            at.insert((z, s2, q2, won), out.len());
                            out.push((
                                z,
                                Entry {
                                    s: s2,
                                    q: q2,
                                    won,
                                    lo,
                                    hi,
                                    exact,
                                },
                            ));
                        }
                    }
                }
            }
        }
        out.sort_by_key(|(z, e)| (*z, e.s, e.q, e.won));
        let mut groups: Vec<(u32, Vec<Entry>)> = Vec::new();
        for (z, e) in out {
            match groups.last_mut() {
                Some((y, g)) if *y == z => g.push(e),
                _ => groups.push((z, vec![e])),
            }
        }
        groups
    }

    /// The posterior of an unnormalised group (`None` when it has no mass).
    fn normalise(group: Vec<Entry>) -> Option<Vec<Entry>> {
        let m_lo = sum_down(group.iter().map(|e| e.lo));
        let m_hi = sum_up(group.iter().map(|e| e.hi));
        if m_hi <= 0.0 {
            return None;
        }
        let m_exact = group
            .iter()
            .try_fold(Fraction::ZERO, |acc, e| acc.checked_add(e.exact?));
        Some(
            group
                .into_iter()
                .map(|e| Entry {
                    lo: down(e.lo / m_hi),
                    hi: if m_lo > 0.0 {
                        up(e.hi / m_lo).min(1.0)
                    } else {
                        1.0
                    },
                    exact: (|| e.exact?.checked_div(m_exact?))(),
                    ..e
                })
                .filter(|e| e.hi > 0.0)
                .collect(),
        )
    }

    /// A certified upper bound on `Σ_z`-term `P(z)·Pr^max(φ | b'_z)` of one unnormalised group.
    fn upper_group(&self, check: &Check, group: &[Entry]) -> f64 {
        let mut total = 0.0;
        let mut live: Vec<(u32, f64, f64)> = Vec::new();
        for e in group {
            if self.dead[e.q as usize] {
                continue;
            }
            if e.won {
                total = up(total + e.hi);
                continue;
            }
            match self.problem_state(e.s, e.q) {
                Some(i) => live.push((i, e.lo, e.hi)),
                None => total = up(total + e.hi),
            }
        }
        if live.is_empty() {
            return total;
        }
        live.sort_by_key(|x| x.0);
        let mut merged: Vec<(u32, f64, f64)> = Vec::with_capacity(live.len());
        for (i, lo, hi) in live {
            match merged.last_mut() {
                Some(m) if m.0 == i => {
                    m.1 = down(m.1 + lo);
                    m.2 = up(m.2 + hi);
                }
                _ => merged.push((i, lo, hi)),
            }
        }
        let m_lo = sum_down(merged.iter().map(|x| x.1));
        let m_hi = sum_up(merged.iter().map(|x| x.2));
        let mid: f64 = merged.iter().map(|x| (x.1 + x.2) / 2.0).sum();
        let y: Vec<(u32, f64)> = merged
            .iter()
            .map(|x| (x.0, (x.1 + x.2) / 2.0 / mid))
            .collect();
        let u = check.upper_at(&y);
        // The true posterior x lies in [lo/m_hi, hi/m_lo] entrywise: ‖x − y‖₁ ≤ d.
        let d = if m_lo > 0.0 {
            sum_up(merged.iter().zip(&y).map(|(x, &(_, yi))| {
                let above = up(up(x.2 / m_lo) - yi);
                let below = up(yi - x.1 / m_hi);
                above.max(below).max(0.0)
            }))
        } else {
            1.0
        };
        let v = if u.is_finite() {
            up(u + d).min(1.0)
        } else {
            1.0
        };
        up(total + up(m_hi * v))
    }

    /// A certified lower bound on one group's term, and its exact value when known.
    fn lower_group(&self, check: &Check, group: &[Entry]) -> (f64, Option<Fraction>) {
        match &self.mode {
            Mode::Unbounded => (0.0, Some(Fraction::ZERO)),
            Mode::Plan => {
                let won = sum_down(group.iter().filter(|e| e.won).map(|e| e.lo));
                let mut live: Vec<(u32, f64)> = group
                    .iter()
                    .filter(|e| !e.won && !self.dead[e.q as usize])
                    .filter_map(|e| self.problem_state(e.s, e.q).map(|i| (i, e.lo)))
                    .collect();
                live.sort_by_key(|x| x.0);
                let mut merged: Vec<(u32, f64)> = Vec::with_capacity(live.len());
                for (i, lo) in live {
                    match merged.last_mut() {
                        Some(m) if m.0 == i => m.1 = down(m.1 + lo),
                        _ => merged.push((i, lo)),
                    }
                }
                merged.retain(|x| x.1 > 0.0);
                let plan = if merged.is_empty() {
                    0.0
                } else {
                    check.lower_at(&merged).max(0.0)
                };
                (down(won + plan), None)
            }
            Mode::Controller(cv) => {
                let (best, exact, _) = best_node(cv, group);
                (best, exact)
            }
        }
    }

    /// Every action's bounds at belief `b`.
    fn options(&self, check: &Check, b: &[Entry]) -> Vec<ActionBounds> {
        let model = self.model();
        (0..model.n_actions() as u32)
            .map(|a| {
                let groups = self.joint(b, a);
                let mut lower = 0.0;
                let mut upper = 0.0;
                let mut exact = Some(Fraction::ZERO);
                for (_, g) in &groups {
                    let (lo, ex) = self.lower_group(check, g);
                    lower = down(lower + lo);
                    upper = up(upper + self.upper_group(check, g));
                    exact = (|| exact?.checked_add(ex?))();
                }
                let upper = upper.min(1.0);
                let lower = lower.min(upper);
                // The exact value is shown when it agrees with the certified interval (as the
                // grading verdict trusts it).
                let exact = exact.filter(|f| {
                    let x = f.to_f64();
                    x >= lower - 1e-9 && x <= upper + 1e-9
                });
                ActionBounds {
                    action: a,
                    name: model.actions[a as usize].clone(),
                    lower,
                    upper,
                    lower_exact: exact.map(|f| f.to_string()),
                    lower_text: floor_text(lower, DIGITS),
                    upper_text: ceil_text(upper, DIGITS),
                }
            })
            .collect()
    }

    /// The live part of `b` over problem states, normalised (for the plan's choices).
    fn live_belief(&self, b: &[Entry]) -> Vec<(u32, f64)> {
        let mut v: Vec<(u32, f64)> = b
            .iter()
            .filter(|e| !e.won)
            .filter_map(|e| {
                self.problem_state(e.s, e.q)
                    .map(|i| (i, e.exact.map_or((e.lo + e.hi) / 2.0, Fraction::to_f64)))
            })
            .collect();
        v.sort_by_key(|x| x.0);
        let mut merged: Vec<(u32, f64)> = Vec::with_capacity(v.len());
        for (i, p) in v {
            match merged.last_mut() {
                Some(m) if m.0 == i => m.1 += p,
                _ => merged.push((i, p)),
            }
        }
        let total: f64 = merged.iter().map(|x| x.1).sum();
        if total > 0.0 {
            for x in &mut merged {
                x.1 /= total;
            }
        }
        merged
    }

    /// Whether the run at `(s, q)` (controller node `node`) is decided, and how.
    fn judge(&self, s: u32, q: u32, node: Option<u32>) -> Option<PlayEnding> {
        let problem = &self.prepared.problem;
        if self.dead[q as usize] {
            return Some(PlayEnding {
                satisfied: false,
                kind: "sink",
                reason: format!(
                    "φ can no longer hold: the automaton is in state q{q}, which accepts no continuation of the run"
                ),
            });
        }
        if let Some(i) = self.problem_state(s, q) {
            if problem.state_upper[i as usize] == 0.0 {
                return Some(PlayEnding {
                    satisfied: false,
                    kind: "sink",
                    reason: "φ can no longer hold: from this state no strategy reaches an accepting end component, not even one that sees the state".into(),
                });
            }
            if matches!(self.mode, Mode::Plan) && problem.success[i as usize] {
                return Some(PlayEnding {
                    satisfied: true,
                    kind: "success",
                    reason: "φ holds: the run reached a success state, which lies in a set of states that every action keeps the run inside and that satisfies the automaton's acceptance condition, so φ holds whatever is played from here".into(),
                });
            }
        }
        if let (Mode::Controller(cv), Some(n)) = (&self.mode, node) {
            if let Some(c) = cv.chain.state(s, q, n) {
                if cv.chain.bottom[c as usize] {
                    let accepting = cv.chain.accepting[c as usize];
                    return Some(PlayEnding {
                        satisfied: accepting,
                        kind: if accepting { "accepting_bscc" } else { "rejecting_bscc" },
                        reason: format!(
                            "decided for the controller “{}” playing on: the run (state, automaton state, node {n}) is in a bottom SCC of its Markov chain, which it never leaves and visits all of infinitely often; that SCC is {}, so φ {} with probability 1 (this is how pomcheck simulate judges its runs)",
                            cv.name,
                            if accepting { "accepting" } else { "rejecting" },
                            if accepting { "holds" } else { "fails" }
                        ),
                    });
                }
            }
        }
        None
    }

    /// Replays the episode of `seed` with `moves` (action indices), then lets the controller
    /// make up to `controller_moves` moves, and answers where it stands (see the module doc).
    pub fn play(
        &self,
        check: &Check,
        seed: u64,
        moves: &[u32],
        controller_moves: usize,
        max_steps: usize,
    ) -> PlayReply {
        let model = self.model();
        let policy = check.policy();
        let mut rng = StdRng::seed_from_u64(seed);
        let mut belief = self.initial();
        let mut exact = belief.iter().all(|e| e.exact.is_some());
        let mut s = sample(model.initial.iter().copied(), rng.random()).unwrap_or(0);
        let mut q = self.letters.start(&self.dra, s);
        let mut node = match &self.mode {
            Mode::Controller(cv) => Some(cv.controller.initial),
            _ => None,
        };
        let mut plan = if matches!(self.mode, Mode::Plan) && policy.has_plans() {
            policy.best(&self.live_belief(&belief))
        } else {
            None
        };
        let mut steps = vec![self.step(s, q, None, &belief, node)];
        let mut actions: Vec<String> = Vec::new();
        let mut pending = moves.iter();
        let mut by_controller = controller_moves;
        let ending = loop {
            if let Some(end) = self.judge(s, q, node) {
                break Some(end);
            }
            if steps.len() > max_steps {
                break Some(PlayEnding {
                    satisfied: false,
                    kind: "cut",
                    reason: format!("undecided after {max_steps} steps: cut off, and counted as not satisfying φ (as pomcheck simulate counts such runs)"),
                });
            }
            let u_a: f64 = rng.random();
            let (a, by) = if let Some(&a) = pending.next() {
                (a, "you")
            } else if by_controller > 0 {
                by_controller -= 1;
                match self.controller_action(&policy, node, plan, &belief, u_a) {
                    Some(a) => (a, "controller"),
                    None => break None,
                }
            } else {
                break None;
            };
            let Some(s2) = sample(
                model.transitions[a as usize].row(s as usize).iter(),
                rng.random(),
            ) else {
                break Some(lost());
            };
            let Some(z) = sample(
                model.observation_probs[a as usize].row(s2 as usize).iter(),
                rng.random(),
            ) else {
                break Some(lost());
            };
            let q2 = self.letters.after(&self.dra, q, s, a, s2);
            let group = self
                .joint(&belief, a)
                .into_iter()
                .find(|(y, _)| *y == z)
                .map(|(_, g)| g)
                .unwrap_or_default();
            // The controller's node: its own move while the action is one it plays, else the
            // best node for the new belief (what the lower bound of `a` assumed).
            node = match (&self.mode, node) {
                (Mode::Controller(cv), Some(n)) => {
                    let plays = cv.controller.nodes[n as usize]
                        .act
                        .iter()
                        .any(|&(b, p)| b == a && p > 0.0);
                    if plays {
                        Some(cv.controller.successor(n, a, z))
                    } else {
                        Some(
                            best_node(cv, &group)
                                .2
                                .unwrap_or_else(|| cv.controller.successor(n, a, z)),
                        )
                    }
                }
                (_, n) => n,
            };
            let Some(next) = Self::normalise(group) else {
                break Some(lost());
            };
            belief = next;
            exact = exact && belief.iter().all(|e| e.exact.is_some());
            if !exact {
                for e in &mut belief {
                    e.exact = None;
                }
            }
            plan = match plan {
                Some(i) if policy.vectors[i].action == a => Some(policy.next(i, z)),
                Some(_) => policy.best(&self.live_belief(&belief)),
                None => None,
            };
            if let Some(last) = steps.last_mut() {
                last.action = Some(a);
                last.by = Some(by);
            }
            actions.push(model.actions[a as usize].clone());
            s = s2;
            q = q2;
            steps.push(self.step(s, q, Some(z), &belief, node));
        };
        let options = if ending.is_none() {
            self.options(check, &belief)
        } else {
            Vec::new()
        };
        let best_lower = options.iter().map(|o| o.lower).fold(0.0, f64::max);
        let best_upper = options.iter().map(|o| o.upper).fold(0.0, f64::max);
        let value_exact = options
            .iter()
            .map(|o| o.lower_exact.as_deref().and_then(parse_fraction))
            .try_fold(Fraction::ZERO, |best, f| {
                let f = f?;
                Some(if at_least(f, best)? { f } else { best })
            })
            .filter(|_| !options.is_empty());
        let controller_choice = if ending.is_none() {
            self.controller_choice(&policy, node, plan, &belief)
        } else {
            Vec::new()
        };
        let (lower_means, upper_means) = self.meanings();
        PlayReply {
            seed,
            steps,
            actions,
            options,
            controller_choice,
            value_text: (
                floor_text(best_lower, DIGITS),
                ceil_text(best_upper, DIGITS),
            ),
            value_exact: value_exact.map(|f| f.to_string()),
            ending,
            lower_means,
            upper_means,
            mode: match self.mode {
                Mode::Plan => "plan",
                Mode::Controller(_) => "controller",
                Mode::Unbounded => "none",
            },
            exact_belief: exact,
            max_steps,
        }
    }

    /// The step record of `(s, q)` with belief `b`.
    fn step(&self, s: u32, q: u32, z: Option<u32>, b: &[Entry], node: Option<u32>) -> PlayStep {
        let mut m: std::collections::BTreeMap<u32, f64> = Default::default();
        let mut a: std::collections::BTreeMap<u32, f64> = Default::default();
        for e in b {
            let p = e.exact.map_or((e.lo + e.hi) / 2.0, Fraction::to_f64);
            *m.entry(e.s).or_insert(0.0) += p;
            *a.entry(e.q).or_insert(0.0) += p;
        }
        PlayStep {
            model_state: s,
            automaton_state: q,
            observation: z,
            action: None,
            by: None,
            belief: m.into_iter().filter(|&(_, p)| p > 1e-9).collect(),
            automaton_belief: a.into_iter().filter(|&(_, p)| p > 1e-9).collect(),
            node,
        }
    }

    /// The controller's action (sampled with `u` from its distribution).
    fn controller_action(
        &self,
        policy: &crate::solver::AlphaPolicy,
        node: Option<u32>,
        plan: Option<usize>,
        b: &[Entry],
        u: f64,
    ) -> Option<u32> {
        match &self.mode {
            Mode::Controller(cv) => {
                let n = node?;
                sample(cv.controller.nodes[n as usize].act.iter().copied(), u)
            }
            Mode::Plan => Some(match plan {
                Some(i) => policy.vectors[i].action,
                None => policy.action(&self.live_belief(b)),
            }),
            Mode::Unbounded => None,
        }
    }

    /// What the controller would do here, as `(action name, probability)`.
    fn controller_choice(
        &self,
        policy: &crate::solver::AlphaPolicy,
        node: Option<u32>,
        plan: Option<usize>,
        b: &[Entry],
    ) -> Vec<(String, f64)> {
        let name = |a: u32| self.model().actions[a as usize].clone();
        match &self.mode {
            Mode::Controller(cv) => node.map_or_else(Vec::new, |n| {
                cv.controller.nodes[n as usize]
                    .act
                    .iter()
                    .map(|&(a, p)| (name(a), p))
                    .collect()
            }),
            Mode::Plan => {
                let a = match plan {
                    Some(i) => policy.vectors[i].action,
                    None => policy.action(&self.live_belief(b)),
                };
                vec![(name(a), 1.0)]
            }
            Mode::Unbounded => Vec::new(),
        }
    }

    /// What the bounds mean, in words.
    fn meanings(&self) -> (String, String) {
        let upper = "No strategy that plays this action now and then sees only the observations satisfies φ with a higher probability, given what you have seen: the check's certified upper bound at each belief you may hold next, averaged over the observations.".to_string();
        let lower = match &self.mode {
            Mode::Plan => "The certified value of playing this action now and then following the solver's best plan for the belief you will hold: the plan reaches a success state with at least this probability, and reaching one satisfies φ whatever is played after.".to_string(),
            Mode::Controller(cv) => format!(
                "The certified value of playing this action now, and then running the controller “{}” (the one behind the check's lower bound) from its best node for the belief you will hold, computed on its Markov chain: a controller you could run, so a lower bound on what is possible.",
                cv.name
            ),
            Mode::Unbounded => "Nothing was certified for this formula (no controller behind a lower bound), so the lower bounds are the trivial 0.".to_string(),
        };
        (lower, upper)
    }
}

/// The best node for an unnormalised group: its certified value (summed from below), the
/// exact value of the best by exact values (when every number is exact), and the node.
fn best_node(cv: &ControllerValues, group: &[Entry]) -> (f64, Option<Fraction>, Option<u32>) {
    let mut acc: HashMap<u32, (f64, Option<Fraction>)> = HashMap::new();
    let mut exact_ok = cv.exact.is_some();
    for e in group {
        if e.exact.is_none() {
            exact_ok = false;
        }
        let Some(list) = cv.by_pair.get(&(e.s, e.q)) else {
            continue;
        };
        for &(n, c) in list {
            let v = cv.lower[c as usize].max(0.0);
            let x = acc.entry(n).or_insert((0.0, Some(Fraction::ZERO)));
            x.0 = down(x.0 + down(e.lo * v));
            x.1 = (|| {
                x.1?.checked_add(e.exact?.checked_mul(cv.exact.as_ref()?[c as usize])?)
            })();
        }
    }
    let mut best: Option<(u32, f64)> = None;
    let mut nodes: Vec<&u32> = acc.keys().collect();
    nodes.sort_unstable();
    for &n in nodes {
        let v = acc[&n].0;
        if best.is_none_or(|(_, b)| v > b) {
            best = Some((n, v));
        }
    }
    let exact = if exact_ok {
        acc.values().try_fold(Fraction::ZERO, |best, x| {
            let f = x.1?;
            Some(if at_least(f, best)? { f } else { best })
        })
    } else {
        None
    };
    (best.map_or(0.0, |b| b.1), exact, best.map(|b| b.0))
}

fn lost() -> PlayEnding {
    PlayEnding {
        satisfied: false,
        kind: "lost",
        reason: "the belief lost the true state to rounding (an observation of probability 0 under it): counted as not satisfying φ".into(),
    }
}

/// `"3/4"` (or `"1"`) back into a fraction.
fn parse_fraction(text: &str) -> Option<Fraction> {
    match text.split_once('/') {
        Some((n, d)) => Fraction::new(n.parse().ok()?, d.parse().ok()?),
        None => Fraction::new(text.parse().ok()?, 1),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::automaton::translate::translate;

    #[test]
    fn states_that_accept_nothing_are_dead() {
        let g = translate(&crate::ltl::parse("G p").unwrap()).unwrap();
        let dead = dead_states(&g);
        // G p: the state reached by ¬p accepts nothing; the initial one accepts p^ω.
        assert!(!dead[g.initial as usize]);
        let letters = g.n_letters();
        let p = g.ap_index("p").unwrap();
        let not_p = g.delta[g.initial as usize * letters + (letters - 1 - (1 << p))];
        assert!(dead[not_p as usize], "{g:?}");
        let f = translate(&crate::ltl::parse("G F p").unwrap()).unwrap();
        assert!(dead_states(&f).iter().all(|&d| !d));
    }
}
