//! Simulated episodes of a check's policy on its product POMDP, for the rollout view and the
//! Monte Carlo plot (the paper's Figure 2).
//!
//! An episode samples the true product state from b0, then repeats: the policy's action at the
//! belief, a successor from `T(·|s,a)`, an observation from `O(·|s',a)`, the Bayes update. It
//! ends in a success state (φ is satisfied), in `done` (it is not), or after `max_steps` (counted
//! as not satisfied, so the estimate is conservative when episodes are cut). Cost per step:
//! one belief split, O(nonzeros of the belief's successor rows).
//!
//! The interval is Wilson's score interval at 95% (z = 1.96), which stays inside [0, 1] and is
//! sound at estimates near 0 or 1 where the normal approximation is not.

use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};
use serde::Serialize;

use super::check::Check;
use crate::solver::{AlphaPolicy, Splitter};

/// One step of an episode.
#[derive(Clone, Debug, Serialize)]
pub struct EpisodeStep {
    /// The true product state.
    pub state: u32,
    /// Its model state (`None` for `done`).
    pub model_state: Option<u32>,
    /// Its automaton state (`None` for `done`).
    pub automaton_state: Option<u32>,
    /// The action taken at this step (`None` at the last).
    pub action: Option<u32>,
    /// The observation received on arriving here (`None` at the first).
    pub observation: Option<u32>,
    /// The belief over model states (marginal of the product belief), sparse.
    pub belief: Vec<(u32, f64)>,
}

/// A simulated episode.
#[derive(Clone, Debug, Serialize)]
pub struct Episode {
    /// The steps, from b0.
    pub steps: Vec<EpisodeStep>,
    /// Whether the episode reached a success state.
    pub satisfied: bool,
}

/// A point of the Monte Carlo curve.
#[derive(Clone, Debug, Serialize)]
pub struct McPoint {
    /// Episodes so far.
    pub episodes: usize,
    /// The estimate.
    pub estimate: f64,
    /// Wilson 95% low end.
    pub low: f64,
    /// Wilson 95% high end.
    pub high: f64,
}

/// A Monte Carlo batch.
#[derive(Clone, Debug, Serialize)]
pub struct MonteCarlo {
    /// Episodes run.
    pub episodes: usize,
    /// Satisfying episodes.
    pub satisfied: usize,
    /// The final estimate.
    pub estimate: f64,
    /// Its 95% interval.
    pub low: f64,
    /// Its 95% interval.
    pub high: f64,
    /// Episodes cut at `max_steps`.
    pub cut: usize,
    /// The curve (at most about 200 points).
    pub points: Vec<McPoint>,
}

fn sample(rng: &mut StdRng, entries: impl Iterator<Item = (u32, f64)>) -> Option<u32> {
    let u: f64 = rng.random();
    let mut acc = 0.0;
    let mut last = None;
    for (i, p) in entries {
        acc += p;
        last = Some(i);
        if u < acc {
            return Some(i);
        }
    }
    last
}

struct Simulator<'a> {
    check: &'a Check,
    policy: AlphaPolicy,
    splitter: Splitter,
}

enum End {
    Satisfied,
    Failed,
    Cut,
}

