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
//! **Deadlocks.** A state enabling no action at all gets a self-loop on every
//! action, as PRISM and Storm add one; it is exempt from the action-set check
//! (every action does the same thing there) and listed as terminal.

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
    pub initial: u32,
}

/// The result of [`build`].
#[derive(Clone, Debug)]
pub(crate) struct Built {
    pub pomdp: Pomdp,
    pub sink: Option<u32>,
    pub deadlocks: Vec<u32>,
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
    check_action_sets(&ex, &actions)?;
    let needs_sink = ex
        .choices
        .iter()
        .any(|ch| !ch.is_empty() && ch.len() < n_actions);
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
    let pomdp = Pomdp {
        states,
        actions,
        observations,
        discount: 1.0,
        transitions,
        observation_probs: vec![obs; n_actions],
        rewards: vec![vec![0.0; n_total]; n_actions],
        initial: vec![(ex.initial, 1.0)],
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
    })
}

fn check_action_sets(ex: &Explicit, actions: &[String]) -> Result<(), ExplicitError> {
    let mut reference: Vec<Option<usize>> = vec![None; ex.observation_names.len()];
    for (s, ch) in ex.choices.iter().enumerate() {
        if ch.is_empty() {
            continue;
        }
        let o = ex.observation_of[s] as usize;
        match reference[o] {
            None => reference[o] = Some(s),
            Some(r) => {
                let same = ex.choices[r].len() == ch.len()
                    && ex.choices[r].iter().zip(ch).all(|(x, y)| x.0 == y.0);
                if !same {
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
                            other_actions: names(ch),
                        },
                    )));
                }
            }
        }
    }
    Ok(())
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
            initial: 0,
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
            vec![vec![(0, vec![(1, 1.0)])], vec![(1, vec![(1, 1.0)])]],
            vec![0, 0],
        );
        match build(ex) {
            Err(ExplicitError::InconsistentActions(c)) => {
                assert_eq!(c.actions, vec!["go"]);
                assert_eq!(c.other_actions, vec!["stay"]);
            }
            other => panic!("expected an inconsistency, got {other:?}"),
        }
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
