//! Storm's explicit DRN format (`.drn`) for POMDPs, read into the same
//! [`PrismModel`] as PRISM files.
//!
//! **Where it fits.** A front end of the `model` layer, beside
//! [`crate::model::prism`]: `model::load` calls [`parse`] for `.drn` files.
//! Storm exports every model it builds in this format (`--exportbuild
//! model.drn`), so it is the lingua franca of the POMDP benchmark sets.
//!
//! **The format.** Header sections `@type: POMDP`, `@value_type`,
//! `@parameters` (must be empty: parametric models are not supported),
//! `@reward_models`, `@nr_states`, `@nr_choices`, then `@model` and the states:
//! `state ID [rewards] {OBS} labels…` (the rewards and the observation in
//! either order; labels separated by spaces, optionally quoted; `init` marks
//! the initial state), `action NAME [rewards]`, and `TARGET : PROBABILITY`
//! lines (decimals or fractions `a/b`). `//` starts a comment line.
//!
//! **Semantics**, answered as for PRISM files: actions are named per state
//! and the POMDP's action set is the union of the names (Storm's own exports
//! name choices by their local index `0, 1, …`, which gives the usual
//! "i-th enabled action" meaning); only states reachable from the initial
//! state are kept, in file order; an action a state does not list leads to
//! the rejecting sink, and states with one observation must list the same
//! actions (see [`crate::model::prism::explicit`]). Reward values are
//! checked to be numbers and then dropped: Pomcheck reads reachability
//! objectives, and the POMDP gets zero rewards. The `init` label is the
//! initial-state marker, not a label of the POMDP (as in PRISM files, where
//! `"init"` is built in; `props` knows it).
//!
//! **Cost.** One pass over the lines, then one breadth-first search; the
//! declared `@nr_states` is checked against the state limit before anything
//! is allocated for it.

use std::collections::{BTreeMap, HashMap};

use thiserror::Error;

use super::prism::explicit::{self, Choices, Explicit, ExplicitError};
use super::prism::{ActionConflict, PrismConfig, PrismModel, DISABLED_LABEL};

/// An error reading a DRN file, at a 1-based line and column.
#[derive(Clone, Debug, Error, PartialEq)]
#[error("line {line}, column {column}: {kind}")]
pub struct DrnError {
    /// The line, from 1.
    pub line: usize,
    /// The column, from 1.
    pub column: usize,
    /// What went wrong.
    pub kind: DrnErrorKind,
}

/// What went wrong reading a DRN file.
#[derive(Clone, Debug, Error, PartialEq)]
pub enum DrnErrorKind {
    /// A construct outside what is supported.
    #[error("not supported yet: {0}")]
    NotSupported(String),
    /// A syntax error.
    #[error("expected {expected}, found `{found}`")]
    Expected {
        /// What the format allows here.
        expected: String,
        /// What the line has.
        found: String,
    },
    /// A header section given twice, or missing before `@model`.
    #[error("header: {0}")]
    Header(String),
    /// State ids must be dense and ordered from 0.
    #[error("expected state {expected}, found state {found}")]
    StateOrder {
        /// The next id.
        expected: usize,
        /// The id in the file.
        found: usize,
    },
    /// A transition to a state that does not exist.
    #[error("target state {target} does not exist (the model has {n_states} states)")]
    BadTarget {
        /// The target.
        target: usize,
        /// `@nr_states`.
        n_states: usize,
    },
    /// A probability outside `[0, 1]` or not finite.
    #[error("probability {0} is not in [0, 1]")]
    BadProbability(f64),
    /// An action's probabilities do not sum to one.
    #[error("probabilities of action `{action}` of state {state} sum to {sum}, not 1")]
    ProbabilitySum {
        /// The action.
        action: String,
        /// The state.
        state: usize,
        /// The sum.
        sum: f64,
    },
    /// One state lists an action twice.
    #[error("state {state} lists action `{action}` twice")]
    DuplicateAction {
        /// The state.
        state: usize,
        /// The action.
        action: String,
    },
    /// A transition line outside an action, or an action outside a state.
    #[error("{0}")]
    Misplaced(String),
    /// The counts do not match the header.
    #[error("{what}: the header declares {declared}, the file has {found}")]
    Count {
        /// `states` or `choices`.
        what: String,
        /// The declared number.
        declared: usize,
        /// The number found.
        found: usize,
    },
    /// No state is labelled `init`.
    #[error("no state is labelled init")]
    NoInitialState,
    /// Two states with one observation enable different action sets.
    #[error("{0}")]
    InconsistentActions(Box<ActionConflict>),
    /// More states than [`PrismConfig::max_states`].
    #[error("{n_states} states exceed the configured limit of {limit}")]
    TooManyStates {
        /// The declared number of states.
        n_states: usize,
        /// The limit.
        limit: usize,
    },
    /// More transitions than [`PrismConfig::max_transitions`].
    #[error("more than {limit} transitions (the configured limit)")]
    TooManyTransitions {
        /// The limit.
        limit: usize,
    },
    /// A label named like the sink's reserved label.
    #[error("the label name `{DISABLED_LABEL}` is reserved")]
    ReservedLabel,
}

