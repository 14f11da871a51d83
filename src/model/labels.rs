//! Labels for models whose format has none (`.pomdp`): a JSON sidecar file
//! (`--labels FILE`) and a repeatable flag `--label NAME=state,state,…`.
//!
//! Sidecar format (documented in `docs/model-format.md`):
//! `{"state": {"goal": ["s3", 4]}, "state_action": {"p": [["s1", "act"]]}}`;
//! a state or action is given by its name or by its index. [`apply`]
//! resolves names (a name wins over an index when a state is literally
//! named `"4"`, as in count-declared `.pomdp` files) and adds the labels to
//! the model; an unknown name is an error naming it. Cost: O(labels) after an
//! O(|S|) name index.

use std::collections::{BTreeMap, HashMap};

use serde::Deserialize;
use thiserror::Error;

use super::pomdp::Pomdp;

/// A state or action, by name or index.
#[derive(Clone, Debug, PartialEq, Eq, Deserialize)]
#[serde(untagged)]
pub enum ItemRef {
    /// By index.
    Index(u32),
    /// By name.
    Name(String),
}

/// Labels still naming their states: the parsed sidecar or flags.
#[derive(Clone, Debug, Default, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LabelSpec {
    /// Proposition → states.
    #[serde(default)]
    pub state: BTreeMap<String, Vec<ItemRef>>,
    /// Proposition → `(state, action)` pairs.
    #[serde(default)]
    pub state_action: BTreeMap<String, Vec<(ItemRef, ItemRef)>>,
}

/// Why labels could not be read or applied.
#[derive(Clone, Debug, Error, PartialEq)]
pub enum LabelError {
    /// The sidecar is not valid JSON of the expected shape.
    #[error("labels file, line {line}, column {column}: {message}")]
    Syntax {
        /// 1-based line.
        line: usize,
        /// 1-based column.
        column: usize,
        /// serde_json's message.
        message: String,
    },
    /// A `--label` flag not of the form `NAME=state,…`.
    #[error("label flag `{flag}` is not NAME=state,state,…")]
    Flag {
        /// The flag's value.
        flag: String,
    },
    /// A state or action the model does not have.
    #[error("label `{label}`: unknown {kind} `{item}`")]
    Unknown {
        /// The label.
        label: String,
        /// `state` or `action`.
        kind: &'static str,
        /// The name or index as given.
        item: String,
    },
}

/// Parses a JSON label sidecar.
pub fn parse_sidecar(json_text: &str) -> Result<LabelSpec, LabelError> {
    serde_json::from_str(json_text).map_err(|e| LabelError::Syntax {
        line: e.line(),
        column: e.column(),
        message: e.to_string(),
    })
}

/// Parses one `--label NAME=state,state,…` flag into a state label.
pub fn parse_flag(flag: &str) -> Result<LabelSpec, LabelError> {
    let bad = || LabelError::Flag { flag: flag.into() };
    let (name, states) = flag.split_once('=').ok_or_else(bad)?;
    let name = name.trim();
    if name.is_empty() {
        return Err(bad());
    }
    let refs: Vec<ItemRef> = states
        .split(',')
        .map(str::trim)
        .filter(|s| !s.is_empty())
        .map(|s| ItemRef::Name(s.to_string()))
        .collect();
    let mut spec = LabelSpec::default();
    spec.state.insert(name.to_string(), refs);
    Ok(spec)
}

fn resolve(
    index: &HashMap<&str, u32>,
    count: usize,
    r: &ItemRef,
    label: &str,
    kind: &'static str,
) -> Result<u32, LabelError> {
    let unknown = |item: String| LabelError::Unknown {
        label: label.into(),
        kind,
        item,
    };
    match r {
        ItemRef::Index(i) if (*i as usize) < count => Ok(*i),
        ItemRef::Index(i) => Err(unknown(i.to_string())),
        ItemRef::Name(n) => match index.get(n.as_str()) {
            Some(&i) => Ok(i),
            None => match n.parse::<u32>() {
                Ok(i) if (i as usize) < count => Ok(i),
                _ => Err(unknown(n.clone())),
            },
        },
    }
}

/// Adds the labels of `spec` to `m` (a proposition already present gets the
/// union).
pub fn apply(m: &mut Pomdp, spec: &LabelSpec) -> Result<(), LabelError> {
    let states: HashMap<&str, u32> = m
        .states
        .iter()
        .enumerate()
        .map(|(i, s)| (s.as_str(), i as u32))
        .collect();
    let actions: HashMap<&str, u32> = m
        .actions
        .iter()
        .enumerate()
        .map(|(i, s)| (s.as_str(), i as u32))
        .collect();
    let (ns, na) = (m.n_states(), m.n_actions());
    let mut new_state = Vec::new();
    for (label, refs) in &spec.state {
        let mut v = Vec::with_capacity(refs.len());
        for r in refs {
            v.push(resolve(&states, ns, r, label, "state")?);
        }
        new_state.push((label.clone(), v));
    }
    let mut new_sa = Vec::new();
    for (label, refs) in &spec.state_action {
        let mut v = Vec::with_capacity(refs.len());
        for (s, a) in refs {
            v.push((
                resolve(&states, ns, s, label, "state")?,
                resolve(&actions, na, a, label, "action")?,
            ));
        }
        new_sa.push((label.clone(), v));
    }
    for (label, v) in new_state {
        let e = m.labels.state.entry(label).or_default();
        e.extend(v);
        e.sort_unstable();
        e.dedup();
    }
    for (label, v) in new_sa {
        let e = m.labels.state_action.entry(label).or_default();
        e.extend(v);
        e.sort_unstable();
        e.dedup();
    }
    Ok(())
}
