//! The `pomcheck-fsc/1` controller format: a finite-state controller in a
//! small JSON file, by the model's action and observation names.
//!
//! ```json
//! {"format": "pomcheck-fsc/1", "initial": 0,
//!  "nodes": [{"act": {"a": 0.5, "b": 0.5}, "next": {"a": {"o1": 1, "*": 0}, "*": {"*": 0}}},
//!            {"act": {"c": 1},           "next": {"*": {"*": 1}}}]}
//! ```
//!
//! `act` is the node's action distribution; `next[action][observation]` the
//! node after that action and observation. `"*"` stands for every action
//! (observation) not listed. Every action a node plays must have a successor
//! for every observation of the model; actions it never plays need none.
//! Documented for users in `docs/controller-format.md`.
//!
//! The reader works on a `serde_json::Value` so that every error names its
//! field (`nodes[1].next.a`); syntax errors carry serde_json's line and
//! column. The writer prints one node per line and uses `"*"` for the most
//! common successor of each played action, so a plan's controller stays short.
//! Cost: linear in the text and in `nodes × |A| × |O|`.

use std::collections::{BTreeMap, HashMap};
use std::fmt::Write as _;

use serde_json::Value;

use super::{Controller, ControllerError, Node};
use crate::model::Pomdp;

/// The value of the `format` field.
pub const FORMAT: &str = "pomcheck-fsc/1";

/// The most nodes a file may have.
pub const MAX_NODES: usize = 1_000_000;

/// Whether `text` looks like a controller file (its `format` field).
pub fn is_fsc(text: &str) -> bool {
    text.contains(FORMAT)
}

fn field_err(field: impl Into<String>, what: &str) -> ControllerError {
    ControllerError::Field {
        field: field.into(),
        message: what.to_string(),
    }
}

fn syntax(e: serde_json::Error) -> ControllerError {
    ControllerError::Syntax {
        line: e.line(),
        column: e.column(),
        message: e.to_string(),
    }
}

/// Reads a controller for `model` (names resolved against its actions and
/// observations). An unknown name is reported with every other unknown
/// name of the file ([`ControllerError::ForeignNames`]).
pub fn parse(text: &str, model: &Pomdp) -> Result<Controller, ControllerError> {
    parse_names(text, model).map_err(|e| match e {
        ControllerError::UnknownName { field, .. } => foreign(text, model, field),
        other => other,
    })
}

/// Every action and observation name of the file the model does not have
/// (the file parses as JSON: an unknown name was found in it).
fn foreign(text: &str, model: &Pomdp, field: String) -> ControllerError {
    let mut actions: Vec<String> = Vec::new();
    let mut observations: Vec<String> = Vec::new();
    let note = |list: &mut Vec<String>, known: &[String], name: &str| {
        if name != "*" && !known.iter().any(|k| k == name) && !list.iter().any(|k| k == name) {
            list.push(name.to_string());
        }
    };
    let root: Value = serde_json::from_str(text).unwrap_or(Value::Null);
    let nodes = root.get("nodes").and_then(Value::as_array);
    for node in nodes.into_iter().flatten() {
        if let Some(act) = node.get("act").and_then(Value::as_object) {
            for name in act.keys() {
                note(&mut actions, &model.actions, name);
            }
        }
        if let Some(next) = node.get("next").and_then(Value::as_object) {
            for (name, row) in next {
                note(&mut actions, &model.actions, name);
                for z in row.as_object().into_iter().flat_map(|r| r.keys()) {
                    note(&mut observations, &model.observations, z);
                }
            }
        }
    }
    ControllerError::ForeignNames {
        field,
        actions,
        observations,
        model_actions: super::alpha_file::preview(&model.actions),
        model_observations: super::alpha_file::preview(&model.observations),
    }
}