fn err(line: usize, column: usize, kind: DrnErrorKind) -> DrnError {
    DrnError { line, column, kind }
}

/// Reads a DRN POMDP with the default [`PrismConfig`] limits.
pub fn parse(text: &str) -> Result<PrismModel, DrnError> {
    parse_with(text, &PrismConfig::default())
}

/// One state as written in the file.
#[derive(Default)]
struct RawState {
    observation: i64,
    labels: Vec<String>,
    /// `(action name index, entries)`.
    choices: Vec<(u32, Vec<(u32, f64)>)>,
}

/// Reads a DRN POMDP.
pub fn parse_with(text: &str, config: &PrismConfig) -> Result<PrismModel, DrnError> {
    let lines: Vec<&str> = text.lines().collect();
    let mut i = 0usize;
    let mut header = Header::default();
    let mut model_line = None;
    while i < lines.len() {
        let raw = lines[i];
        let line = raw.trim();
        let ln = i + 1;
        i += 1;
        if line.is_empty() || line.starts_with("//") {
            continue;
        }
        let col = raw.len() - raw.trim_start().len() + 1;
        if let Some(t) = line.strip_prefix("@type:") {
            once(&mut header.seen_type, ln, "@type")?;
            let t = t.trim();
            if t != "POMDP" {
                return Err(err(
                    ln,
                    col,
                    DrnErrorKind::NotSupported(format!("model type `{t}` (only POMDP)")),
                ));
            }
        } else if let Some(t) = line.strip_prefix("@value_type:") {
            let t = t.trim();
            if t != "double" {
                return Err(err(
                    ln,
                    col,
                    DrnErrorKind::NotSupported(format!("value type `{t}` (only double)")),
                ));
            }
        } else if line == "@parameters" {
            if i < lines.len() && !lines[i].trim().starts_with('@') {
                let params = lines[i].trim();
                if !params.is_empty() {
                    return Err(err(
                        i + 1,
                        1,
                        DrnErrorKind::NotSupported("parametric models".into()),
                    ));
                }
                i += 1;
            }
        } else if line == "@placeholders" {
            return Err(err(
                ln,
                col,
                DrnErrorKind::NotSupported("placeholders".into()),
            ));
        } else if line == "@reward_models" {
            if i < lines.len() && !lines[i].trim().starts_with('@') {
                i += 1;
            }
        } else if line == "@nr_states" {
            header.n_states = Some(header_number(
                &lines,
                &mut i,
                header.n_states,
                "@nr_states",
            )?);
        } else if line == "@nr_choices" {
            header.n_choices = Some(header_number(
                &lines,
                &mut i,
                header.n_choices,
                "@nr_choices",
            )?);
        } else if line == "@model" {
            model_line = Some(ln);
            break;
        } else {
            return Err(err(
                ln,
                col,
                DrnErrorKind::Expected {
                    expected: "a header section (`@type:`, `@nr_states`, …, `@model`)".into(),
                    found: line.to_string(),
                },
            ));
        }
    }
    let Some(model_line) = model_line else {
        return Err(err(
            lines.len().max(1),
            1,
            DrnErrorKind::Header("no @model section".into()),
        ));
    };
    if !header.seen_type {
        return Err(err(
            model_line,
            1,
            DrnErrorKind::Header("@type must come before @model".into()),
        ));
    }
    let Some(n_states) = header.n_states else {
        return Err(err(
            model_line,
            1,
            DrnErrorKind::Header("@nr_states must come before @model".into()),
        ));
    };
    if n_states > config.max_states {
        return Err(err(
            model_line,
            1,
            DrnErrorKind::TooManyStates {
                n_states,
                limit: config.max_states,
            },
        ));
    }

    // The states.
    let mut states: Vec<RawState> = Vec::with_capacity(n_states);
    let mut action_names: Vec<String> = Vec::new();
    let mut action_ids: HashMap<String, u32> = HashMap::new();
    let mut initial: Option<usize> = None;
    let mut n_entries = 0usize;
    let mut n_choices = 0usize;
    // The action being read: (state, its line, name).
    let mut open: Option<(usize, String)> = None;
    let close =
        |states: &mut Vec<RawState>, open: &mut Option<(usize, String)>| -> Result<(), DrnError> {
            if let Some((ln, name)) = open.take() {
                let s = states.len() - 1;
                let entries = &mut states[s].choices.last_mut().expect("an open action").1;
                let sum: f64 = entries.iter().map(|e| e.1).sum();
                if (sum - 1.0).abs() > config.probability_tolerance {
                    return Err(err(
                        ln,
                        1,
                        DrnErrorKind::ProbabilitySum {
                            action: name,
                            state: s,
                            sum,
                        },
                    ));
                }
                if sum != 1.0 {
                    for e in entries.iter_mut() {
                        e.1 /= sum;
                    }
                }
            }
            Ok(())
        };
    while i < lines.len() {
        let raw = lines[i];
        let ln = i + 1;
        i += 1;
        let line = raw.trim();
        if line.is_empty() || line.starts_with("//") {
            continue;
        }
        let col = raw.len() - raw.trim_start().len() + 1;
        if let Some(rest) = line.strip_prefix("state ") {
            close(&mut states, &mut open)?;
            let (id_text, mut rest) = split_word(rest);
            let id: usize = id_text.parse().map_err(|_| {
                err(
                    ln,
                    col + 6,
                    DrnErrorKind::Expected {
                        expected: "a state id".into(),
                        found: id_text.into(),
                    },
                )
            })?;
            if id != states.len() {
                return Err(err(
                    ln,
                    col + 6,
                    DrnErrorKind::StateOrder {
                        expected: states.len(),
                        found: id,
                    },
                ));
            }
            if id >= n_states {
                return Err(err(
                    ln,
                    col,
                    DrnErrorKind::Count {
                        what: "states".into(),
                        declared: n_states,
                        found: id + 1,
                    },
                ));
            }
            let mut st = RawState::default();
            let mut observation = None;
            loop {
                rest = rest.trim_start();
                let at = col + (line.len() - rest.len());
                if let Some(r) = rest.strip_prefix('[') {
                    let end = r.find(']').ok_or_else(|| {
                        err(
                            ln,
                            at,
                            DrnErrorKind::Expected {
                                expected: "`]` closing the rewards".into(),
                                found: rest.into(),
                            },
                        )
                    })?;
                    check_rewards(&r[..end], ln, at)?;
                    rest = &r[end + 1..];
                } else if let Some(r) = rest.strip_prefix('{') {
                    let end = r.find('}').ok_or_else(|| {
                        err(
                            ln,
                            at,
                            DrnErrorKind::Expected {
                                expected: "`}` closing the observation".into(),
                                found: rest.into(),
                            },
                        )
                    })?;
                    let o: i64 = r[..end].trim().parse().map_err(|_| {
                        err(
                            ln,
                            at,
                            DrnErrorKind::Expected {
                                expected: "an integer observation".into(),
                                found: r[..end].into(),
                            },
                        )
                    })?;
                    observation = Some(o);
                    rest = &r[end + 1..];
                } else if rest.starts_with('!') {
                    return Err(err(
                        ln,
                        at,
                        DrnErrorKind::NotSupported("exit rates (continuous time)".into()),
                    ));
                } else {
                    break;
                }
            }
            let Some(o) = observation else {
                return Err(err(
                    ln,
                    col,
                    DrnErrorKind::Expected {
                        expected: "an observation `{…}` for the state".into(),
                        found: line.into(),
                    },
                ));
            };
            st.observation = o;
            for label in split_labels(rest) {
                if label == "init" {
                    if initial.is_some() {
                        return Err(err(
                            ln,
                            col,
                            DrnErrorKind::NotSupported("several initial states".into()),
                        ));
                    }
                    initial = Some(id);
                } else if label == DISABLED_LABEL {
                    return Err(err(ln, col, DrnErrorKind::ReservedLabel));
                } else if !st.labels.contains(&label) {
                    st.labels.push(label);
                }
            }
            states.push(st);
        } else if let Some(rest) = line.strip_prefix("action ") {
            close(&mut states, &mut open)?;
            let Some(st) = states.last_mut() else {
                return Err(err(
                    ln,
                    col,
                    DrnErrorKind::Misplaced("an action before the first state".into()),
                ));
            };
            let (name, rest) = split_word(rest);
            let rest = rest.trim_start();
            if let Some(r) = rest.strip_prefix('[') {
                let end = r.find(']').ok_or_else(|| {
                    err(
                        ln,
                        col,
                        DrnErrorKind::Expected {
                            expected: "`]` closing the rewards".into(),
                            found: rest.into(),
                        },
                    )
                })?;
                check_rewards(&r[..end], ln, col)?;
            }
            let next = action_names.len() as u32;
            let a = *action_ids.entry(name.to_string()).or_insert_with(|| {
                action_names.push(name.to_string());
                next
            });
            if st.choices.iter().any(|(b, _)| *b == a) {
                return Err(err(
                    ln,
                    col + 7,
                    DrnErrorKind::DuplicateAction {
                        state: states.len() - 1,
                        action: name.into(),
                    },
                ));
            }
            st.choices.push((a, Vec::new()));
            n_choices += 1;
            open = Some((ln, name.to_string()));
        } else {
            let Some(colon) = line.find(':') else {
                return Err(err(
                    ln,
                    col,
                    DrnErrorKind::Expected {
                        expected: "`state`, `action` or `TARGET : PROBABILITY`".into(),
                        found: line.into(),
                    },
                ));
            };
            if open.is_none() {
                return Err(err(
                    ln,
                    col,
                    DrnErrorKind::Misplaced("a transition outside an action".into()),
                ));
            }
            let target_text = line[..colon].trim();
            let target: usize = target_text.parse().map_err(|_| {
                err(
                    ln,
                    col,
                    DrnErrorKind::Expected {
                        expected: "a target state id".into(),
                        found: target_text.into(),
                    },
                )
            })?;
            if target >= n_states {
                return Err(err(ln, col, DrnErrorKind::BadTarget { target, n_states }));
            }
            let p_text = line[colon + 1..].trim();
            let p_col =
                col + colon + 1 + (line[colon + 1..].len() - line[colon + 1..].trim_start().len());
            let p = probability(p_text).ok_or_else(|| {
                err(
                    ln,
                    p_col,
                    DrnErrorKind::Expected {
                        expected: "a probability".into(),
                        found: p_text.into(),
                    },
                )
            })?;
            if !(p.is_finite() && (0.0..=1.0 + config.probability_tolerance).contains(&p)) {
                return Err(err(ln, p_col, DrnErrorKind::BadProbability(p)));
            }
            n_entries += 1;
            if n_entries > config.max_transitions {
                return Err(err(
                    ln,
                    col,
                    DrnErrorKind::TooManyTransitions {
                        limit: config.max_transitions,
                    },
                ));
            }
            let st = states.last_mut().expect("an open action has a state");
            if p > 0.0 {
                st.choices
                    .last_mut()
                    .expect("an open action")
                    .1
                    .push((target as u32, p));
            }
        }
    }
    close(&mut states, &mut open)?;
    let end = lines.len().max(1);
    if states.len() != n_states {
        return Err(err(
            end,
            1,
            DrnErrorKind::Count {
                what: "states".into(),
                declared: n_states,
                found: states.len(),
            },
        ));
    }
    if let Some(declared) = header.n_choices {
        if declared != n_choices {
            return Err(err(
                end,
                1,
                DrnErrorKind::Count {
                    what: "choices".into(),
                    declared,
                    found: n_choices,
                },
            ));
        }
    }
    let Some(initial) = initial else {
        return Err(err(model_line, 1, DrnErrorKind::NoInitialState));
    };
    let ex = reachable_part(&states, action_names, initial);
    let built = explicit::build(ex).map_err(|e| match e {
        ExplicitError::InconsistentActions(c) => {
            err(model_line, 1, DrnErrorKind::InconsistentActions(c))
        }
        ExplicitError::ReservedLabel => err(model_line, 1, DrnErrorKind::ReservedLabel),
    })?;
    let n = built.pomdp.n_states();
    Ok(PrismModel {
        pomdp: built.pomdp,
        valuations: vec![Vec::new(); n],
        sink: built.sink,
        deadlocks: built.deadlocks,
        enabled: built.choice_actions,
        counts: Some(built.counts),
        ..PrismModel::default()
    })
}