impl<'a> Simulator<'a> {
    fn new(check: &'a Check) -> Simulator<'a> {
        Simulator {
            check,
            policy: check.policy(),
            splitter: Splitter::new(&check.pomdp),
        }
    }

    /// Runs one episode; `record` sees every step (state, action, observation, belief).
    fn run(
        &mut self,
        rng: &mut StdRng,
        max_steps: usize,
        mut record: impl FnMut(u32, Option<u32>, &[(u32, f64)]),
        mut record_action: impl FnMut(u32),
    ) -> End {
        let pomdp = &*self.check.pomdp;
        let problem = &self.check.problem;
        let done = problem.done();
        let Some(mut s) = sample(rng, pomdp.initial.iter().copied()) else {
            return End::Failed;
        };
        let mut belief = pomdp.initial.clone();
        record(s, None, &belief);
        for _ in 0..max_steps {
            if problem.success[s as usize] {
                return End::Satisfied;
            }
            if s == done {
                return End::Failed;
            }
            let a = self.policy.action(&belief);
            record_action(a);
            let Some(next) = sample(rng, pomdp.transitions[a as usize].row(s as usize).iter())
            else {
                return End::Failed;
            };
            let Some(o) = sample(
                rng,
                pomdp.observation_probs[a as usize]
                    .row(next as usize)
                    .iter(),
            ) else {
                return End::Failed;
            };
            let outcome = self
                .splitter
                .split(pomdp, &belief, a)
                .iter()
                .find(|x| x.observation == o)
                .copied();
            let Some(outcome) = outcome else {
                return End::Failed;
            };
            belief = self.splitter.posterior(&outcome).to_vec();
            s = next;
            record(s, Some(o), &belief);
        }
        if problem.success[s as usize] {
            End::Satisfied
        } else {
            End::Cut
        }
    }
}

/// The marginal of a product belief over model states.
fn marginal(check: &Check, b: &[(u32, f64)]) -> Vec<(u32, f64)> {
    let mut m: std::collections::BTreeMap<u32, f64> = std::collections::BTreeMap::new();
    for &(s, p) in b {
        if let Some(Some((ms, _))) = check.problem.origin.get(s as usize) {
            *m.entry(*ms).or_insert(0.0) += p;
        }
    }
    m.into_iter().filter(|&(_, p)| p > 1e-9).collect()
}

/// One episode of `check`'s policy.
pub fn simulate(check: &Check, seed: u64, max_steps: usize) -> Episode {
    let mut rng = StdRng::seed_from_u64(seed);
    let mut sim = Simulator::new(check);
    let mut steps: Vec<EpisodeStep> = Vec::new();
    let mut actions: Vec<u32> = Vec::new();
    let end = sim.run(
        &mut rng,
        max_steps,
        |s, o, b| {
            let origin = check.problem.origin.get(s as usize).copied().flatten();
            steps.push(EpisodeStep {
                state: s,
                model_state: origin.map(|(m, _)| m),
                automaton_state: origin.map(|(_, q)| q),
                action: None,
                observation: o,
                belief: marginal(check, b),
            });
        },
        |a| actions.push(a),
    );
    for (step, a) in steps.iter_mut().zip(actions) {
        step.action = Some(a);
    }
    Episode {
        steps,
        satisfied: matches!(end, End::Satisfied),
    }
}

/// Wilson's 95% score interval for `k` successes in `n`.
pub fn wilson(k: usize, n: usize) -> (f64, f64) {
    if n == 0 {
        return (0.0, 1.0);
    }
    let z = 1.96_f64;
    let (n, p) = (n as f64, k as f64 / n as f64);
    let denom = 1.0 + z * z / n;
    let centre = (p + z * z / (2.0 * n)) / denom;
    let half = z * (p * (1.0 - p) / n + z * z / (4.0 * n * n)).sqrt() / denom;
    ((centre - half).max(0.0), (centre + half).min(1.0))
}

/// `episodes` episodes of `check`'s policy.
pub fn monte_carlo(check: &Check, episodes: usize, seed: u64, max_steps: usize) -> MonteCarlo {
    let mut rng = StdRng::seed_from_u64(seed);
    let mut sim = Simulator::new(check);
    let every = episodes.div_ceil(200).max(1);
    let (mut satisfied, mut cut) = (0, 0);
    let mut points = Vec::new();
    for i in 1..=episodes {
        match sim.run(&mut rng, max_steps, |_, _, _| (), |_| ()) {
            End::Satisfied => satisfied += 1,
            End::Failed => {}
            End::Cut => cut += 1,
        }
        if i % every == 0 || i == episodes {
            let (low, high) = wilson(satisfied, i);
            points.push(McPoint {
                episodes: i,
                estimate: satisfied as f64 / i as f64,
                low,
                high,
            });
        }
    }
    let (low, high) = wilson(satisfied, episodes);
    MonteCarlo {
        episodes,
        satisfied,
        estimate: if episodes == 0 {
            0.0
        } else {
            satisfied as f64 / episodes as f64
        },
        low,
        high,
        cut,
        points,
    }
}