fn parse_names(text: &str, model: &Pomdp) -> Result<Controller, ControllerError> {
    let root: Value = serde_json::from_str(text).map_err(syntax)?;
    let obj = root
        .as_object()
        .ok_or_else(|| field_err("(top level)", "expected an object"))?;
    match obj.get("format").and_then(Value::as_str) {
        Some(FORMAT) => {}
        Some(other) => return Err(field_err("format", &format!("`{other}` is not `{FORMAT}`"))),
        None => {
            return Err(field_err(
                "format",
                &format!("missing (expected `{FORMAT}`)"),
            ))
        }
    }
    for key in obj.keys() {
        if !matches!(key.as_str(), "format" | "initial" | "nodes" | "comment") {
            return Err(field_err(key.as_str(), "unknown field"));
        }
    }
    let nodes = obj
        .get("nodes")
        .and_then(Value::as_array)
        .ok_or_else(|| field_err("nodes", "expected an array of nodes"))?;
    if nodes.is_empty() {
        return Err(ControllerError::Empty);
    }
    if nodes.len() > MAX_NODES {
        return Err(ControllerError::TooLarge { limit: MAX_NODES });
    }
    let n_nodes = nodes.len();
    let index = |field: &str, v: &Value| -> Result<u32, ControllerError> {
        let i = v
            .as_u64()
            .ok_or_else(|| field_err(field, "expected a node index (a non-negative integer)"))?;
        if i as usize >= n_nodes {
            return Err(ControllerError::NodeOutOfRange {
                field: field.to_string(),
                node: i,
                n_nodes,
            });
        }
        Ok(i as u32)
    };
    let initial = match obj.get("initial") {
        Some(v) => index("initial", v)?,
        None => 0,
    };
    let (n_a, n_o) = (model.n_actions(), model.n_observations());
    // Names to indices by hash (a PRISM model has thousands of
    // observations, and every node names some of them); the first of
    // duplicate names wins, as a linear search would have it.
    let names = |list: &[String]| -> HashMap<String, usize> {
        let mut map = HashMap::with_capacity(list.len());
        for (i, name) in list.iter().enumerate() {
            map.entry(name.clone()).or_insert(i);
        }
        map
    };
    let (actions, observations) = (names(&model.actions), names(&model.observations));
    let lookup = |map: &HashMap<String, usize>, kind: &'static str, field: &str, name: &str| {
        map.get(name)
            .copied()
            .ok_or_else(|| ControllerError::UnknownName {
                field: field.to_string(),
                name: name.to_string(),
                kind,
            })
    };
    let action_index = |field: &str, name: &str| lookup(&actions, "an action", field, name);
    let obs_index = |field: &str, name: &str| lookup(&observations, "an observation", field, name);
    let mut out = Vec::with_capacity(n_nodes);
    for (i, node) in nodes.iter().enumerate() {
        let here = format!("nodes[{i}]");
        let node = node
            .as_object()
            .ok_or_else(|| field_err(&here, "expected an object with `act` and `next`"))?;
        for key in node.keys() {
            if !matches!(key.as_str(), "act" | "next" | "comment") {
                return Err(field_err(format!("{here}.{key}"), "unknown field"));
            }
        }
        // The action distribution.
        let act_field = format!("{here}.act");
        let act_obj = node
            .get("act")
            .and_then(Value::as_object)
            .ok_or_else(|| field_err(&act_field, "expected an object {action: probability}"))?;
        let mut probs = vec![0.0f64; n_a];
        let mut sum = 0.0;
        for (name, p) in act_obj {
            let f = format!("{act_field}.{name}");
            let a = action_index(&f, name)?;
            let p = p
                .as_f64()
                .ok_or_else(|| field_err(&f, "expected a probability"))?;
            if !(0.0..=1.0).contains(&p) || p.is_nan() {
                return Err(ControllerError::BadProbability { field: f, value: p });
            }
            probs[a] += p;
            sum += p;
        }
        if (sum - 1.0).abs() > 1e-9 {
            return Err(ControllerError::BadDistribution {
                field: act_field,
                sum,
            });
        }
        let act: Vec<(u32, f64)> = probs
            .iter()
            .enumerate()
            .filter(|&(_, &p)| p > 0.0)
            .map(|(a, &p)| (a as u32, p / sum))
            .collect();
        // The successors.
        let next_field = format!("{here}.next");
        let next_obj = node.get("next").and_then(Value::as_object).ok_or_else(|| {
            field_err(
                &next_field,
                "expected an object {action: {observation: node}}",
            )
        })?;
        let mut rows: Vec<Option<(String, &serde_json::Map<String, Value>)>> = vec![None; n_a];
        let mut any_action = None;
        for (name, row) in next_obj {
            let f = format!("{next_field}.{name}");
            let row = row
                .as_object()
                .ok_or_else(|| field_err(&f, "expected an object {observation: node}"))?;
            if name == "*" {
                any_action = Some((f, row));
            } else {
                let a = action_index(&f, name)?;
                rows[a] = Some((f, row));
            }
        }
        let mut next = vec![i as u32; n_a * n_o];
        for a in 0..n_a {
            let played = probs[a] > 0.0;
            let Some((f, row)) = rows[a].clone().or_else(|| any_action.clone()) else {
                if played {
                    return Err(ControllerError::MissingSuccessor {
                        field: format!("{next_field}.{}", model.actions[a]),
                        observation: model.observations.first().cloned().unwrap_or_default(),
                    });
                }
                continue;
            };
            let mut cells: Vec<Option<u32>> = vec![None; n_o];
            let mut default = None;
            for (oname, v) in row {
                let g = format!("{f}.{oname}");
                let m = index(&g, v)?;
                if oname == "*" {
                    default = Some(m);
                } else {
                    cells[obs_index(&g, oname)?] = Some(m);
                }
            }
            for z in 0..n_o {
                match cells[z].or(default) {
                    Some(m) => next[a * n_o + z] = m,
                    None if played => {
                        return Err(ControllerError::MissingSuccessor {
                            field: f.clone(),
                            observation: model.observations[z].clone(),
                        })
                    }
                    None => {}
                }
            }
        }
        out.push(Node { act, next });
    }
    let c = Controller {
        initial,
        nodes: out,
        n_actions: n_a,
        n_observations: n_o,
    };
    c.validate()?;
    Ok(c)
}

