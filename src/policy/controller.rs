//! Simulating a finite-state controller on the model itself, and a Monte
//! Carlo estimate of its satisfaction probability.
//!
//! An episode samples `s0 ~ b0` and then, step by step, an action from the
//! node's distribution, `s' ~ T(· | s, a)`, `z ~ O(· | s', a)`, the automaton
//! state `q' = δ(q, L(s) ∪ L(s, a))` and the node `η(n, a, z)` — the real run
//! of the model, not the reachability problem. An infinite run's verdict is
//! decided once it enters a bottom SCC of the controller's chain
//! ([`crate::chain::Chain`]): it then visits all of that BSCC infinitely
//! often, so it satisfies φ exactly when the BSCC is accepting. The chain is
//! used for that classification only; the episode's randomness is the
//! model's, so the estimate checks the chain's linear solve independently.
//! Episodes still outside every BSCC at `max_steps` count as not satisfied
//! (a lower estimate).

use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};

use super::{sample, tally, Ending, MonteCarlo, SimulationConfig};
use crate::automaton::Dra;
use crate::chain::Chain;
use crate::controller::Controller;
use crate::letters::{LabelKinds, Letters};
use crate::model::Pomdp;

/// One simulated run of a controller. Trajectory vectors are empty unless
/// [`SimulationConfig::record`]; then `states`, `automaton_states` and
/// `nodes` have one entry per visited step and `actions`, `observations`
/// one per move.
#[derive(Clone, Debug, PartialEq)]
pub struct ControllerEpisode {
    /// Whether the run entered an accepting BSCC.
    pub satisfied: bool,
    /// How it ended (`Success`/`Failure`: entered an accepting/rejecting
    /// BSCC).
    pub ending: Ending,
    /// Steps taken.
    pub steps: usize,
    /// Model states.
    pub states: Vec<u32>,
    /// Automaton states.
    pub automaton_states: Vec<u32>,
    /// Controller nodes.
    pub nodes: Vec<u32>,
    /// Actions played.
    pub actions: Vec<u32>,
    /// Observations received.
    pub observations: Vec<u32>,
}

/// Runs controllers on a model, with the chain that classifies their runs.
pub struct ControllerRunner<'a> {
    model: &'a Pomdp,
    dra: &'a Dra,
    controller: &'a Controller,
    chain: &'a Chain,
    letters: Letters,
}

impl<'a> ControllerRunner<'a> {
    /// A runner; `chain` must be the chain of `controller` on `model ⊗ dra`.
    /// Fails only when the formula's propositions are not the model's
    /// labels (which building the chain already checked).
    pub fn new(
        model: &'a Pomdp,
        dra: &'a Dra,
        controller: &'a Controller,
        chain: &'a Chain,
    ) -> Option<ControllerRunner<'a>> {
        let letters = Letters::new(model, &dra.aps, LabelKinds::Both).ok()?;
        Some(ControllerRunner {
            model,
            dra,
            controller,
            chain,
            letters,
        })
    }

    /// One episode with `rng`.
    pub fn episode(&self, rng: &mut impl Rng, config: &SimulationConfig) -> ControllerEpisode {
        let mut ep = ControllerEpisode {
            satisfied: false,
            ending: Ending::Truncated,
            steps: 0,
            states: Vec::new(),
            automaton_states: Vec::new(),
            nodes: Vec::new(),
            actions: Vec::new(),
            observations: Vec::new(),
        };
        let Some(mut s) = sample(self.model.initial.iter().copied(), rng.random()) else {
            ep.ending = Ending::BeliefLost;
            return ep;
        };
        let (mut q, mut n) = (self.letters.start(self.dra, s), self.controller.initial);
        loop {
            if config.record {
                ep.states.push(s);
                ep.automaton_states.push(q);
                ep.nodes.push(n);
            }
            let Some(c) = self.chain.state(s, q, n) else {
                ep.ending = Ending::BeliefLost;
                break;
            };
            if self.chain.bottom[c as usize] {
                ep.satisfied = self.chain.accepting[c as usize];
                ep.ending = if ep.satisfied {
                    Ending::Success
                } else {
                    Ending::Failure
                };
                break;
            }
            if ep.steps >= config.max_steps {
                break;
            }
            let node = &self.controller.nodes[n as usize];
            let Some(a) = sample(node.act.iter().copied(), rng.random()) else {
                ep.ending = Ending::BeliefLost;
                break;
            };
            let t = self.model.transitions[a as usize].row(s as usize);
            let Some(s2) = sample(t.iter(), rng.random()) else {
                ep.ending = Ending::BeliefLost;
                break;
            };
            let o = self.model.observation_probs[a as usize].row(s2 as usize);
            let Some(z) = sample(o.iter(), rng.random()) else {
                ep.ending = Ending::BeliefLost;
                break;
            };
            q = self.letters.after(self.dra, q, s, a, s2);
            n = self.controller.successor(n, a, z);
            s = s2;
            ep.steps += 1;
            if config.record {
                ep.actions.push(a);
                ep.observations.push(z);
            }
        }
        ep
    }

    /// `episodes` seeded episodes (one generator seeded with `config.seed`):
    /// the estimate with its 95% Wilson interval.
    pub fn monte_carlo(
        &self,
        episodes: usize,
        curve_every: usize,
        config: &SimulationConfig,
    ) -> MonteCarlo {
        let mut rng = StdRng::seed_from_u64(config.seed);
        let quiet = SimulationConfig {
            record: false,
            ..config.clone()
        };
        tally(episodes, curve_every, || {
            let ep = self.episode(&mut rng, &quiet);
            (ep.satisfied, ep.ending == Ending::Truncated)
        })
    }
}
