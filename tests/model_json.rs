//! The JSON model format and label sidecars.

mod common;

use pomcheck::model::json::{self, JsonError};
use pomcheck::model::labels::{self, LabelError};
use pomcheck::model::load::load_model;
use pomcheck::model::{cassandra, validate};

#[test]
fn generated_domains_round_trip_through_json_and_pomdp() {
    for spec in [
        "gridworld:3",
        "gridworld:10",
        "rocksample:4:2",
        "rocksample:5:3",
        "drone:5",
        "drone:5:unrestricted",
    ] {
        let m = load_model(spec).unwrap();
        let back = json::parse(&json::write(&m)).unwrap_or_else(|e| panic!("{spec}: {e}"));
        assert!(back == m, "{spec}: JSON write → parse changed the model");
        let mut no_labels = m.clone();
        no_labels.labels = Default::default();
        no_labels.terminal.clear();
        let back = cassandra::parse(&cassandra::write(&m)).unwrap();
        assert!(
            back == no_labels,
            "{spec}: .pomdp write → parse changed the model"
        );
    }
}

#[test]
fn benchmarks_round_trip_through_json() {
    for name in ["Tiger.pomdp", "Hallway.pomdp", "TagAvoid.pomdp"] {
        let m = cassandra::parse(&common::read_shared(&format!("benchmarks/{name}"))).unwrap();
        assert!(json::parse(&json::write(&m)).unwrap() == m, "{name}");
    }
}

const SMALL: &str = r#"{
  "discount": 0.95,
  "states": ["left", "right"],
  "actions": ["listen", "open"],
  "observations": ["hear-left", "hear-right"],
  "initial": [[0, 0.5], [1, 0.5]],
  "labels": {"state": {"l": [0]}, "state_action": {"opened": [[0, 1], [1, 1]]}},
  "transitions": {
    "listen": [[[0, 1]], [[1, 1]]],
    "open": [[[0, 0.5], [1, 0.5]], [[0, 0.5], [1, 0.5]]]
  },
  "observation_probs": {
    "listen": [[[0, 0.85], [1, 0.15]], [[0, 0.15], [1, 0.85]]],
    "open": [[[0, 0.5], [1, 0.5]], [[0, 0.5], [1, 0.5]]]
  },
  "rewards": {"listen": [[0, -1], [1, -1]], "open": [[0, -100], [1, 10]]}
}"#;

#[test]
fn a_small_hand_written_model_parses() {
    let m = json::parse(SMALL).unwrap();
    assert!(validate(&m).is_ok());
    assert_eq!(m.rewards[1], [-100.0, 10.0]);
    assert_eq!(m.labels.state_action["opened"], [(0, 1), (1, 1)]);
    assert_eq!(m.observation_probs[0].row(1).get(1), 0.85);
}

#[test]
fn errors_carry_line_column_and_field_names() {
    let bad = SMALL.replace("\"discount\": 0.95", "\"discount\": \"high\"");
    match json::parse(&bad) {
        Err(JsonError::Syntax {
            line,
            column,
            message,
        }) => {
            assert_eq!(line, 2);
            assert!(column > 10, "{column}");
            assert!(message.contains("invalid type"), "{message}");
        }
        other => panic!("{other:?}"),
    }
    let bad = SMALL.replace("\"discount\"", "\"discout\"");
    let e = json::parse(&bad).unwrap_err().to_string();
    assert!(e.contains("discout") && e.starts_with("line 2"), "{e}");
    let bad = SMALL.replace(
        "\"listen\": [[[0, 1]], [[1, 1]]]",
        "\"listen\": [[[0, 1]], [[5, 1]]]",
    );
    let e = json::parse(&bad).unwrap_err().to_string();
    assert_eq!(
        e,
        "field `transitions.listen[1]`: index 5 is out of range (there are 2)"
    );
    let bad = SMALL.replace("\"listen\": [[[0, 1]], [[1, 1]]],", "");
    let e = json::parse(&bad).unwrap_err().to_string();
    assert_eq!(e, "field `transitions.listen`: missing");
    let bad = SMALL.replace("\"l\": [0]", "\"l\": [2]");
    assert!(json::parse(&bad)
        .unwrap_err()
        .to_string()
        .contains("labels.state.l"));
    assert!(matches!(
        json::parse("{"),
        Err(JsonError::Syntax { line: 1, .. })
    ));
}

#[test]
fn label_sidecars_and_flags_resolve_names_and_indices() {
    let mut m = load_model("gridworld:3").unwrap();
    let spec = labels::parse_sidecar(
        r#"{"state": {"goal": ["x3y3", 0]}, "state_action": {"push": [["x1y1", "up"], [2, 3]]}}"#,
    )
    .unwrap();
    labels::apply(&mut m, &spec).unwrap();
    assert_eq!(m.labels.state["goal"], [0, 8]);
    assert_eq!(m.labels.state_action["push"], [(0, 0), (2, 3)]);
    labels::apply(&mut m, &labels::parse_flag("A=x1y1,4").unwrap()).unwrap();
    assert_eq!(m.labels.state["A"], [0, 4, 8]);
    assert!(validate(&m).is_ok());
    let e = labels::apply(&mut m, &labels::parse_flag("goal=x9y9").unwrap()).unwrap_err();
    assert_eq!(e.to_string(), "label `goal`: unknown state `x9y9`");
    let spec = labels::parse_sidecar(r#"{"state_action": {"p": [["x1y1", "jump"]]}}"#).unwrap();
    assert!(matches!(
        labels::apply(&mut m, &spec),
        Err(LabelError::Unknown { kind: "action", .. })
    ));
    assert!(matches!(
        labels::parse_flag("nameless"),
        Err(LabelError::Flag { .. })
    ));
    assert!(matches!(
        labels::parse_sidecar("{\n \"states\": {}}"),
        Err(LabelError::Syntax { line: 2, .. })
    ));
}

#[test]
fn the_documented_example_is_tiger_with_two_labels() {
    let doc = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/docs/model-format.md"))
        .unwrap();
    let start = doc
        .find("```json\n{\n  \"format\"")
        .expect("the full example")
        + 8;
    let end = start + doc[start..].find("```").unwrap();
    let mut m = json::parse(&doc[start..end]).unwrap();
    assert_eq!(validate(&m), Ok(vec![]));
    assert_eq!(m.labels.state_action["eaten"], [(0, 1), (1, 2)]);
    m.labels = Default::default();
    assert!(m == cassandra::parse(&common::read_shared("benchmarks/Tiger.pomdp")).unwrap());
}
