//! Belief-state policies: α-vector policies, belief updates, simulation and
//! Monte Carlo estimates with confidence intervals.
//!
//! Stage 6 of the pipeline. The policy is the solver's lower-bound
//! [`AlphaPolicy`] over the states of the reachability POMDP
//! ([`ReachabilityProblem::pomdp`]): at belief `b` it plays the action of the
//! α-vector maximising `α · b`, and after action `a` and observation `o` it
//! moves to the Bayes posterior `τ(b, a, o)` ([`crate::solver::belief`], the
//! same code the solver expands its belief tree with).
//!
//! [`simulate`] runs one episode: the true product state is sampled from
//! `b0`, then each step samples the next state from `T(· | s, a)` and the
//! observation from `O(· | s', a)`. An episode satisfies φ exactly when it
//! reaches a success state (Bouton, Tumova and Kochenderfer, AAAI 2020: the
//! product's success states are where the accepting end components start, and
//! the policy, once there, stays in them). It fails when it reaches `done`
//! without success or a `Prob0` state (both absorbing), and is cut off at
//! [`SimulationConfig::max_steps`]: an episode still running there is counted
//! as **not** satisfied, so the Monte Carlo estimate is a lower estimate of
//! the policy's value (and of `Pr^max`).
//!
//! [`monte_carlo`] runs a seeded batch and reports the estimate with the 95%
//! Wilson score interval (Wilson, 1927), which unlike the normal
//! approximation stays inside `[0, 1]` and is sensible at estimates of 0 or
//! 1, plus the running estimate (the paper's Figure 2). Cost per step:
//! `O(|Γ| · |supp b|)` for the action and `O(|supp b| · successors)` for the
//! update.

pub mod controller;

pub use controller::{ControllerEpisode, ControllerRunner};

use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};

use crate::model::{Distribution, Pomdp};
use crate::product::ReachabilityProblem;
use crate::solver::{AlphaPolicy, Splitter};

/// The normal quantile of a two-sided 95% interval.
pub const Z95: f64 = 1.959_963_984_540_054;

pub use crate::solver::alpha::TIE_TOLERANCE;

/// Options of a simulation.
#[derive(Clone, Debug, PartialEq)]
pub struct SimulationConfig {
    /// Steps after which a running episode stops, counted as not satisfied
    /// (default 1,000).
    pub max_steps: usize,
    /// Seed of the random generator (default 0).
    pub seed: u64,
    /// Record the trajectory of each episode (default off for batches).
    pub record: bool,
}

impl Default for SimulationConfig {
    fn default() -> SimulationConfig {
        SimulationConfig {
            max_steps: 1000,
            seed: 0,
            record: false,
        }
    }
}

/// How an episode ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Ending {
    /// A success state was reached: the run satisfies φ.
    Success,
    /// An absorbing failure state (`done` without success, or `Prob0`).
    Failure,
    /// The step cap was hit (counted as not satisfied).
    Truncated,
    /// An observation had probability 0 under the belief (only through
    /// rounding; counted as not satisfied).
    BeliefLost,
}

/// One simulated episode. The trajectory vectors are empty unless
/// [`SimulationConfig::record`] is set; then `states`, `beliefs` and
/// `automaton_states` have one entry per visited state and `actions`,
/// `observations` one per step.
#[derive(Clone, Debug, PartialEq)]
pub struct Episode {
    /// Whether the run reached a success state.
    pub satisfied: bool,
    /// How it ended.
    pub ending: Ending,
    /// Steps taken.
    pub steps: usize,
    /// Product states visited.
    pub states: Vec<u32>,
    /// Actions played.
    pub actions: Vec<u32>,
    /// Observations received.
    pub observations: Vec<u32>,
    /// Beliefs held before each action (and the last one).
    pub beliefs: Vec<Distribution>,
    /// The automaton state of each visited state (`None` for `done`).
    pub automaton_states: Vec<Option<u32>>,
}

/// A Monte Carlo estimate of a policy's satisfaction probability.
#[derive(Clone, Debug, PartialEq)]
pub struct MonteCarlo {
    /// Episodes run.
    pub episodes: usize,
    /// Episodes that satisfied φ.
    pub successes: usize,
    /// Episodes cut off at the step cap.
    pub truncated: usize,
    /// `successes / episodes`.
    pub estimate: f64,
    /// Lower end of the 95% Wilson interval.
    pub ci_low: f64,
    /// Upper end of the 95% Wilson interval.
    pub ci_high: f64,
    /// `(episodes so far, estimate so far)` after every `curve_every` episodes.
    pub curve: Vec<(usize, f64)>,
}

