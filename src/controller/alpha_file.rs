//! α-vector policies as files: reading the original SARSOP's `.policy`
//! XML, and reading and writing Pomcheck's own policy JSON ([`write_json`]:
//! what `pomcheck check --policy-out` and the page's export write), so that
//! `pomcheck evaluate` can turn them into controllers
//! ([`super::from_plan`] when the JSON carries plan links, [`super::greedy`](fn@super::greedy)
//! otherwise).
//!
//! The XML reader accepts exactly the shape [`crate::solver::policy_xml`]
//! writes and APPL's `pomdpsol` produces: `<AlphaVector vectorLength="N" …>`
//! then one `<Vector action="a" obsValue="o">v0 v1 …</Vector>` per vector;
//! errors name the line. Cost: linear in the text.

use serde_json::Value;

use super::ControllerError;
use crate::solver::{AlphaPolicy, AlphaVector};

/// Which file an α-vector policy came from.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum AlphaFormat {
    /// The original SARSOP's XML.
    SarsopXml,
    /// Pomcheck's policy JSON.
    Json,
}

fn at_line(line: usize, message: impl Into<String>) -> ControllerError {
    ControllerError::Syntax {
        line,
        column: 1,
        message: message.into(),
    }
}

/// Reads a SARSOP `.policy` file.
pub fn parse_xml(text: &str) -> Result<AlphaPolicy, ControllerError> {
    let mut length: Option<usize> = None;
    let mut vectors = Vec::new();
    let line_of = |pos: usize| text[..pos].matches('\n').count() + 1;
    let attr = |tag: &str, name: &str| -> Option<String> {
        let key = format!("{name}=\"");
        let i = tag.find(&key)? + key.len();
        let j = tag[i..].find('"')? + i;
        Some(tag[i..j].to_string())
    };
    if let Some(i) = text.find("<AlphaVector") {
        let end = text[i..].find('>').map_or(text.len(), |j| i + j);
        let tag = &text[i..end];
        length = attr(tag, "vectorLength").and_then(|v| v.parse().ok());
        if length.is_none() {
            return Err(at_line(
                line_of(i),
                "`AlphaVector` needs a numeric `vectorLength`",
            ));
        }
    }
    let mut pos = 0;
    while let Some(i) = text[pos..].find("<Vector") {
        let start = pos + i;
        let tag_end = text[start..]
            .find('>')
            .map(|j| start + j)
            .ok_or_else(|| at_line(line_of(start), "unterminated `<Vector` tag"))?;
        let tag = &text[start..tag_end];
        let action: u32 = attr(tag, "action")
            .and_then(|v| v.trim().parse().ok())
            .ok_or_else(|| at_line(line_of(start), "`Vector` needs a numeric `action`"))?;
        let close = text[tag_end..]
            .find("</Vector>")
            .map(|j| tag_end + j)
            .ok_or_else(|| at_line(line_of(start), "missing `</Vector>`"))?;
        let body = &text[tag_end + 1..close];
        let values: Result<Vec<f64>, _> = body.split_whitespace().map(str::parse).collect();
        let values = values
            .map_err(|e| at_line(line_of(tag_end), format!("a value does not parse: {e}")))?;
        if let Some(n) = length {
            if values.len() != n {
                return Err(at_line(
                    line_of(start),
                    format!("vector has {} values, `vectorLength` is {n}", values.len()),
                ));
            }
        }
        vectors.push(AlphaVector { action, values });
        pos = close + "</Vector>".len();
    }
    if vectors.is_empty() {
        return Err(at_line(1, "no `<Vector>` in the policy"));
    }
    Ok(AlphaPolicy {
        vectors,
        successors: Vec::new(),
    })
}

/// Reads Pomcheck's policy JSON: `{"states": [...], "actions": [...],
/// "vectors": [{"action": a, "values": [...]}], "successors": [[...] | null]}`
/// (`successors` optional: without it the policy is greedy).
pub fn parse_json(text: &str) -> Result<AlphaPolicy, ControllerError> {
    let root: Value = serde_json::from_str(text).map_err(|e| ControllerError::Syntax {
        line: e.line(),
        column: e.column(),
        message: e.to_string(),
    })?;
    let shape = |field: &str, what: &str| ControllerError::Field {
        field: field.to_string(),
        message: what.to_string(),
    };
    let vectors = root
        .get("vectors")
        .and_then(Value::as_array)
        .ok_or_else(|| {
            shape(
                "vectors",
                "expected an array of {action, values}: this is neither Pomcheck's policy JSON \
                 nor a pomcheck-fsc/1 controller (which says \"format\": \"pomcheck-fsc/1\")",
            )
        })?;
    let mut out = Vec::with_capacity(vectors.len());
    for (i, v) in vectors.iter().enumerate() {
        let action = v
            .get("action")
            .and_then(Value::as_u64)
            .ok_or_else(|| shape(&format!("vectors[{i}].action"), "expected an action index"))?;
        let values: Option<Vec<f64>> = v
            .get("values")
            .and_then(Value::as_array)
            .map(|a| a.iter().map(Value::as_f64).collect::<Option<Vec<f64>>>())
            .unwrap_or(None);
        let values =
            values.ok_or_else(|| shape(&format!("vectors[{i}].values"), "expected numbers"))?;
        out.push(AlphaVector {
            action: action as u32,
            values,
        });
    }
    let mut successors = Vec::new();
    if let Some(list) = root.get("successors").and_then(Value::as_array) {
        if list.len() != out.len() {
            return Err(ControllerError::WrongShape {
                what: "field `successors`: entries".into(),
                given: list.len(),
                expected: out.len(),
            });
        }
        for (i, s) in list.iter().enumerate() {
            if s.is_null() {
                successors.push(None);
                continue;
            }
            let row: Option<Vec<u32>> = s
                .as_array()
                .map(|a| a.iter().map(|x| x.as_u64().map(|x| x as u32)).collect())
                .unwrap_or(None);
            let row = row.ok_or_else(|| {
                shape(
                    &format!("successors[{i}]"),
                    "expected vector indices or null",
                )
            })?;
            if let Some(&bad) = row.iter().find(|&&j| j as usize >= out.len()) {
                return Err(ControllerError::NodeOutOfRange {
                    field: format!("successors[{i}]"),
                    node: bad as u64,
                    n_nodes: out.len(),
                });
            }
            successors.push(Some(row));
        }
    }
    if out.is_empty() {
        return Err(ControllerError::Empty);
    }
    Ok(AlphaPolicy {
        vectors: out,
        successors,
    })
}

