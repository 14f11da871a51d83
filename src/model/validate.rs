//! Model validation: the checks every [`Pomdp`] passes before a later stage
//! reads it.
//!
//! Loaders build a `Pomdp` and call [`validate`]; the product, the solvers and
//! the simulator then rely on its invariants (rows are distributions, indices
//! are in range) without checking again. Errors name what is wrong (action,
//! state, the offending sum); [`Warning`]s report what is suspicious but
//! usable. [`check_atoms`] compares a formula's atoms with the labels.
//! Cost: one pass over every stored probability, O(nnz).
//!
//! Tolerance: a row must sum to one within [`ROW_SUM_TOLERANCE`] (1e-9). The
//! alternative rejected, silently renormalising, would hide typos in
//! hand-written models.

use std::collections::HashSet;
use std::fmt;

use thiserror::Error;

use super::pomdp::Pomdp;
use super::sparse::SparseMatrix;

/// How far from one a transition, observation or initial-belief sum may be.
pub const ROW_SUM_TOLERANCE: f64 = 1e-9;

/// Which probability function a row belongs to.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum RowKind {
    /// `T(· | s, a)`.
    Transition,
    /// `O(· | s', a)`.
    Observation,
}

impl fmt::Display for RowKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            RowKind::Transition => "transition",
            RowKind::Observation => "observation",
        })
    }
}

/// Why a model is invalid.
#[derive(Clone, Debug, Error, PartialEq)]
pub enum ModelError {
    /// The model has no action.
    #[error("model has no action")]
    NoActions,
    /// The model has no state.
    #[error("model has no state")]
    NoStates,
    /// The model has no observation.
    #[error("model has no observation")]
    NoObservations,
    /// The discount is outside (0, 1].
    #[error("discount {discount} is outside (0, 1]")]
    Discount {
        /// The discount found.
        discount: f64,
    },
    /// A table has the wrong dimension.
    #[error("{what} has size {found}, expected {expected}")]
    Shape {
        /// What is mis-sized.
        what: String,
        /// The expected size.
        expected: usize,
        /// The size found.
        found: usize,
    },
    /// A row does not sum to one.
    #[error("{kind} row of action `{action}` at state `{state}` sums to {sum}, not 1")]
    RowSum {
        /// Transition or observation.
        kind: RowKind,
        /// The action's name.
        action: String,
        /// The state's name (`s` for transitions, `s'` for observations).
        state: String,
        /// The row's sum.
        sum: f64,
    },
    /// A probability outside [0, 1] (or not a number).
    #[error("{kind} probability {value} of action `{action}` at state `{state}`, column {column}, is outside [0, 1]")]
    Probability {
        /// Transition or observation.
        kind: RowKind,
        /// The action's name.
        action: String,
        /// The state's name.
        state: String,
        /// The column (next state or observation index).
        column: u32,
        /// The value.
        value: f64,
    },
    /// A reward that is not finite.
    #[error("reward of action `{action}` at state `{state}` is {value}, not finite")]
    Reward {
        /// The action's name.
        action: String,
        /// The state's name.
        state: String,
        /// The value.
        value: f64,
    },
    /// The initial belief does not sum to one.
    #[error("initial belief sums to {sum}, not 1")]
    InitialSum {
        /// The sum.
        sum: f64,
    },
    /// An initial-belief entry is out of range or not a probability.
    #[error("initial belief entry ({index}, {value}) is invalid")]
    InitialEntry {
        /// The state index.
        index: u32,
        /// The probability.
        value: f64,
    },
    /// A label, terminal or initial entry names a state index out of range.
    #[error("{what} refers to {kind} index {index}, but there are only {count}")]
    Index {
        /// Where the index was found (e.g. `label goal`).
        what: String,
        /// `state` or `action`.
        kind: &'static str,
        /// The index.
        index: u32,
        /// How many there are.
        count: usize,
    },
    /// Two states, actions or observations share a name.
    #[error("duplicate {kind} name `{name}`")]
    DuplicateName {
        /// `state`, `action` or `observation`.
        kind: &'static str,
        /// The name.
        name: String,
    },
}

/// Something suspicious about a model that does not prevent using it.
#[derive(Clone, Debug, PartialEq)]
pub enum Warning {
    /// A formula atom that no state (or state–action pair) carries.
    UnknownAtom {
        /// The atom.
        atom: String,
    },
    /// A label that holds nowhere.
    EmptyLabel {
        /// The label.
        label: String,
    },
    /// A state listed as terminal whose transitions leave it.
    TerminalNotAbsorbing {
        /// The state's name.
        state: String,
    },
}

impl fmt::Display for Warning {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Warning::UnknownAtom { atom } => {
                write!(f, "atom `{atom}` holds in no state of the model")
            }
            Warning::EmptyLabel { label } => write!(f, "label `{label}` holds nowhere"),
            Warning::TerminalNotAbsorbing { state } => {
                write!(f, "terminal state `{state}` is not absorbing")
            }
        }
    }
}

