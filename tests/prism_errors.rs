//! Every "not supported" construct and every kind of bad input of the PRISM
//! and DRN readers gives its typed error at the right line and column.

use pomcheck::model::drn::{self, DrnErrorKind};
use pomcheck::model::prism::{self, PrismConfig, PrismError, PrismErrorKind};

/// A well-formed model with `extra` declarations and `cmds` commands.
fn model(extra: &str, cmds: &str) -> String {
    format!(
        "pomdp\nobservables o endobservables\n{extra}\nmodule m\n  s : [0..3] init 0;\n  o : [0..1] init 0;\n{cmds}\nendmodule\n"
    )
}

fn prism_err(text: &str) -> PrismError {
    match prism::parse(text) {
        Ok(m) => panic!(
            "expected an error, got {} states for\n{text}",
            m.pomdp.n_states()
        ),
        Err(e) => e,
    }
}

fn not_supported(text: &str, line: usize, column: usize, what: &str) {
    let e = prism_err(text);
    let msg = e.to_string();
    assert!(matches!(e.kind, PrismErrorKind::NotSupported(_)), "{msg}");
    assert!(msg.contains("not supported yet"), "{msg}");
    assert!(msg.contains(what), "{msg} should mention {what}");
    assert_eq!((e.line, e.column), (line, column), "{msg}");
}

#[test]
fn the_good_model_parses() {
    let m = prism::parse(&model("", "  [a] s=0 -> (s'=1);\n  [a] s=1 -> (s'=1);")).unwrap();
    assert_eq!(m.pomdp.n_states(), 2);
}

#[test]
fn unsupported_constructs() {
    not_supported("mdp\nmodule m\nendmodule\n", 1, 1, "model type `mdp`");
    not_supported(
        &model("", "  [a] \"l\" -> (s'=1);"),
        7,
        7,
        "label references",
    );
    not_supported(
        "pomdp\nobservables \"l\" endobservables\nmodule m\n s : [0..1];\nendmodule\n",
        2,
        13,
        "labels as observables",
    );
    not_supported(&model("", "  c : clock;"), 7, 7, "clock");
    not_supported(&model("system m endsystem", ""), 3, 1, "system");
    not_supported(
        &(model("", "  [a] s=0 -> (s'=1);") + "rewards\n  [a] true -> s=1 : 1;\nendrewards\n"),
        10,
        12,
        "transition rewards",
    );
    not_supported(
        &(model("", "  [a] s=0 -> (s'=1);")
            + "module n = m [s=t, o=p] endmodule\nmodule k = n [t=u, p=q] endmodule\n"),
        10,
        12,
        "itself renamed",
    );
}

#[test]
fn constructs_the_old_reader_refused_now_read() {
    for text in [
        model("", "  [a] s=0 -> (s'=1);")
            + "module n\n  x : [0..1];\n  [a] x=0 -> (x'=1);\nendmodule\n",
        model("formula f = s=0;", "  [a] f -> (s'=1);"),
        model("", "  [a] s=0 -> (s'=1);") + "rewards \"r\" true : 1; endrewards\n",
        model("global g : [0..1];", "  [a] s=0 -> (s'=1) & (g'=1);"),
        model("const int N = 2;", "  [a] s<N -> (s'=min(s+1,3));"),
        model("", "  [a] s=0 -> (s'=s=0 ? 1 : 2);"),
        model("", "  b : bool init false;\n  [a] !b -> (b'=true);"),
        model("const int K = 4/2;", "  [a] s=0 -> (s'=K);"),
        model("", "  [a] s=0 -> (s'=1);") + "module n = m [s=t, o=p] endmodule\n",
    ] {
        if let Err(e) = prism::parse(&text) {
            panic!("{e}\n{text}");
        }
    }
    // `init … endinit` with the variables' own inits is refused, alone read.
    let e = prism_err(&model("init s=0 endinit", ""));
    assert!(e.to_string().contains("init…endinit"), "{e}");
    let ok = "pomdp\nobservables o endobservables\nmodule m\n  s : [0..3];\n  o : [0..1];\n  [a] true -> (s'=min(s+1,3));\nendmodule\ninit s<2 endinit\n";
    assert_eq!(prism::parse(ok).unwrap().pomdp.initial.len(), 4);
}