#[derive(Default)]
struct Header {
    seen_type: bool,
    n_states: Option<usize>,
    n_choices: Option<usize>,
}

fn once(seen: &mut bool, ln: usize, what: &str) -> Result<(), DrnError> {
    if *seen {
        return Err(err(
            ln,
            1,
            DrnErrorKind::Header(format!("{what} given twice")),
        ));
    }
    *seen = true;
    Ok(())
}

fn header_number(
    lines: &[&str],
    i: &mut usize,
    prev: Option<usize>,
    what: &str,
) -> Result<usize, DrnError> {
    if prev.is_some() {
        return Err(err(
            *i,
            1,
            DrnErrorKind::Header(format!("{what} given twice")),
        ));
    }
    let ln = *i + 1;
    let text = lines.get(*i).map(|l| l.trim()).unwrap_or("");
    *i += 1;
    text.parse().map_err(|_| {
        err(
            ln,
            1,
            DrnErrorKind::Expected {
                expected: format!("a number after {what}"),
                found: text.into(),
            },
        )
    })
}

fn split_word(s: &str) -> (&str, &str) {
    let s = s.trim_start();
    match s.find(char::is_whitespace) {
        Some(k) => (&s[..k], &s[k..]),
        None => (s, ""),
    }
}

/// Labels separated by whitespace, each optionally in double quotes.
fn split_labels(s: &str) -> Vec<String> {
    let mut out = Vec::new();
    let mut rest = s.trim_start();
    while !rest.is_empty() {
        if let Some(r) = rest.strip_prefix('"') {
            match r.find('"') {
                Some(k) => {
                    out.push(r[..k].to_string());
                    rest = r[k + 1..].trim_start();
                }
                None => {
                    out.push(r.to_string());
                    rest = "";
                }
            }
        } else {
            let (w, r) = split_word(rest);
            out.push(w.to_string());
            rest = r.trim_start();
        }
    }
    out
}