/// Writes `c` in the `pomcheck-fsc/1` format with `model`'s names.
pub fn write(c: &Controller, model: &Pomdp) -> String {
    let q = |s: &str| serde_json::to_string(s).expect("a string serialises");
    let n_o = c.n_observations;
    let mut out = String::new();
    let _ = writeln!(
        out,
        "{{\"format\": \"{FORMAT}\", \"initial\": {},",
        c.initial
    );
    out.push_str(" \"nodes\": [\n");
    for (i, node) in c.nodes.iter().enumerate() {
        let act: Vec<String> = node
            .act
            .iter()
            .map(|&(a, p)| format!("{}: {}", q(&model.actions[a as usize]), p))
            .collect();
        let mut next = Vec::new();
        for &(a, _) in &node.act {
            let row = &node.next[a as usize * n_o..(a as usize + 1) * n_o];
            // The most common successor becomes "*".
            let mut counts: BTreeMap<u32, usize> = BTreeMap::new();
            for &m in row {
                *counts.entry(m).or_default() += 1;
            }
            let common = counts
                .iter()
                .max_by_key(|&(&m, &k)| (k, std::cmp::Reverse(m)))
                .map(|(&m, _)| m)
                .unwrap_or(0);
            let mut cells: Vec<String> = row
                .iter()
                .enumerate()
                .filter(|&(_, &m)| m != common)
                .map(|(z, &m)| format!("{}: {m}", q(&model.observations[z])))
                .collect();
            cells.push(format!("\"*\": {common}"));
            next.push(format!(
                "{}: {{{}}}",
                q(&model.actions[a as usize]),
                cells.join(", ")
            ));
        }
        let comma = if i + 1 < c.nodes.len() { "," } else { "" };
        let _ = writeln!(
            out,
            "  {{\"act\": {{{}}}, \"next\": {{{}}}}}{comma}",
            act.join(", "),
            next.join(", ")
        );
    }
    out.push_str(" ]}\n");
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::SparseMatrix;

    fn model() -> Pomdp {
        let t = SparseMatrix::from_rows(1, [[(0u32, 1.0)]]);
        let o = SparseMatrix::from_rows(2, [[(0u32, 0.5), (1, 0.5)]]);
        Pomdp {
            states: vec!["s".into()],
            actions: vec!["a".into(), "b".into(), "c".into()],
            observations: vec!["o1".into(), "o2".into()],
            discount: 1.0,
            transitions: vec![t.clone(), t.clone(), t],
            observation_probs: vec![o.clone(), o.clone(), o],
            rewards: vec![vec![0.0]; 3],
            initial: vec![(0, 1.0)],
            ..Pomdp::default()
        }
    }

    const EXAMPLE: &str = r#"{"format": "pomcheck-fsc/1", "initial": 0,
 "nodes": [{"act": {"a": 0.5, "b": 0.5}, "next": {"a": {"o1": 1, "*": 0}, "*": {"*": 0}}},
           {"act": {"c": 1},           "next": {"*": {"*": 1}}}]}"#;

    #[test]
    fn the_documented_example_reads_and_round_trips() {
        let m = model();
        let c = parse(EXAMPLE, &m).unwrap();
        assert_eq!(c.nodes.len(), 2);
        assert_eq!(c.nodes[0].act, vec![(0, 0.5), (1, 0.5)]);
        assert_eq!(c.successor(0, 0, 0), 1);
        assert_eq!(c.successor(0, 0, 1), 0);
        assert_eq!(c.successor(0, 1, 0), 0);
        assert_eq!(c.successor(1, 2, 1), 1);
        let again = parse(&write(&c, &m), &m).unwrap();
        assert_eq!(again, c);
    }

    #[test]
    fn bad_files_name_their_field() {
        let m = model();
        let err = |text: &str| parse(text, &m).unwrap_err().to_string();
        let e = err(&EXAMPLE.replace("\"o1\": 1", "\"o1\": 5"));
        assert!(
            e.contains("nodes[0].next.a.o1") && e.contains("out of range"),
            "{e}"
        );
        let e = err(&EXAMPLE.replace("\"b\": 0.5", "\"b\": 0.4"));
        assert!(e.contains("nodes[0].act") && e.contains("0.9"), "{e}");
        let e = err(&EXAMPLE.replace("\"*\": {\"*\": 0}", "\"a\": {\"o1\": 0}"));
        assert!(e.contains("nodes[0].next"), "{e}");
        let e = err(&EXAMPLE.replace("\"o1\": 1, \"*\": 0", "\"o1\": 1"));
        assert!(
            e.contains("nodes[0].next.a") && e.contains("`o2`"),
            "a missing successor names the observation: {e}"
        );
        let e = err(&EXAMPLE.replace("\"c\": 1", "\"d\": 1"));
        assert!(
            e.contains("field `nodes[1].act.d`") && e.contains("actions `d`"),
            "{e}"
        );
        // A controller for another model: every foreign name at once.
        let e = err(&EXAMPLE
            .replace("\"c\": 1", "\"up\": 1")
            .replace("\"a\": {\"o1\"", "\"down\": {\"wall\""));
        assert!(
            e.contains("actions `down`, `up`")
                && e.contains("observations `wall`")
                && e.contains("the model's actions: `a`, `b`, `c`")
                && e.contains("another model"),
            "{e}"
        );
        let e = err(&EXAMPLE.replace("pomcheck-fsc/1", "other/2"));
        assert!(e.contains("format"), "{e}");
        let e = err("{\"format\": \"pomcheck-fsc/1\",\n \"nodes\": [}");
        assert!(e.starts_with("line 2"), "{e}");
    }
}