#[test]
fn constants_without_values_name_the_option() {
    let e = prism_err(&model("const int N;", "  [a] s=0 -> (s'=N);"));
    assert_eq!(e.kind, PrismErrorKind::UndefinedConstant("N".into()));
    assert_eq!((e.line, e.column), (3, 11));
    assert!(e.to_string().contains("--const N="), "{e}");
    let text = model("const int N;", "  [a] s=0 -> (s'=N);");
    let with = |v: &str| PrismConfig {
        constants: vec![("N".into(), v.into())],
        ..PrismConfig::default()
    };
    assert_eq!(
        prism::parse_with(&text, &with("2"))
            .unwrap()
            .pomdp
            .n_states(),
        2
    );
    let e = prism::parse_with(&text, &with("0.5")).unwrap_err();
    assert!(
        matches!(&e.kind, PrismErrorKind::BadConstantValue { name, .. } if name == "N"),
        "{e}"
    );
    assert!(e.to_string().contains("--const N=0.5"), "{e}");
    assert_eq!((e.line, e.column), (3, 11));
    let e = prism::parse_with(&text, &with("x+")).unwrap_err();
    assert!(
        matches!(e.kind, PrismErrorKind::BadConstantValue { .. }),
        "{e}"
    );
    // A name never defined anywhere.
    let e = prism_err(&model("formula f = s=zz;", "  [a] f -> (s'=1);"));
    assert_eq!(e.kind, PrismErrorKind::UnknownIdentifier("zz".into()));
    assert_eq!((e.line, e.column), (3, 15));
    let e = prism_err(&model("", "  [a] s=0 -> (s'=foo(1));"));
    assert_eq!(e.kind, PrismErrorKind::UnknownFunction("foo".into()));
    assert_eq!((e.line, e.column), (7, 18));
    let e = prism_err(&model(
        "formula f = g;\nformula g = f;",
        "  [a] f -> (s'=1);",
    ));
    assert!(matches!(e.kind, PrismErrorKind::Cycle(_)), "{e}");
}

/// Two modules: `m` moves `s` on [a] and [b], `n` moves `x` on [a] only.
fn two(cmds_m: &str, cmds_n: &str) -> String {
    format!(
        "pomdp\nobservables s endobservables\nglobal g : [0..1];\nmodule m\n  s : [0..3];\n{cmds_m}\nendmodule\nmodule n\n  x : [0..2];\n{cmds_n}\nendmodule\n"
    )
}

#[test]
fn errors_in_products_of_modules() {
    // Probabilities that do not sum to one in one of two synchronised commands.
    let e = prism_err(&two(
        "  [a] s=0 -> 0.5:(s'=1) + 0.5:(s'=2);",
        "  [a] x=0 -> 0.5:(x'=1) + 0.4:(x'=2);",
    ));
    assert!(
        matches!(&e.kind, PrismErrorKind::ProbabilitySum { action, state, .. } if action == "a" && state == "g=0,s=0,x=0"),
        "{e}"
    );
    assert_eq!((e.line, e.column), (10, 3), "{e}");
    // An update out of range, taken only in the product.
    let e = prism_err(&two("  [a] s<3 -> (s'=s+1);", "  [a] true -> (x'=x+1);"));
    assert!(
        matches!(&e.kind, PrismErrorKind::UpdateOutOfRange { var, value: 3, .. } if var == "x"),
        "{e}"
    );
    assert_eq!((e.line, e.column), (10, 3), "{e}");
    // Two synchronised commands writing one global.
    let e = prism_err(&two(
        "  [a] s=0 -> (s'=1) & (g'=1);",
        "  [a] x=0 -> (x'=1) & (g'=0);",
    ));
    assert!(
        matches!(&e.kind, PrismErrorKind::SyncConflict { var, other_line: 6, .. } if var == "g"),
        "{e}"
    );
    assert_eq!((e.line, e.column), (10, 3), "{e}");
    // A module writing another module's variable.
    let e = prism_err(&two("  [a] s=0 -> (x'=1);", "  [a] x=0 -> (x'=1);"));
    assert!(matches!(e.kind, PrismErrorKind::NotWritable { .. }), "{e}");
    assert_eq!((e.line, e.column), (6, 15), "{e}");
    // Two enabled commands of one action in one module.
    let e = prism_err(&two(
        "  [a] s=0 -> (s'=1);\n  [a] s<2 -> (s'=2);",
        "  [a] true -> true;",
    ));
    assert!(
        matches!(
            e.kind,
            PrismErrorKind::OverlappingGuards { other_line: 6, .. }
        ),
        "{e}"
    );
    assert_eq!((e.line, e.column), (7, 3), "{e}");
}