/// Writes Pomcheck's policy JSON (what [`parse_json`] reads): the problem's state and action
/// names, the vectors (`action`, its name `action_name`, `values`) and their plan links
/// (`successors[i][o]`, `null` for a blind vector; absent when the policy is greedy, so a
/// reader acts greedily on the vectors).
pub fn write_json(policy: &AlphaPolicy, problem: &crate::model::Pomdp) -> String {
    let vectors: Vec<Value> = policy
        .vectors
        .iter()
        .map(|v| {
            serde_json::json!({
                "action": v.action,
                "action_name": problem.actions.get(v.action as usize),
                "values": v.values,
            })
        })
        .collect();
    let mut out = serde_json::json!({
        "states": problem.states,
        "actions": problem.actions,
        "vectors": vectors,
    });
    if policy.has_plans() {
        out["successors"] = serde_json::json!(policy.successors);
    }
    serde_json::to_string_pretty(&out).unwrap_or_default()
}

/// A list of names, shortened to its first twelve.
pub(crate) fn preview(names: &[String]) -> String {
    const SHOWN: usize = 12;
    let head: Vec<String> = names.iter().take(SHOWN).map(|n| format!("`{n}`")).collect();
    if names.len() > SHOWN {
        format!("{}, … ({} in all)", head.join(", "), names.len())
    } else {
        head.join(", ")
    }
}

/// Checks the state and action names a policy JSON carries (`check
/// --policy-out` writes them) against the reachability problem's: a policy
/// for another model or formula is refused with the names that differ.
/// Files without names pass (their sizes are checked by [`check_shape`]).
pub fn check_names(
    text: &str,
    states: &[String],
    actions: &[String],
) -> Result<(), ControllerError> {
    let Ok(root) = serde_json::from_str::<Value>(text) else {
        return Ok(()); // parse_json reports syntax
    };
    let names = |key: &str| -> Option<Vec<String>> {
        root.get(key)?
            .as_array()?
            .iter()
            .map(|v| v.as_str().map(str::to_string))
            .collect()
    };
    if let Some(given) = names("actions") {
        if given != actions {
            let foreign: Vec<String> = given
                .iter()
                .filter(|a| !actions.contains(a))
                .cloned()
                .collect();
            let what = if foreign.is_empty() {
                format!("the policy lists the actions {}", preview(&given))
            } else {
                format!(
                    "the policy's actions {} are not the model's",
                    preview(&foreign)
                )
            };
            return Err(ControllerError::Mismatch(format!(
                "{what} (the model's: {}): a policy for another model?",
                preview(actions)
            )));
        }
    }
    if let Some(given) = names("states") {
        if given.len() == states.len() {
            if let Some(i) = (0..given.len()).find(|&i| given[i] != states[i]) {
                return Err(ControllerError::Mismatch(format!(
                    "state {i} of the policy is `{}`, of the reachability problem of this model \
                     and formula `{}`: a policy for another model or formula?",
                    given[i], states[i]
                )));
            }
        }
    }
    Ok(())
}

/// Checks that `policy` fits a problem with `n_states` states, `n_actions`
/// actions and `n_observations` observations (the reachability problem the
/// vectors are over).
pub fn check_shape(
    policy: &AlphaPolicy,
    n_states: usize,
    n_actions: usize,
    n_observations: usize,
) -> Result<(), ControllerError> {
    for (i, v) in policy.vectors.iter().enumerate() {
        if v.values.len() != n_states {
            return Err(ControllerError::Mismatch(format!(
                "vector {i} has {} values, but the reachability problem of this model and \
                 formula has {n_states} states (a policy for another model or formula?)",
                v.values.len()
            )));
        }
        if v.action as usize >= n_actions {
            return Err(ControllerError::Mismatch(format!(
                "vector {i} plays action {}, but the model has {n_actions} actions",
                v.action
            )));
        }
    }
    for (i, s) in policy.successors.iter().enumerate() {
        if let Some(row) = s {
            if row.len() != n_observations {
                return Err(ControllerError::Mismatch(format!(
                    "successors[{i}] has {} entries, but the problem has {n_observations} observations",
                    row.len()
                )));
            }
        }
    }
    Ok(())
}
