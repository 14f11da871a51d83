//! Simulated episodes of a check's policy, shaped for the rollout view and the Monte Carlo plot
//! (the paper's Figure 2).
//!
//! A thin adapter: the episodes and the Wilson interval come from [`crate::policy`] (the same
//! code `pomcheck simulate` runs); this module only turns them into what the page draws (model
//! state and automaton state per step, the belief's marginal over model states, a curve of at
//! most about 200 points with its interval).

use serde::Serialize;

use crate::automaton::Dra;
use crate::chain::{self, ChainConfig};
use crate::controller::Controller;
use crate::letters::{LabelKinds, Letters};
use crate::model::Pomdp;
use crate::policy::{self, ControllerRunner, SimulationConfig, Z95};
use crate::product::ReachabilityProblem;
use crate::solver::AlphaPolicy;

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
    /// The controller node at this step, when the episode runs a controller.
    pub node: Option<u32>,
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

/// The marginal of a product belief over model states.
fn marginal(problem: &ReachabilityProblem, b: &[(u32, f64)]) -> Vec<(u32, f64)> {
    let mut m: std::collections::BTreeMap<u32, f64> = std::collections::BTreeMap::new();
    for &(s, p) in b {
        if let Some(Some((ms, _))) = problem.origin.get(s as usize) {
            *m.entry(*ms).or_insert(0.0) += p;
        }
    }
    m.into_iter().filter(|&(_, p)| p > 1e-9).collect()
}

/// The automaton state at each step of a run through `states` with
/// `actions`: the product's own when it has one; on the pure reachability
/// shortcut (no automaton in the product) the automaton's run on the
/// letters read, as the product would have it (module doc of
/// [`crate::product`]): a state reads its own letter on entry,
/// `q_t = δ(q_{t-1}, L(s_t))`, unless some proposition is a state–action
/// label, when `q_{t+1} = δ(q_t, L(s_t, a_t))`.
fn automaton_states(
    problem: &ReachabilityProblem,
    dra: &Dra,
    states: &[u32],
    actions: &[u32],
) -> Vec<Option<u32>> {
    let origin = |s: u32| problem.origin.get(s as usize).copied().flatten();
    if !problem.stats.shortcut {
        return states.iter().map(|&s| origin(s).map(|(_, q)| q)).collect();
    }
    let Ok(letters) = Letters::new(&problem.pomdp, &dra.aps, LabelKinds::Both) else {
        return vec![None; states.len()];
    };
    let mut out = Vec::with_capacity(states.len());
    let Some(&first) = states.first() else {
        return out;
    };
    let mut q = letters.start(dra, first);
    out.push(Some(q));
    for (t, w) in states.windows(2).enumerate() {
        let Some(&a) = actions.get(t) else {
            out.push(None);
            continue;
        };
        q = letters.after(dra, q, w[0], a, w[1]);
        out.push(Some(q));
    }
    out
}

/// One episode of `policy` on `problem` (`dra`: the formula's automaton, for the automaton
/// states on the shortcut's problem).
pub fn simulate(
    problem: &ReachabilityProblem,
    dra: &Dra,
    policy: &AlphaPolicy,
    seed: u64,
    max_steps: usize,
) -> Episode {
    let config = SimulationConfig {
        max_steps,
        seed,
        record: true,
    };
    let ep = policy::simulate(problem, policy, &config);
    let automaton = automaton_states(problem, dra, &ep.states, &ep.actions);
    let steps = ep
        .states
        .iter()
        .zip(&ep.beliefs)
        .enumerate()
        .map(|(t, (&s, b))| {
            let origin = problem.origin.get(s as usize).copied().flatten();
            EpisodeStep {
                state: s,
                model_state: origin.map(|(m, _)| m),
                automaton_state: origin.and(automaton[t]),
                action: ep.actions.get(t).copied(),
                observation: t
                    .checked_sub(1)
                    .and_then(|i| ep.observations.get(i).copied()),
                belief: marginal(problem, b),
                node: None,
            }
        })
        .collect();
    Episode {
        steps,
        satisfied: ep.satisfied,
    }
}