#[test]
fn a_blocked_synchronisation_is_a_deadlock_with_a_note() {
    // [a] of n is blocked in x=1 by m (whose [a] needs s=0): that state
    // has no command, so it gets Storm's self-loop, and the reader says why.
    let m = prism::parse(&two(
        "  [a] s=0 -> (s'=1);\n  [b] s=1 -> (s'=2);",
        "  [a] true -> (x'=1);",
    ))
    .unwrap();
    assert_eq!(m.deadlocks.len(), 1);
    let note = m.warnings.join("\n");
    assert!(
        note.contains("1 reachable state enable no command")
            && note.contains("[a] of module n (line 11) is blocked by module m"),
        "{note}"
    );
}

#[test]
fn unknown_variables_in_guards_and_updates() {
    let e = prism_err(&model("", "  [a] s=0 & q=1 -> (s'=1);"));
    assert_eq!(e.kind, PrismErrorKind::UnknownIdentifier("q".into()));
    assert_eq!((e.line, e.column), (7, 13));
    let e = prism_err(&model("", "  [a] s=0 -> (q'=1);"));
    assert_eq!(e.kind, PrismErrorKind::UnknownIdentifier("q".into()));
    assert_eq!((e.line, e.column), (7, 15));
    let e = prism_err(&model("", "  [a] s=0 -> (s'=q+1);"));
    assert_eq!(e.kind, PrismErrorKind::UnknownIdentifier("q".into()));
    assert_eq!((e.line, e.column), (7, 18));
}

#[test]
fn undeclared_observable() {
    let e =
        prism_err("pomdp\nobservables o, zz endobservables\nmodule m\n  o : [0..1];\nendmodule\n");
    assert_eq!(e.kind, PrismErrorKind::UndeclaredObservable("zz".into()));
    assert_eq!((e.line, e.column), (2, 16));
}

#[test]
fn probabilities_must_sum_to_one() {
    let e = prism_err(&model("", "  [a] s=0 -> 0.5 : (s'=1) + 0.4 : (s'=2);"));
    let msg = e.to_string();
    match &e.kind {
        PrismErrorKind::ProbabilitySum { action, sum, state } => {
            assert_eq!(action, "a");
            assert!((sum - 0.9).abs() < 1e-12);
            assert_eq!(state, "s=0,o=0");
        }
        k => panic!("{k:?}"),
    }
    assert_eq!((e.line, e.column), (7, 3), "{msg}");
    assert!(
        msg.contains("action `a`") && msg.contains("line 7"),
        "{msg}"
    );
    // A fraction and a negative probability.
    let e = prism_err(&model("", "  [a] s=0 -> 4/3 : (s'=1) + -1/3 : (s'=2);"));
    assert!(
        matches!(e.kind, PrismErrorKind::BadProbability { .. }),
        "{e}"
    );
    // Several branches need probabilities.
    let e = prism_err(&model("", "  [a] s=0 -> (s'=1) + (s'=2);"));
    assert_eq!(e.kind, PrismErrorKind::MissingProbability);
}

#[test]
fn overlapping_guards_name_both_lines() {
    let e = prism_err(&model(
        "",
        "  [a] s=0 -> (s'=1);\n  [b] s=0 -> (s'=2);\n  [a] s<=1 -> (s'=3);",
    ));
    let msg = e.to_string();
    match &e.kind {
        PrismErrorKind::OverlappingGuards {
            action,
            other_line,
            state,
        } => {
            assert_eq!(
                (action.as_str(), *other_line, state.as_str()),
                ("a", 7, "s=0,o=0")
            );
        }
        k => panic!("{k:?}"),
    }
    assert_eq!((e.line, e.column), (9, 3));
    assert!(msg.contains("line 9") && msg.contains("line 7"), "{msg}");
}

#[test]
fn different_action_sets_under_one_observation() {
    // s=0 and s=1 both show o=0 but enable {a} and {a, b}.
    let e = prism_err(&model(
        "",
        "  [a] s=0 -> (s'=1);\n  [a] s=1 -> (s'=0);\n  [b] s=1 -> (s'=1);",
    ));
    match &e.kind {
        PrismErrorKind::InconsistentActions(c) => {
            assert_eq!(c.observation, "o=0");
            assert_eq!(c.actions, vec!["a".to_string()]);
            assert_eq!(c.other_actions, vec!["a".to_string(), "b".to_string()]);
            assert!(e.to_string().contains("Storm refuses"), "{e}");
        }
        k => panic!("{k:?}"),
    }
    assert_eq!((e.line, e.column), (2, 1));
}

