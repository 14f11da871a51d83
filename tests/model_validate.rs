//! Every validation error names what is wrong; warnings for atoms and
//! terminals.

use pomcheck::model::{check_atoms, validate, ModelError, Pomdp, RowKind, SparseMatrix, Warning};

/// A valid two-state, one-action model.
fn base() -> Pomdp {
    Pomdp {
        states: vec!["s0".into(), "s1".into()],
        actions: vec!["go".into()],
        observations: vec!["o".into()],
        discount: 0.9,
        transitions: vec![SparseMatrix::from_rows(
            2,
            vec![vec![(1, 1.0)], vec![(1, 1.0)]],
        )],
        observation_probs: vec![SparseMatrix::from_rows(
            1,
            vec![vec![(0, 1.0)], vec![(0, 1.0)]],
        )],
        rewards: vec![vec![0.0, 1.0]],
        initial: vec![(0, 1.0)],
        labels: Default::default(),
        terminal: vec![1],
    }
}

#[test]
fn the_base_model_is_valid() {
    assert_eq!(validate(&base()), Ok(vec![]));
}

#[test]
fn a_row_not_summing_to_one_names_action_state_and_sum() {
    let mut m = base();
    m.transitions[0] = SparseMatrix::from_rows(2, vec![vec![(0, 0.5), (1, 0.4)], vec![(1, 1.0)]]);
    let e = validate(&m).unwrap_err();
    assert_eq!(
        e,
        ModelError::RowSum {
            kind: RowKind::Transition,
            action: "go".into(),
            state: "s0".into(),
            sum: 0.9
        }
    );
    assert_eq!(
        e.to_string(),
        "transition row of action `go` at state `s0` sums to 0.9, not 1"
    );
    let mut m = base();
    m.observation_probs[0] =
        SparseMatrix::from_rows(1, vec![vec![(0, 1.0)], vec![(0, 0.5 + 2e-9)]]);
    let e = validate(&m).unwrap_err().to_string();
    assert!(
        e.contains("observation row of action `go` at state `s1` sums to 0.500000002"),
        "{e}"
    );
    // Within 1e-9 is fine.
    let mut m = base();
    m.transitions[0] =
        SparseMatrix::from_rows(2, vec![vec![(0, 0.5), (1, 0.5 + 5e-10)], vec![(1, 1.0)]]);
    assert!(validate(&m).is_ok());
}

#[test]
fn probabilities_outside_the_unit_interval_are_errors() {
    let mut m = base();
    m.transitions[0] = SparseMatrix::from_rows(2, vec![vec![(0, 1.5), (1, -0.5)], vec![(1, 1.0)]]);
    let e = validate(&m).unwrap_err();
    assert!(
        matches!(e, ModelError::Probability { column: 0, value, .. } if value == 1.5),
        "{e}"
    );
    let mut m = base();
    m.transitions[0] = SparseMatrix::from_rows(2, vec![vec![(0, f64::NAN)], vec![(1, 1.0)]]);
    assert!(matches!(validate(&m), Err(ModelError::Probability { .. })));
}

#[test]
fn discount_initial_belief_and_sizes_are_checked() {
    for d in [0.0, -0.5, 1.5, f64::NAN] {
        let mut m = base();
        m.discount = d;
        assert!(
            matches!(validate(&m), Err(ModelError::Discount { .. })),
            "{d}"
        );
    }
    let mut m = base();
    m.discount = 1.0;
    assert!(validate(&m).is_ok());
    let mut m = base();
    m.initial = vec![(0, 0.5), (1, 0.4)];
    let e = validate(&m).unwrap_err();
    assert!(
        matches!(e, ModelError::InitialSum { sum } if (sum - 0.9).abs() < 1e-12),
        "{e}"
    );
    let mut m = base();
    m.initial = vec![(5, 1.0)];
    assert!(matches!(
        validate(&m),
        Err(ModelError::InitialEntry { index: 5, .. })
    ));
    let mut m = base();
    m.actions.clear();
    assert_eq!(validate(&m), Err(ModelError::NoActions));
    let mut m = base();
    m.rewards[0].pop();
    assert!(matches!(
        validate(&m),
        Err(ModelError::Shape {
            expected: 2,
            found: 1,
            ..
        })
    ));
    let mut m = base();
    m.transitions[0] = SparseMatrix::from_rows(2, vec![vec![(1, 1.0)]]);
    assert!(matches!(validate(&m), Err(ModelError::Shape { .. })));
    let mut m = base();
    m.rewards[0][0] = f64::INFINITY;
    assert!(matches!(validate(&m), Err(ModelError::Reward { .. })));
}

#[test]
fn names_and_label_indices_are_checked() {
    let mut m = base();
    m.states[1] = "s0".into();
    assert_eq!(
        validate(&m),
        Err(ModelError::DuplicateName {
            kind: "state",
            name: "s0".into()
        })
    );
    let mut m = base();
    m.labels.state.insert("goal".into(), vec![7]);
    let e = validate(&m).unwrap_err().to_string();
    assert_eq!(
        e,
        "label `goal` refers to state index 7, but there are only 2"
    );
    let mut m = base();
    m.labels.state_action.insert("p".into(), vec![(0, 3)]);
    assert!(matches!(
        validate(&m),
        Err(ModelError::Index { kind: "action", .. })
    ));
    let mut m = base();
    m.terminal = vec![9];
    assert!(matches!(validate(&m), Err(ModelError::Index { .. })));
}

#[test]
fn warnings_for_non_absorbing_terminals_empty_labels_and_unknown_atoms() {
    let mut m = base();
    m.terminal = vec![0];
    m.labels.state.insert("never".into(), vec![]);
    m.labels.state.insert("goal".into(), vec![1]);
    let w = validate(&m).unwrap();
    assert!(
        w.contains(&Warning::TerminalNotAbsorbing { state: "s0".into() }),
        "{w:?}"
    );
    assert!(
        w.contains(&Warning::EmptyLabel {
            label: "never".into()
        }),
        "{w:?}"
    );
    let w = check_atoms(&m, &["goal".to_string(), "nowhere".to_string()]);
    assert_eq!(
        w,
        vec![Warning::UnknownAtom {
            atom: "nowhere".into()
        }]
    );
    assert_eq!(
        w[0].to_string(),
        "atom `nowhere` holds in no state of the model"
    );
}
