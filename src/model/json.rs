//! Pomcheck's JSON model format (documented in `docs/model-format.md`).
//!
//! A compact, sparse, human-readable serialisation of [`Pomdp`]: names,
//! discount, the initial belief as `[state, p]` pairs, one line per
//! transition or observation row (`[[column, p], …]`), sparse rewards, labels
//! by state index, terminal states. The writer lays rows out one per line so
//! that a 201-state RockSample stays readable; the parser is serde with
//! private structs (errors carry serde_json's line and column), followed by
//! a shape check that names the offending field. Floats are written in
//! shortest round-trip form and read with serde_json's `float_roundtrip`, so
//! write → parse is exact.
//!
//! Where it fits: a loader behind [`crate::model::load::load_model`] and the
//! format the shipped `models/*.json` use. Cost: O(text). The alternative
//! rejected, dense JSON matrices, is 12545² numbers for RockSample \[7,7\].

use std::collections::BTreeMap;
use std::fmt::Write as _;

use serde::Deserialize;
use thiserror::Error;

use super::memory::{MemoryError, MemoryLimit, ModelShape};
use super::pomdp::{Labels, Pomdp};
use super::sparse::SparseMatrix;

/// The value of the `format` field.
pub const FORMAT: &str = "pomcheck-pomdp/1";