/// Samples an index from a sparse distribution with a uniform draw `u ∈ [0, 1)`.
/// Falls back to the last entry when rounding leaves the sum below `u`.
pub(crate) fn sample(entries: impl Iterator<Item = (u32, f64)>, u: f64) -> Option<u32> {
    let mut acc = 0.0;
    let mut last = None;
    for (i, p) in entries {
        if p <= 0.0 {
            continue;
        }
        acc += p;
        last = Some(i);
        if u < acc {
            return last;
        }
    }
    last
}

/// The α-vector policy acting on a reachability problem.
#[derive(Clone, Debug)]
pub struct BeliefPolicy<'a> {
    problem: &'a ReachabilityProblem,
    alpha: &'a AlphaPolicy,
    splitter: Splitter,
}

impl<'a> BeliefPolicy<'a> {
    /// The policy of `alpha` (over the states of `problem.pomdp`).
    pub fn new(problem: &'a ReachabilityProblem, alpha: &'a AlphaPolicy) -> BeliefPolicy<'a> {
        BeliefPolicy {
            problem,
            alpha,
            splitter: Splitter::new(&problem.pomdp),
        }
    }

    /// The model the policy acts on.
    pub fn pomdp(&self) -> &Pomdp {
        &self.problem.pomdp
    }

    /// The action at belief `b`: that of the oldest α-vector (lowest index)
    /// whose value at `b` is within [`TIE_TOLERANCE`] of the best.
    pub fn action(&self, b: &[(u32, f64)]) -> u32 {
        self.alpha.action(b)
    }

    /// The posterior after action `a` and observation `o`, `None` when `o`
    /// has probability 0 at `b`.
    pub fn update(&mut self, b: &[(u32, f64)], a: u32, o: u32) -> Option<Distribution> {
        let pomdp = &self.problem.pomdp;
        let hit = self
            .splitter
            .split(pomdp, b, a)
            .iter()
            .find(|x| x.observation == o)
            .copied()?;
        Some(self.splitter.posterior(&hit).to_vec())
    }

    /// Whether product state `s` ends an episode, and how.
    fn ending(&self, s: u32) -> Option<Ending> {
        let p = self.problem;
        if p.success[s as usize] {
            Some(Ending::Success)
        } else if s == p.done() || p.pomdp.terminal.binary_search(&s).is_ok() {
            Some(Ending::Failure)
        } else {
            None
        }
    }

    /// Runs one episode with `rng`.
    pub fn episode(&mut self, rng: &mut impl Rng, config: &SimulationConfig) -> Episode {
        let b0 = self.problem.pomdp.initial.clone();
        let mut s = sample(b0.iter().copied(), rng.random()).unwrap_or(0);
        // Follow the plan of the best vector at b0 when the solver recorded
        // plans: its value is exactly the certified lower bound. Greedy acting
        // (the fallback) may fall short of it at γ = 1 (see solver::alpha).
        let mut plan = if self.alpha.has_plans() {
            self.alpha.best(&b0)
        } else {
            None
        };
        let mut b = b0;
        let mut ep = Episode {
            satisfied: false,
            ending: Ending::Truncated,
            steps: 0,
            states: Vec::new(),
            actions: Vec::new(),
            observations: Vec::new(),
            beliefs: Vec::new(),
            automaton_states: Vec::new(),
        };
        loop {
            if config.record {
                ep.states.push(s);
                ep.beliefs.push(b.clone());
                ep.automaton_states
                    .push(self.problem.origin[s as usize].map(|(_, q)| q));
            }
            if let Some(end) = self.ending(s) {
                ep.ending = end;
                break;
            }
            if ep.steps >= config.max_steps {
                ep.ending = Ending::Truncated;
                break;
            }
            let a = match plan {
                Some(i) => self.alpha.vectors[i].action,
                None => self.action(&b),
            };
            let pomdp = &self.problem.pomdp;
            let next = sample(
                pomdp.transitions[a as usize].row(s as usize).iter(),
                rng.random(),
            );
            let Some(next) = next else {
                ep.ending = Ending::BeliefLost;
                break;
            };
            let o = sample(
                pomdp.observation_probs[a as usize]
                    .row(next as usize)
                    .iter(),
                rng.random(),
            );
            let Some(o) = o else {
                ep.ending = Ending::BeliefLost;
                break;
            };
            plan = plan.map(|i| self.alpha.next(i, o));
            ep.steps += 1;
            if config.record {
                ep.actions.push(a);
                ep.observations.push(o);
            }
            match self.update(&b, a, o) {
                Some(nb) => b = nb,
                None => {
                    ep.ending = Ending::BeliefLost;
                    break;
                }
            }
            s = next;
        }
        ep.satisfied = ep.ending == Ending::Success;
        ep
    }
}