/// One episode of `controller` on the model itself (the controller behind the certified lower
/// bound), with the Bayes belief over model states and the controller node at every step; it
/// ends when the run enters a bottom SCC of `chain` (its verdict is then decided).
pub fn simulate_controller(
    model: &Pomdp,
    dra: &Dra,
    controller: &Controller,
    chain: &chain::Chain,
    seed: u64,
    max_steps: usize,
) -> Result<Episode, String> {
    let runner = ControllerRunner::new(model, dra, controller, chain)
        .ok_or("the formula's propositions are not labels of the model")?;
    let config = SimulationConfig {
        max_steps,
        seed,
        record: true,
    };
    let mut rng = <rand::rngs::StdRng as rand::SeedableRng>::seed_from_u64(seed);
    let ep = runner.episode(&mut rng, &config);
    let mut belief = model.initial.clone();
    let mut steps = Vec::with_capacity(ep.states.len());
    for t in 0..ep.states.len() {
        if t > 0 {
            let (a, z) = (ep.actions[t - 1], ep.observations[t - 1]);
            if let Some(b) = crate::solver::belief::update(model, &belief, a, z) {
                belief = b;
            }
        }
        steps.push(EpisodeStep {
            state: ep.states[t],
            model_state: Some(ep.states[t]),
            automaton_state: Some(ep.automaton_states[t]),
            action: ep.actions.get(t).copied(),
            observation: t
                .checked_sub(1)
                .and_then(|i| ep.observations.get(i).copied()),
            belief: belief.iter().copied().filter(|&(_, p)| p > 1e-9).collect(),
            node: Some(ep.nodes[t]),
        });
    }
    Ok(Episode {
        steps,
        satisfied: ep.satisfied,
    })
}

/// `episodes` episodes of `policy` on `problem`.
pub fn monte_carlo(
    problem: &ReachabilityProblem,
    policy: &AlphaPolicy,
    episodes: usize,
    seed: u64,
    max_steps: usize,
) -> MonteCarlo {
    let config = SimulationConfig {
        max_steps,
        seed,
        record: false,
    };
    let every = episodes.div_ceil(200).max(1);
    let mc = policy::monte_carlo(problem, policy, episodes, every, &config);
    shape(mc)
}

/// `episodes` episodes of `controller` on the model itself, each judged by the bottom SCC of the
/// controller's chain it enters (what `pomcheck simulate` runs when the lower bound comes from a
/// controller evaluated on φ: reaching the proxy's success does not mean satisfying φ then).
pub fn monte_carlo_controller(
    model: &Pomdp,
    dra: &Dra,
    controller: &Controller,
    episodes: usize,
    seed: u64,
    max_steps: usize,
) -> Result<MonteCarlo, String> {
    let chain =
        chain::build(model, dra, controller, &ChainConfig::default()).map_err(|e| e.to_string())?;
    let runner = ControllerRunner::new(model, dra, controller, &chain)
        .ok_or("the formula's propositions are not labels of the model")?;
    let config = SimulationConfig {
        max_steps,
        seed,
        record: false,
    };
    let every = episodes.div_ceil(200).max(1);
    Ok(shape(runner.monte_carlo(episodes, every, &config)))
}

/// The page's shape of a Monte Carlo batch.
fn shape(mc: policy::MonteCarlo) -> MonteCarlo {
    let points = mc
        .curve
        .iter()
        .map(|&(n, estimate)| {
            let successes = (estimate * n as f64).round() as usize;
            let (low, high) = policy::wilson(successes, n, Z95);
            McPoint {
                episodes: n,
                estimate,
                low,
                high,
            }
        })
        .collect();
    MonteCarlo {
        episodes: mc.episodes,
        satisfied: mc.successes,
        estimate: mc.estimate,
        low: mc.ci_low,
        high: mc.ci_high,
        cut: mc.truncated,
        points,
    }
}