/// Checks every invariant of [`Pomdp`]; returns the warnings if it holds.
pub fn validate(m: &Pomdp) -> Result<Vec<Warning>, ModelError> {
    let (ns, na, no) = (m.n_states(), m.n_actions(), m.n_observations());
    if na == 0 {
        return Err(ModelError::NoActions);
    }
    if ns == 0 {
        return Err(ModelError::NoStates);
    }
    if no == 0 {
        return Err(ModelError::NoObservations);
    }
    if !(m.discount > 0.0 && m.discount <= 1.0) {
        return Err(ModelError::Discount {
            discount: m.discount,
        });
    }
    check_unique("state", &m.states)?;
    check_unique("action", &m.actions)?;
    check_unique("observation", &m.observations)?;
    shape("transition tables", na, m.transitions.len())?;
    shape("observation tables", na, m.observation_probs.len())?;
    shape("reward tables", na, m.rewards.len())?;
    for a in 0..na {
        let name = &m.actions[a];
        check_matrix(m, RowKind::Transition, a, &m.transitions[a], ns)?;
        check_matrix(m, RowKind::Observation, a, &m.observation_probs[a], no)?;
        shape(&format!("reward table of `{name}`"), ns, m.rewards[a].len())?;
        for (s, &r) in m.rewards[a].iter().enumerate() {
            if !r.is_finite() {
                return Err(ModelError::Reward {
                    action: name.clone(),
                    state: m.states[s].clone(),
                    value: r,
                });
            }
        }
    }
    let mut sum = 0.0;
    let mut last: Option<u32> = None;
    for &(i, p) in &m.initial {
        let ordered = last.is_none_or(|l| i > l);
        if (i as usize) >= ns || !(p > 0.0 && p <= 1.0) || !ordered {
            return Err(ModelError::InitialEntry { index: i, value: p });
        }
        last = Some(i);
        sum += p;
    }
    if (sum - 1.0).abs() > ROW_SUM_TOLERANCE {
        return Err(ModelError::InitialSum { sum });
    }
    let mut warnings = Vec::new();
    for (name, states) in &m.labels.state {
        for &s in states {
            index(&format!("label `{name}`"), "state", s, ns)?;
        }
        if states.is_empty() {
            warnings.push(Warning::EmptyLabel {
                label: name.clone(),
            });
        }
    }
    for (name, pairs) in &m.labels.state_action {
        for &(s, a) in pairs {
            index(&format!("label `{name}`"), "state", s, ns)?;
            index(&format!("label `{name}`"), "action", a, na)?;
        }
        if pairs.is_empty() {
            warnings.push(Warning::EmptyLabel {
                label: name.clone(),
            });
        }
    }
    for &t in &m.terminal {
        index("terminal states", "state", t, ns)?;
        let absorbing = m.transitions.iter().all(|tr| {
            let row = tr.row(t as usize);
            row.len() == 1 && row.cols[0] == t
        });
        if !absorbing {
            warnings.push(Warning::TerminalNotAbsorbing {
                state: m.states[t as usize].clone(),
            });
        }
    }
    Ok(warnings)
}

/// One warning per atom that is not a label of the model.
pub fn check_atoms(m: &Pomdp, atoms: &[String]) -> Vec<Warning> {
    atoms
        .iter()
        .filter(|a| !m.labels.contains(a))
        .map(|a| Warning::UnknownAtom { atom: a.clone() })
        .collect()
}

fn shape(what: &str, expected: usize, found: usize) -> Result<(), ModelError> {
    if expected == found {
        Ok(())
    } else {
        Err(ModelError::Shape {
            what: what.to_string(),
            expected,
            found,
        })
    }
}

fn index(what: &str, kind: &'static str, i: u32, count: usize) -> Result<(), ModelError> {
    if (i as usize) < count {
        Ok(())
    } else {
        Err(ModelError::Index {
            what: what.to_string(),
            kind,
            index: i,
            count,
        })
    }
}

fn check_unique(kind: &'static str, names: &[String]) -> Result<(), ModelError> {
    let mut seen = HashSet::with_capacity(names.len());
    for n in names {
        if !seen.insert(n.as_str()) {
            return Err(ModelError::DuplicateName {
                kind,
                name: n.clone(),
            });
        }
    }
    Ok(())
}

fn check_matrix(
    m: &Pomdp,
    kind: RowKind,
    a: usize,
    mat: &SparseMatrix,
    n_cols: usize,
) -> Result<(), ModelError> {
    let action = &m.actions[a];
    shape(
        &format!("{kind} table of `{action}` (rows)"),
        m.n_states(),
        mat.n_rows(),
    )?;
    shape(
        &format!("{kind} table of `{action}` (columns)"),
        n_cols,
        mat.n_cols(),
    )?;
    for (s, row) in mat.rows().enumerate() {
        let mut sum = 0.0;
        for (c, p) in row.iter() {
            if (c as usize) >= n_cols || !(0.0..=1.0).contains(&p) {
                return Err(ModelError::Probability {
                    kind,
                    action: action.clone(),
                    state: m.states[s].clone(),
                    column: c,
                    value: p,
                });
            }
            sum += p;
        }
        if (sum - 1.0).abs() > ROW_SUM_TOLERANCE {
            return Err(ModelError::RowSum {
                kind,
                action: action.clone(),
                state: m.states[s].clone(),
                sum,
            });
        }
    }
    Ok(())
}
