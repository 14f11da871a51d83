//! From an explicit state space (states, observations, per-state enabled
//! actions) to a [`Pomdp`] with one action set for every state: the step the
//! PRISM explorer and the DRN reader share.
//!
//! **Disabled actions.** PRISM and Storm let each state enable its own set of
//! actions; a [`Pomdp`] has one action set. An action not enabled in a state
//! is modelled as a move to one absorbing *sink* state (zero reward, its own
//! observation `sink`, labelled [`DISABLED_LABEL`]). Because states with the
//! same observation must enable the same actions (checked here, as Storm
//! does), an agent always knows which actions are really enabled, so the sink
//! changes nothing for policies that avoid it; `props` conjoins
//! `G !"__disabled"` to each formula so that no policy gains by entering it,
//! whatever the formula (a sink with no labels would satisfy `G !"bad"`).
//! Since the agent sees which actions are disabled, a controller can always
//! avoid the sink: [`crate::model::disabled`] and
//! [`crate::controller::avoid_disabled`] use that to keep the proxy exact.
//! Rejected alternative: a self-loop for a disabled action, which can help
//! safety objectives and so overstates `Pr^max`.
//!
//! **One choice.** Storm's POMDP rule (`MakePOMDPCanonic`) constrains only
//! states with several choices: a state with exactly one choice takes it
//! whatever the agent picks. So when the states of one observation do not
//! all enable the same actions but each of them enables exactly one, every
//! action of those states does their one choice (no sink): the model Storm
//! accepts, with Storm's meaning. Otherwise the sets must agree, as before.
//!
//! **Deadlocks.** A state enabling no action at all gets a self-loop on every
//! action, as PRISM and Storm add one; it is exempt from the action-set check
//! (every action does the same thing there) and listed as terminal.
//!
//! **Counts.** [`ChoiceCounts`] are the sizes as Storm reports them, before
//! the sink and the per-action rows: a POMDP row per enabled choice (one
//! self-loop for a deadlock), so `pomcheck info` can print numbers that
//! compare with Storm's.

use std::collections::BTreeMap;

use crate::model::{Labels, Pomdp, SparseMatrix};

/// The label of the sink that disabled actions lead to.
pub const DISABLED_LABEL: &str = "__disabled";

/// One state's enabled actions: `(action, distribution)` pairs.
pub(crate) type Choices = Vec<(u32, Vec<(u32, f64)>)>;

/// An explicit model as a parser produces it.
#[derive(Clone, Debug, Default)]
pub(crate) struct Explicit {
    pub state_names: Vec<String>,
    pub observation_of: Vec<u32>,
    pub observation_names: Vec<String>,
    pub action_names: Vec<String>,
    /// Per state, sorted by action, each action at most once.
    pub choices: Vec<Choices>,
    pub labels: BTreeMap<String, Vec<u32>>,
    /// The initial states; the initial belief is uniform over them.
    pub initial: Vec<u32>,
}

/// A model's sizes as Storm counts them (see the module doc).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize)]
pub struct ChoiceCounts {
    /// Reachable states (without the sink).
    pub states: usize,
    /// Enabled choices summed over states (a deadlock counts one).
    pub choices: usize,
    /// Non-zero `(state, choice, successor)` entries.
    pub transitions: usize,
    /// Distinct observations of the reachable states.
    pub observations: usize,
}

/// The result of [`build`].
#[derive(Clone, Debug)]
pub(crate) struct Built {
    pub pomdp: Pomdp,
    pub sink: Option<u32>,
    pub deadlocks: Vec<u32>,
    /// The sizes as Storm counts them.
    pub counts: ChoiceCounts,
    /// The action ids (of [`Explicit::action_names`]) in the POMDP's order.
    pub kept_actions: Vec<u32>,
    /// States that take their one choice under every action.
    pub forced: Vec<bool>,
    /// Per state, the POMDP action of each of its choices (in the order of
    /// [`Explicit::choices`]).
    pub choice_actions: Vec<Vec<u32>>,
}

/// Two states with one observation that enable different action sets.
#[derive(Clone, Debug, PartialEq)]
pub struct ActionConflict {
    /// The observation.
    pub observation: String,
    /// The first state with it.
    pub state: String,
    /// The actions that state enables.
    pub actions: Vec<String>,
    /// A later state with the same observation.
    pub other_state: String,
    /// The actions it enables.
    pub other_actions: Vec<String>,
}

impl std::fmt::Display for ActionConflict {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "states {} and {} share observation {} but enable different actions ({} and {}); Storm refuses such models too",
            self.state,
            self.other_state,
            self.observation,
            self.actions.join(", "),
            self.other_actions.join(", ")
        )
    }
}

/// Why an explicit model cannot be a POMDP.
#[derive(Clone, Debug, PartialEq)]
pub(crate) enum ExplicitError {
    /// Two states with the same observation enable different action sets.
    InconsistentActions(Box<ActionConflict>),
    /// The model already has a label named [`DISABLED_LABEL`].
    ReservedLabel,
}