/// Runs one seeded episode of `alpha` on `problem`.
pub fn simulate(
    problem: &ReachabilityProblem,
    alpha: &AlphaPolicy,
    config: &SimulationConfig,
) -> Episode {
    let mut rng = StdRng::seed_from_u64(config.seed);
    BeliefPolicy::new(problem, alpha).episode(&mut rng, config)
}

/// The Wilson score interval for `successes` out of `n` at normal quantile
/// `z`; `(0, 1)` when `n = 0`.
pub fn wilson(successes: usize, n: usize, z: f64) -> (f64, f64) {
    if n == 0 {
        return (0.0, 1.0);
    }
    let n_f = n as f64;
    let p = successes as f64 / n_f;
    let z2 = z * z;
    let denom = 1.0 + z2 / n_f;
    let centre = (p + z2 / (2.0 * n_f)) / denom;
    let half = z * (p * (1.0 - p) / n_f + z2 / (4.0 * n_f * n_f)).sqrt() / denom;
    ((centre - half).max(0.0), (centre + half).min(1.0))
}

/// Runs `episodes` seeded episodes (one generator, seeded with
/// `config.seed`) and estimates the satisfaction probability; the curve gets
/// a point every `curve_every` episodes (0: none) and at the end.
pub fn monte_carlo(
    problem: &ReachabilityProblem,
    alpha: &AlphaPolicy,
    episodes: usize,
    curve_every: usize,
    config: &SimulationConfig,
) -> MonteCarlo {
    let mut rng = StdRng::seed_from_u64(config.seed);
    let mut policy = BeliefPolicy::new(problem, alpha);
    let quiet = SimulationConfig {
        record: false,
        ..config.clone()
    };
    tally(episodes, curve_every, || {
        let ep = policy.episode(&mut rng, &quiet);
        (ep.satisfied, ep.ending == Ending::Truncated)
    })
}

/// Runs `episodes` episodes of `run` (each returning whether it satisfied φ
/// and whether it was cut off) and summarises them: the estimate, its 95%
/// Wilson interval, and the curve (a point every `curve_every` episodes, 0:
/// none, and at the end).
pub(crate) fn tally(
    episodes: usize,
    curve_every: usize,
    mut run: impl FnMut() -> (bool, bool),
) -> MonteCarlo {
    let (mut successes, mut truncated) = (0, 0);
    let mut curve = Vec::new();
    for i in 1..=episodes {
        let (satisfied, cut) = run();
        successes += usize::from(satisfied);
        truncated += usize::from(cut);
        if (curve_every > 0 && i % curve_every == 0) || i == episodes {
            curve.push((i, successes as f64 / i as f64));
        }
    }
    let (ci_low, ci_high) = wilson(successes, episodes, Z95);
    MonteCarlo {
        episodes,
        successes,
        truncated,
        estimate: if episodes == 0 {
            0.0
        } else {
            successes as f64 / episodes as f64
        },
        ci_low,
        ci_high,
        curve,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn wilson_matches_a_hand_computation() {
        // 8 of 10 at z = 1.96: centre (0.8 + 0.19208) / 1.38416, half width
        // 1.96 · sqrt(0.016 + 0.0096040) / 1.38416.
        let (lo, hi) = wilson(8, 10, 1.96);
        let denom = 1.0 + 1.96f64.powi(2) / 10.0;
        let centre = (0.8 + 1.96f64.powi(2) / 20.0) / denom;
        let half = 1.96 * (0.016f64 + 1.96f64.powi(2) / 400.0).sqrt() / denom;
        assert!((lo - (centre - half)).abs() < 1e-12);
        assert!((hi - (centre + half)).abs() < 1e-12);
        assert!(lo > 0.44 && lo < 0.5 && hi > 0.94 && hi < 0.95, "{lo} {hi}");
        let (lo, hi) = wilson(0, 50, Z95);
        assert!(lo.abs() < 1e-12, "{lo}");
        assert!(hi > 0.0 && hi < 0.1);
        assert_eq!(wilson(0, 0, Z95), (0.0, 1.0));
    }

    #[test]
    fn sampling_follows_the_cumulative_sum() {
        let d = [(3u32, 0.25), (5, 0.0), (7, 0.75)];
        assert_eq!(sample(d.iter().copied(), 0.1), Some(3));
        assert_eq!(sample(d.iter().copied(), 0.25), Some(7));
        assert_eq!(sample(d.iter().copied(), 0.999_999_9), Some(7));
        assert_eq!(sample(std::iter::empty(), 0.5), None);
    }
}