/// Why a JSON model was refused.
#[derive(Debug, Error)]
pub enum JsonError {
    /// Not JSON, or not the expected structure.
    #[error("line {line}, column {column}: {message}")]
    Syntax {
        /// 1-based line.
        line: usize,
        /// 1-based column.
        column: usize,
        /// serde_json's message (names the field).
        message: String,
    },
    /// Well-formed JSON whose content does not fit the model's sizes.
    #[error("field `{field}`: {message}")]
    Field {
        /// The field path (`transitions.up[3]`).
        field: String,
        /// What is wrong.
        message: String,
    },
    /// The model would exceed the memory limit.
    #[error(transparent)]
    Memory(#[from] MemoryError),
}

type SparseRow = Vec<(u32, f64)>;

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct File {
    #[serde(default)]
    format: Option<String>,
    discount: f64,
    states: Vec<String>,
    actions: Vec<String>,
    observations: Vec<String>,
    initial: SparseRow,
    #[serde(default)]
    terminal: Vec<u32>,
    #[serde(default)]
    labels: FileLabels,
    transitions: BTreeMap<String, Vec<SparseRow>>,
    observation_probs: BTreeMap<String, Vec<SparseRow>>,
    #[serde(default)]
    rewards: BTreeMap<String, SparseRow>,
}

#[derive(Default, Deserialize)]
#[serde(deny_unknown_fields)]
struct FileLabels {
    #[serde(default)]
    state: BTreeMap<String, Vec<u32>>,
    #[serde(default)]
    state_action: BTreeMap<String, Vec<(u32, u32)>>,
}

fn field(field: impl Into<String>, message: impl Into<String>) -> JsonError {
    JsonError::Field {
        field: field.into(),
        message: message.into(),
    }
}

/// Parses a JSON model with the default memory limit.
pub fn parse(text: &str) -> Result<Pomdp, JsonError> {
    parse_with(text, MemoryLimit::default())
}

/// Parses a JSON model.
pub fn parse_with(text: &str, limit: MemoryLimit) -> Result<Pomdp, JsonError> {
    let f: File = serde_json::from_str(text).map_err(|e| JsonError::Syntax {
        line: e.line(),
        column: e.column(),
        message: e.to_string(),
    })?;
    if let Some(fmt) = &f.format {
        if fmt != FORMAT {
            return Err(field("format", format!("`{fmt}` is not `{FORMAT}`")));
        }
    }
    let (ns, no) = (f.states.len(), f.observations.len());
    let nnz = |m: &BTreeMap<String, Vec<SparseRow>>| {
        m.values().flatten().map(|r| r.len() as u64).sum::<u64>()
    };
    limit.check(&ModelShape {
        states: ns as u64,
        actions: f.actions.len() as u64,
        observations: no as u64,
        transition_nonzeros: nnz(&f.transitions),
        observation_nonzeros: nnz(&f.observation_probs),
    })?;
    let tables = |key: &str, map: &BTreeMap<String, Vec<SparseRow>>, n_cols: usize| {
        if let Some(extra) = map.keys().find(|k| !f.actions.contains(k)) {
            return Err(field(format!("{key}.{extra}"), "is not an action"));
        }
        let mut out = Vec::with_capacity(f.actions.len());
        for a in &f.actions {
            let rows = map
                .get(a)
                .ok_or_else(|| field(format!("{key}.{a}"), "missing"))?;
            if rows.len() != ns {
                return Err(field(
                    format!("{key}.{a}"),
                    format!("has {} rows, expected {ns} (one per state)", rows.len()),
                ));
            }
            let mut m = SparseMatrix::with_cols(n_cols);
            let mut buf = Vec::new();
            for (s, row) in rows.iter().enumerate() {
                check_row(&format!("{key}.{a}[{s}]"), row, n_cols)?;
                buf.clear();
                buf.extend_from_slice(row);
                m.push_row(&mut buf);
            }
            out.push(m);
        }
        Ok(out)
    };
    let transitions = tables("transitions", &f.transitions, ns)?;
    let observation_probs = tables("observation_probs", &f.observation_probs, no)?;
    if let Some(extra) = f.rewards.keys().find(|k| !f.actions.contains(k)) {
        return Err(field(format!("rewards.{extra}"), "is not an action"));
    }
    let mut rewards = vec![vec![0.0; ns]; f.actions.len()];
    for (a, name) in f.actions.iter().enumerate() {
        if let Some(row) = f.rewards.get(name) {
            check_row(&format!("rewards.{name}"), row, ns)?;
            for &(s, r) in row {
                rewards[a][s as usize] = r;
            }
        }
    }
    check_row("initial", &f.initial, ns)?;
    let mut initial = f.initial.clone();
    initial.sort_by_key(|e| e.0);
    let mut labels = Labels::default();
    for (name, states) in f.labels.state {
        let mut v = states;
        if let Some(&s) = v.iter().find(|&&s| s as usize >= ns) {
            return Err(field(
                format!("labels.state.{name}"),
                format!("state {s} is out of range"),
            ));
        }
        v.sort_unstable();
        v.dedup();
        labels.state.insert(name, v);
    }
    for (name, pairs) in f.labels.state_action {
        let mut v = pairs;
        if let Some(&(s, a)) = v
            .iter()
            .find(|&&(s, a)| s as usize >= ns || a as usize >= f.actions.len())
        {
            return Err(field(
                format!("labels.state_action.{name}"),
                format!("pair [{s}, {a}] is out of range"),
            ));
        }
        v.sort_unstable();
        v.dedup();
        labels.state_action.insert(name, v);
    }
    let mut terminal = f.terminal;
    if let Some(&s) = terminal.iter().find(|&&s| s as usize >= ns) {
        return Err(field("terminal", format!("state {s} is out of range")));
    }
    terminal.sort_unstable();
    terminal.dedup();
    Ok(Pomdp {
        states: f.states,
        actions: f.actions,
        observations: f.observations,
        discount: f.discount,
        transitions,
        observation_probs,
        rewards,
        initial,
        labels,
        terminal,
    })
}

fn check_row(name: &str, row: &[(u32, f64)], n_cols: usize) -> Result<(), JsonError> {
    if let Some(&(c, _)) = row.iter().find(|&&(c, _)| c as usize >= n_cols) {
        return Err(field(
            name,
            format!("index {c} is out of range (there are {n_cols})"),
        ));
    }
    Ok(())
}

fn string(s: &str) -> String {
    serde_json::to_string(s).expect("strings serialise")
}

fn num(v: f64) -> String {
    if v.is_finite() {
        format!("{v}")
    } else {
        // JSON has no infinity; validation refuses such models anyway.
        "null".to_string()
    }
}

fn names(out: &mut String, key: &str, names: &[String]) {
    let list: Vec<String> = names.iter().map(|n| string(n)).collect();
    let _ = writeln!(out, "  \"{key}\": [{}],", list.join(", "));
}

fn pairs(row: impl Iterator<Item = (u32, f64)>) -> String {
    let v: Vec<String> = row.map(|(c, p)| format!("[{c}, {}]", num(p))).collect();
    format!("[{}]", v.join(", "))
}

fn table(out: &mut String, key: &str, actions: &[String], mats: &[SparseMatrix], last: bool) {
    let _ = writeln!(out, "  \"{key}\": {{");
    for (a, m) in mats.iter().enumerate() {
        let _ = writeln!(out, "    {}: [", string(&actions[a]));
        for (s, row) in m.rows().enumerate() {
            let sep = if s + 1 < m.n_rows() { "," } else { "" };
            let _ = writeln!(out, "      {}{sep}", pairs(row.iter()));
        }
        let sep = if a + 1 < mats.len() { "," } else { "" };
        let _ = writeln!(out, "    ]{sep}");
    }
    let _ = writeln!(out, "  }}{}", if last { "" } else { "," });
}

/// Writes `m` in the JSON model format, one row per line.
pub fn write(m: &Pomdp) -> String {
    let mut out = String::from("{\n");
    let _ = writeln!(out, "  \"format\": \"{FORMAT}\",");
    let _ = writeln!(out, "  \"discount\": {},", num(m.discount));
    names(&mut out, "states", &m.states);
    names(&mut out, "actions", &m.actions);
    names(&mut out, "observations", &m.observations);
    let _ = writeln!(out, "  \"initial\": {},", pairs(m.initial.iter().copied()));
    let terminal: Vec<String> = m.terminal.iter().map(u32::to_string).collect();
    let _ = writeln!(out, "  \"terminal\": [{}],", terminal.join(", "));
    out.push_str("  \"labels\": {\n    \"state\": {");
    let state: Vec<String> = m
        .labels
        .state
        .iter()
        .map(|(k, v)| {
            let v: Vec<String> = v.iter().map(u32::to_string).collect();
            format!("\n      {}: [{}]", string(k), v.join(", "))
        })
        .collect();
    out.push_str(&state.join(","));
    out.push_str(if state.is_empty() {
        "},\n"
    } else {
        "\n    },\n"
    });
    out.push_str("    \"state_action\": {");
    let sa: Vec<String> = m
        .labels
        .state_action
        .iter()
        .map(|(k, v)| {
            let v: Vec<String> = v.iter().map(|(s, a)| format!("[{s}, {a}]")).collect();
            format!("\n      {}: [{}]", string(k), v.join(", "))
        })
        .collect();
    out.push_str(&sa.join(","));
    out.push_str(if sa.is_empty() {
        "}\n  },\n"
    } else {
        "\n    }\n  },\n"
    });
    table(&mut out, "transitions", &m.actions, &m.transitions, false);
    table(
        &mut out,
        "observation_probs",
        &m.actions,
        &m.observation_probs,
        false,
    );
    out.push_str("  \"rewards\": {");
    let rewards: Vec<String> = m
        .rewards
        .iter()
        .enumerate()
        .filter(|(_, r)| r.iter().any(|&v| v != 0.0))
        .map(|(a, r)| {
            let row = r
                .iter()
                .enumerate()
                .filter(|&(_, &v)| v != 0.0)
                .map(|(s, &v)| (s as u32, v));
            format!("\n    {}: {}", string(&m.actions[a]), pairs(row))
        })
        .collect();
    out.push_str(&rewards.join(","));
    out.push_str(if rewards.is_empty() { "}\n" } else { "\n  }\n" });
    out.push_str("}\n");
    out
}