/// Adds the sink and deadlock loops, checks action sets per observation and
/// assembles the [`Pomdp`] (discount 1, zero rewards, deterministic
/// observations).
pub(crate) fn build(mut ex: Explicit) -> Result<Built, ExplicitError> {
    let n = ex.state_names.len();
    // Keep only actions some state enables, in their original order.
    let mut used = vec![false; ex.action_names.len()];
    for ch in &ex.choices {
        for (a, _) in ch {
            used[*a as usize] = true;
        }
    }
    let mut remap = vec![u32::MAX; ex.action_names.len()];
    let mut actions = Vec::new();
    for (a, name) in ex.action_names.iter().enumerate() {
        if used[a] {
            remap[a] = actions.len() as u32;
            actions.push(name.clone());
        }
    }
    for ch in &mut ex.choices {
        for (a, _) in ch.iter_mut() {
            *a = remap[*a as usize];
        }
        ch.sort_by_key(|(a, _)| *a);
    }
    let n_actions = actions.len();

    let deadlocks: Vec<u32> = (0..n as u32)
        .filter(|&s| ex.choices[s as usize].is_empty())
        .collect();
    let counts = ChoiceCounts {
        states: n,
        choices: ex.choices.iter().map(|c| c.len().max(1)).sum(),
        transitions: ex
            .choices
            .iter()
            .map(|c| {
                if c.is_empty() {
                    1
                } else {
                    c.iter().map(|(_, d)| d.len()).sum()
                }
            })
            .sum(),
        observations: ex.observation_names.len(),
    };
    let forced = check_action_sets(&ex, &actions)?;
    let choice_actions: Vec<Vec<u32>> = ex
        .choices
        .iter()
        .map(|ch| ch.iter().map(|(a, _)| *a).collect())
        .collect();
    let needs_sink = ex
        .choices
        .iter()
        .enumerate()
        .any(|(s, ch)| !ch.is_empty() && !forced[s] && ch.len() < n_actions);
    if ex.labels.contains_key(DISABLED_LABEL) {
        return Err(ExplicitError::ReservedLabel);
    }

    let sink = needs_sink.then_some(n as u32);
    let n_total = n + usize::from(needs_sink);
    let mut states = std::mem::take(&mut ex.state_names);
    let mut observations = std::mem::take(&mut ex.observation_names);
    let mut observation_of = std::mem::take(&mut ex.observation_of);
    if let Some(sink) = sink {
        states.push(fresh_name("sink", &states));
        let o = observations.len() as u32;
        observations.push(fresh_name("sink", &observations));
        observation_of.push(o);
        ex.labels.insert(DISABLED_LABEL.to_string(), vec![sink]);
    }

    let mut transitions = Vec::with_capacity(n_actions);
    let mut buf: Vec<(u32, f64)> = Vec::new();
    for a in 0..n_actions as u32 {
        let mut m = SparseMatrix::with_cols(n_total);
        for (s, ch) in ex.choices.iter().enumerate() {
            buf.clear();
            if ch.is_empty() {
                buf.push((s as u32, 1.0));
            } else if forced[s] {
                buf.extend_from_slice(&ch[0].1);
            } else {
                match ch.binary_search_by_key(&a, |(b, _)| *b) {
                    Ok(i) => buf.extend_from_slice(&ch[i].1),
                    Err(_) => buf.push((sink.expect("a sink when an action is missing"), 1.0)),
                }
            }
            m.push_row(&mut buf);
        }
        if let Some(sink) = sink {
            m.push_row(&mut [(sink, 1.0)]);
        }
        transitions.push(m);
    }
    let obs = SparseMatrix::from_rows(
        observations.len(),
        observation_of.iter().map(|&o| [(o, 1.0)]),
    );
    let mut terminal = deadlocks.clone();
    terminal.extend(sink);
    let mut initial = ex.initial.clone();
    initial.sort_unstable();
    initial.dedup();
    let w = 1.0 / initial.len().max(1) as f64;
    let initial = initial.into_iter().map(|s| (s, w)).collect();
    let kept_actions = (0..remap.len() as u32)
        .filter(|&a| remap[a as usize] != u32::MAX)
        .collect();
    let pomdp = Pomdp {
        states,
        actions,
        observations,
        discount: 1.0,
        transitions,
        observation_probs: vec![obs; n_actions],
        rewards: vec![vec![0.0; n_total]; n_actions],
        initial,
        labels: Labels {
            state: ex.labels,
            state_action: BTreeMap::new(),
        },
        terminal,
    };
    Ok(Built {
        pomdp,
        sink,
        deadlocks,
        counts,
        kept_actions,
        forced,
        choice_actions,
    })
}