#[test]
fn state_limit() {
    let text = "pomdp\nobservables o endobservables\nmodule m\n  s : [0..1000] init 0;\n  o : [0..0];\n  [a] s<1000 -> (s'=s+1);\nendmodule\n";
    let config = PrismConfig {
        max_states: 100,
        ..PrismConfig::default()
    };
    let e = prism::parse_with(text, &config).unwrap_err();
    assert_eq!(e.kind, PrismErrorKind::TooManyStates { limit: 100 });
    assert_eq!((e.line, e.column), (6, 3));
    assert_eq!(prism::parse(text).unwrap().pomdp.n_states(), 1001);
    let config = PrismConfig {
        max_transitions: 10,
        ..PrismConfig::default()
    };
    let e = prism::parse_with(text, &config).unwrap_err();
    assert_eq!(e.kind, PrismErrorKind::TooManyTransitions { limit: 10 });
}

#[test]
fn ranges_types_and_syntax() {
    let e = prism_err(&model("", "  [a] s=0 -> (s'=4);"));
    assert!(
        matches!(
            e.kind,
            PrismErrorKind::UpdateOutOfRange {
                value: 4,
                lo: 0,
                hi: 3,
                ..
            }
        ),
        "{e}"
    );
    assert_eq!((e.line, e.column), (7, 3));
    let e = prism_err(&model("", "  [a] s+1 -> (s'=1);"));
    assert!(matches!(e.kind, PrismErrorKind::Type(_)), "{e}");
    assert_eq!((e.line, e.column), (7, 7));
    let e = prism_err(&model("", "  [a] s=0 -> (s'=1)"));
    assert!(matches!(e.kind, PrismErrorKind::Expected { .. }), "{e}");
    assert_eq!((e.line, e.column), (8, 1));
    let e = prism_err(&model("", "  [a] s=0 -> (s'=1); #"));
    assert_eq!(e.kind, PrismErrorKind::UnexpectedChar('#'));
    assert_eq!((e.line, e.column), (7, 22));
    let e = prism_err(
        "pomdp\nobservables o endobservables\nmodule m\n  o : [0..1] init 2;\nendmodule\n",
    );
    assert!(
        matches!(e.kind, PrismErrorKind::InitOutOfRange { .. }),
        "{e}"
    );
    assert_eq!((e.line, e.column), (4, 19));
    let e = prism_err("pomdp\nmodule m\n  o : [0..1];\nendmodule\n");
    assert_eq!(e.kind, PrismErrorKind::NoObservables);
    let ok = model(
        "const double p = 0.5;",
        "  [a] s=0 -> p : (s'=1) + 1-p : (s'=2);",
    );
    assert_eq!(prism::parse(&ok).unwrap().pomdp.n_states(), 3);
    let e = prism_err(&model("const int p = 0.5;", ""));
    assert!(matches!(e.kind, PrismErrorKind::Type(_)), "{e}");
    assert_eq!((e.line, e.column), (3, 15));
}

fn drn(body: &str) -> String {
    format!("@type: POMDP\n@parameters\n\n@reward_models\n\n@nr_states\n2\n@nr_choices\n2\n@model\n{body}")
}

const GOOD_BODY: &str =
    "state 0 {0} init\n\taction a\n\t\t1 : 1\nstate 1 {1}\n\taction a\n\t\t1 : 1\n";

fn drn_err(text: &str) -> drn::DrnError {
    match drn::parse(text) {
        Ok(_) => panic!("expected an error for\n{text}"),
        Err(e) => e,
    }
}