/// A decimal or a fraction `a/b`.
fn probability(s: &str) -> Option<f64> {
    match s.split_once('/') {
        Some((a, b)) => {
            let (a, b) = (a.trim().parse::<f64>().ok()?, b.trim().parse::<f64>().ok()?);
            (b != 0.0).then(|| a / b)
        }
        None => s.parse::<f64>().ok(),
    }
}

fn check_rewards(s: &str, ln: usize, col: usize) -> Result<(), DrnError> {
    for r in s.split(',') {
        if probability(r.trim()).is_none() {
            return Err(err(
                ln,
                col,
                DrnErrorKind::Expected {
                    expected: "a reward value".into(),
                    found: r.trim().into(),
                },
            ));
        }
    }
    Ok(())
}

/// The states reachable from `initial`, in file order, as an [`Explicit`].
fn reachable_part(states: &[RawState], action_names: Vec<String>, initial: usize) -> Explicit {
    let mut seen = vec![false; states.len()];
    let mut stack = vec![initial];
    seen[initial] = true;
    while let Some(s) = stack.pop() {
        for (_, entries) in &states[s].choices {
            for &(t, _) in entries {
                if !seen[t as usize] {
                    seen[t as usize] = true;
                    stack.push(t as usize);
                }
            }
        }
    }
    let mut new_id = vec![u32::MAX; states.len()];
    let mut k = 0u32;
    for (s, on) in seen.iter().enumerate() {
        if *on {
            new_id[s] = k;
            k += 1;
        }
    }
    let mut ex = Explicit {
        action_names,
        initial: vec![new_id[initial]],
        ..Explicit::default()
    };
    let mut obs_ids: HashMap<i64, u32> = HashMap::new();
    let mut labels: BTreeMap<String, Vec<u32>> = BTreeMap::new();
    for (s, st) in states.iter().enumerate() {
        if !seen[s] {
            for l in &st.labels {
                labels.entry(l.clone()).or_default();
            }
            continue;
        }
        let id = new_id[s];
        ex.state_names.push(format!("s{s}"));
        let next = obs_ids.len() as u32;
        let o = *obs_ids.entry(st.observation).or_insert_with(|| {
            ex.observation_names.push(format!("o{}", st.observation));
            next
        });
        ex.observation_of.push(o);
        for l in &st.labels {
            labels.entry(l.clone()).or_default().push(id);
        }
        let mut choices: Choices = st
            .choices
            .iter()
            .map(|(a, entries)| {
                (
                    *a,
                    entries
                        .iter()
                        .map(|&(t, p)| (new_id[t as usize], p))
                        .collect(),
                )
            })
            .collect();
        choices.sort_by_key(|(a, _)| *a);
        ex.choices.push(choices);
    }
    ex.labels = labels;
    ex
}