/// Checks that states with one observation enable one action set, except
/// where Storm's one-choice rule applies; returns the states that take their
/// one choice under every action.
fn check_action_sets(ex: &Explicit, actions: &[String]) -> Result<Vec<bool>, ExplicitError> {
    let n = ex.choices.len();
    let mut reference: Vec<Option<usize>> = vec![None; ex.observation_names.len()];
    // Per observation: whether two of its states differ, and whether every
    // state of it has exactly one choice.
    let mut differ: Vec<Option<usize>> = vec![None; ex.observation_names.len()];
    let mut all_single = vec![true; ex.observation_names.len()];
    for (s, ch) in ex.choices.iter().enumerate() {
        if ch.is_empty() {
            continue;
        }
        let o = ex.observation_of[s] as usize;
        all_single[o] &= ch.len() == 1;
        match reference[o] {
            None => reference[o] = Some(s),
            Some(r) => {
                let same = ex.choices[r].len() == ch.len()
                    && ex.choices[r].iter().zip(ch).all(|(x, y)| x.0 == y.0);
                if !same && differ[o].is_none() {
                    differ[o] = Some(s);
                }
            }
        }
    }
    let mut forced = vec![false; n];
    for (o, d) in differ.iter().enumerate() {
        let Some(s) = *d else { continue };
        if all_single[o] {
            continue;
        }
        let r = reference[o].expect("a reference state");
        let names = |c: &Choices| -> Vec<String> {
            c.iter()
                .map(|(a, _)| actions[*a as usize].clone())
                .collect()
        };
        return Err(ExplicitError::InconsistentActions(Box::new(
            ActionConflict {
                observation: ex.observation_names[o].clone(),
                state: ex.state_names[r].clone(),
                actions: names(&ex.choices[r]),
                other_state: ex.state_names[s].clone(),
                other_actions: names(&ex.choices[s]),
            },
        )));
    }
    for (s, ch) in ex.choices.iter().enumerate() {
        let o = ex.observation_of[s] as usize;
        forced[s] = !ch.is_empty() && differ[o].is_some() && all_single[o];
    }
    Ok(forced)
}

/// `base`, or `base_1`, `base_2`, … if taken.
fn fresh_name(base: &str, taken: &[String]) -> String {
    let mut name = base.to_string();
    let mut k = 1;
    while taken.contains(&name) {
        name = format!("{base}_{k}");
        k += 1;
    }
    name
}

#[cfg(test)]
mod tests {
    use super::*;

    fn two_state(choices: Vec<Choices>, obs: Vec<u32>) -> Explicit {
        Explicit {
            state_names: vec!["a".into(), "b".into()],
            observation_of: obs,
            observation_names: vec!["x".into(), "y".into()],
            action_names: vec!["go".into(), "stay".into(), "never".into()],
            choices,
            labels: BTreeMap::new(),
            initial: vec![0],
        }
    }

    #[test]
    fn disabled_actions_go_to_the_sink_and_unused_ones_vanish() {
        let ex = two_state(
            vec![
                vec![(0, vec![(1, 1.0)]), (1, vec![(0, 1.0)])],
                vec![(1, vec![(1, 1.0)])],
            ],
            vec![0, 1],
        );
        let b = build(ex).unwrap();
        let p = &b.pomdp;
        assert_eq!(p.actions, vec!["go", "stay"]);
        assert_eq!(b.sink, Some(2));
        assert_eq!(p.transitions[0].row(1).cols, &[2]);
        assert_eq!(p.transitions[1].row(1).cols, &[1]);
        assert_eq!(p.observations, vec!["x", "y", "sink"]);
        assert_eq!(p.observation_probs[0].row(2).cols, &[2]);
        assert_eq!(p.labels.state[DISABLED_LABEL], vec![2]);
        assert_eq!(p.terminal, vec![2]);
    }

    #[test]
    fn same_observation_needs_same_actions() {
        let ex = two_state(
            vec![
                vec![(0, vec![(1, 1.0)]), (1, vec![(0, 1.0)])],
                vec![(1, vec![(1, 1.0)])],
            ],
            vec![0, 0],
        );
        match build(ex) {
            Err(ExplicitError::InconsistentActions(c)) => {
                assert_eq!(c.actions, vec!["go", "stay"]);
                assert_eq!(c.other_actions, vec!["stay"]);
            }
            other => panic!("expected an inconsistency, got {other:?}"),
        }
    }

    #[test]
    fn single_choice_states_of_one_observation_take_their_choice() {
        // Both states show one observation and enable one action each, not
        // the same: Storm accepts this, and so do we, without a sink.
        let ex = two_state(
            vec![vec![(0, vec![(1, 1.0)])], vec![(1, vec![(0, 1.0)])]],
            vec![0, 0],
        );
        let b = build(ex).unwrap();
        assert_eq!(b.sink, None);
        assert_eq!(b.pomdp.transitions[0].row(1).cols, &[0]);
        assert_eq!(b.pomdp.transitions[1].row(0).cols, &[1]);
        assert_eq!(
            b.counts,
            ChoiceCounts {
                states: 2,
                choices: 2,
                transitions: 2,
                observations: 2
            }
        );
    }

    #[test]
    fn deadlocks_loop_on_every_action() {
        let ex = two_state(vec![vec![(0, vec![(1, 1.0)])], vec![]], vec![0, 0]);
        let b = build(ex).unwrap();
        assert_eq!(b.sink, None);
        assert_eq!(b.deadlocks, vec![1]);
        assert_eq!(b.pomdp.transitions[0].row(1).cols, &[1]);
        assert_eq!(b.pomdp.terminal, vec![1]);
    }
}