#[test]
fn drn_errors() {
    assert_eq!(drn::parse(&drn(GOOD_BODY)).unwrap().pomdp.n_states(), 2);
    let e = drn_err(&drn(GOOD_BODY).replace("POMDP", "MDP"));
    assert!(
        matches!(e.kind, DrnErrorKind::NotSupported(_))
            && e.to_string().contains("not supported yet"),
        "{e}"
    );
    assert_eq!(e.line, 1);
    let e = drn_err(&drn(GOOD_BODY).replace("@parameters\n\n", "@parameters\np q\n"));
    assert!(matches!(e.kind, DrnErrorKind::NotSupported(_)), "{e}");
    assert_eq!(e.line, 3);
    let e = drn_err(&drn(
        &GOOD_BODY.replace("1 : 1\nstate 1", "1 : 0.7\nstate 1")
    ));
    assert!(
        matches!(&e.kind, DrnErrorKind::ProbabilitySum { action, state: 0, .. } if action == "a"),
        "{e}"
    );
    assert_eq!(e.line, 12, "{e}");
    let e = drn_err(&drn(
        &GOOD_BODY.replace("\t\t1 : 1\nstate", "\t\t7 : 1\nstate")
    ));
    assert_eq!(
        e.kind,
        DrnErrorKind::BadTarget {
            target: 7,
            n_states: 2
        }
    );
    assert_eq!((e.line, e.column), (13, 3));
    let e = drn_err(&drn(&GOOD_BODY.replace("state 1", "state 2")));
    assert_eq!(
        e.kind,
        DrnErrorKind::StateOrder {
            expected: 1,
            found: 2
        }
    );
    assert_eq!((e.line, e.column), (14, 7));
    let e = drn_err(&drn(&GOOD_BODY.replace(" init", "")));
    assert_eq!(e.kind, DrnErrorKind::NoInitialState);
    // One choice per state, different actions, one observation: Storm's
    // rule lets each state take its choice whatever the agent picks.
    let forced = drn::parse(&drn(&GOOD_BODY
        .replace("{1}", "{0}")
        .replace("state 1 {0}\n\taction a", "state 1 {0}\n\taction b")))
    .unwrap();
    assert_eq!(forced.sink, None);
    // Two choices in one state and one in the other are refused.
    let e = drn_err(
        &drn(&GOOD_BODY.replace("{1}", "{0}").replace(
            "state 1 {0}\n\taction a\n\t\t1 : 1\n",
            "state 1 {0}\n\taction a\n\t\t1 : 1\n\taction b\n\t\t1 : 1\n",
        ))
        .replace("@nr_choices\n2", "@nr_choices\n3"),
    );
    assert!(
        matches!(e.kind, DrnErrorKind::InconsistentActions(_)),
        "{e}"
    );
    let e = drn_err(&drn(&GOOD_BODY.replace(
        "\t\t1 : 1\nstate",
        "\t\t1 : 1\n\taction a\n\t\t1 : 1\nstate",
    )));
    assert!(
        matches!(e.kind, DrnErrorKind::DuplicateAction { state: 0, .. }),
        "{e}"
    );
    assert_eq!(e.line, 14);
    let e = drn_err(&drn(
        &GOOD_BODY.replace("\t\t1 : 1\nstate", "\t\t1 : x\nstate")
    ));
    assert!(matches!(e.kind, DrnErrorKind::Expected { .. }), "{e}");
    assert_eq!((e.line, e.column), (13, 7));
    let e = drn_err(&drn(
        &GOOD_BODY.replace("\t\t1 : 1\nstate", "\t\t1 : 1.5\nstate")
    ));
    assert_eq!(e.kind, DrnErrorKind::BadProbability(1.5));
    let e = drn_err(&drn(&GOOD_BODY.replace("{1}", "")));
    assert!(matches!(e.kind, DrnErrorKind::Expected { .. }), "{e}");
    let e = drn_err(&drn(GOOD_BODY).replace("@nr_states\n2", "@nr_states\n3"));
    assert!(
        matches!(
            e.kind,
            DrnErrorKind::Count {
                declared: 3,
                found: 2,
                ..
            }
        ),
        "{e}"
    );
    let config = PrismConfig {
        max_states: 1,
        ..PrismConfig::default()
    };
    let e = drn::parse_with(&drn(GOOD_BODY), &config).unwrap_err();
    assert_eq!(
        e.kind,
        DrnErrorKind::TooManyStates {
            n_states: 2,
            limit: 1
        }
    );
    let e = drn_err(&drn(&GOOD_BODY.replace("state 1 {1}", "state 1 {1} !2")));
    assert!(matches!(e.kind, DrnErrorKind::NotSupported(_)), "{e}");
}

/// Found by the fuzzer: deep nesting was a stack overflow.
#[test]
fn deep_nesting_is_an_error_not_a_stack_overflow() {
    for deep in [
        format!("{}s=0{}", "(".repeat(10_000), ")".repeat(10_000)),
        format!("{}1 = 1", "-".repeat(10_000)),
        format!("{}true", "!".repeat(10_000)),
    ] {
        let text = model(&format!("label \"deep\" = {deep};\n"), "");
        let e = prism::parse(&text).unwrap_err();
        assert!(e.to_string().contains("nested"), "{e}");
    }
}