#[cfg(test)]
mod tests {
    use super::*;

    const SMALL: &str = "// test\n@type: POMDP\n@parameters\n\n@reward_models\n\n@nr_states\n3\n@nr_choices\n4\n@model\n\
state 0 {0} init\n\taction go\n\t\t1 : 1/4\n\t\t2 : 0.75\n\taction stay\n\t\t0 : 1\n\
state 1 {1} \"goal\" done\n\taction go\n\t\t1 : 1\n\
state 2 [3] {1}\n\taction go\n\t\t2 : 1\n";

    #[test]
    fn reads_a_small_pomdp() {
        let m = parse(SMALL).unwrap();
        let p = &m.pomdp;
        assert_eq!(p.actions, vec!["go", "stay"]);
        assert_eq!(p.n_states(), 4, "three states and the sink");
        assert_eq!(p.transitions[0].row(0).vals, &[0.25, 0.75]);
        assert_eq!(p.transitions[1].row(1).cols, &[3]);
        assert_eq!(p.labels.state["goal"], vec![1]);
        assert_eq!(p.labels.state["done"], vec![1]);
        assert!(!p.labels.state.contains_key("init"));
        assert_eq!(p.observations, vec!["o0", "o1", "sink"]);
    }

    #[test]
    fn counts_must_match() {
        let bad = SMALL.replace("@nr_choices\n4", "@nr_choices\n5");
        let e = parse(&bad).unwrap_err();
        assert!(
            matches!(
                e.kind,
                DrnErrorKind::Count {
                    declared: 5,
                    found: 4,
                    ..
                }
            ),
            "{e}"
        );
    }
}
