//! Hand-checked automata: exact sizes and the transitions that matter for
//! the paper's formulas and for `G F a`, `F G a`, `G(a -> F b)`; the
//! printers; the limits.

use pomcheck::automaton::{dot, hoa, translate, view::AutomatonView, Dra, TranslateError};
use pomcheck::ltl::{parse, Formula};

fn dra(f: &str) -> Dra {
    translate(&parse(f).unwrap()).unwrap()
}

/// The letter in which exactly `names` hold.
fn letter(d: &Dra, names: &[&str]) -> u32 {
    names
        .iter()
        .map(|n| 1u32 << d.ap_index(n).unwrap_or_else(|| panic!("no ap {n}")))
        .sum()
}

fn in_inf(d: &Dra, q: u32) -> bool {
    d.pairs.iter().any(|p| p.inf.contains(&q))
}

fn in_fin(d: &Dra, q: u32) -> bool {
    d.pairs.iter().any(|p| p.fin.contains(&q))
}

/// A rejecting sink: loops on every letter and is in no Inf set.
fn is_rejecting_sink(d: &Dra, q: u32) -> bool {
    (0..d.n_letters() as u32).all(|a| d.step(q, a) == q) && !in_inf(d, q)
}

/// An accepting sink: loops on every letter, in Inf, in no Fin.
fn is_accepting_sink(d: &Dra, q: u32) -> bool {
    (0..d.n_letters() as u32).all(|a| d.step(q, a) == q) && in_inf(d, q) && !in_fin(d, q)
}

#[test]
fn g_not_c_is_one_state_and_a_sink() {
    let d = dra("G !C");
    assert_eq!(d.aps, vec!["C"]);
    assert_eq!(d.n_states, 2);
    let q0 = d.initial;
    assert_eq!(d.step(q0, letter(&d, &[])), q0);
    assert!(in_inf(&d, q0) && !in_fin(&d, q0));
    let sink = d.step(q0, letter(&d, &["C"]));
    assert_ne!(sink, q0);
    assert!(is_rejecting_sink(&d, sink));
}

#[test]
fn two_reach_goals_avoiding_c_is_four_states_and_a_sink() {
    let d = dra("!C U A & !C U B");
    assert_eq!(d.aps, vec!["A", "B", "C"]);
    assert_eq!(d.n_states, 5);
    let q0 = d.initial;
    let after_a = d.step(q0, letter(&d, &["A"]));
    let after_b = d.step(q0, letter(&d, &["B"]));
    let done = d.step(q0, letter(&d, &["A", "B"]));
    let sink = d.step(q0, letter(&d, &["C"]));
    let all = [q0, after_a, after_b, done, sink];
    for (i, x) in all.iter().enumerate() {
        for y in &all[i + 1..] {
            assert_ne!(x, y);
        }
    }
    assert_eq!(d.step(q0, letter(&d, &[])), q0);
    // A and B together complete both goals, even with C (the goal holds now).
    assert_eq!(d.step(q0, letter(&d, &["A", "B", "C"])), done);
    assert_eq!(d.step(after_a, letter(&d, &["B"])), done);
    assert_eq!(d.step(after_a, letter(&d, &["C"])), sink);
    assert_eq!(d.step(after_a, letter(&d, &["A"])), after_a);
    assert_eq!(d.step(after_b, letter(&d, &["A", "C"])), done);
    assert!(is_accepting_sink(&d, done));
    assert!(is_rejecting_sink(&d, sink));
    assert!(!in_inf(&d, q0) && !in_inf(&d, after_a) && !in_inf(&d, after_b));
}

#[test]
fn good_exit_not_bad_is_four_states_and_a_sink() {
    let d = dra("F good & F exit & G !bad");
    assert_eq!(d.n_states, 5);
    let q0 = d.initial;
    let g = d.step(q0, letter(&d, &["good"]));
    let e = d.step(q0, letter(&d, &["exit"]));
    let both = d.step(q0, letter(&d, &["good", "exit"]));
    let sink = d.step(q0, letter(&d, &["good", "exit", "bad"]));
    assert_eq!(d.step(g, letter(&d, &["exit"])), both);
    assert_eq!(d.step(e, letter(&d, &["good"])), both);
    assert_eq!(d.step(g, letter(&d, &["good"])), g);
    assert_eq!(d.step(both, letter(&d, &[])), both);
    assert_eq!(d.step(both, letter(&d, &["bad"])), sink);
    assert!(in_inf(&d, both) && !in_fin(&d, both));
    assert!(is_rejecting_sink(&d, sink));
    for q in [q0, g, e] {
        assert!(!in_inf(&d, q));
        assert_eq!(d.step(q, letter(&d, &["bad"])), sink);
    }
}

#[test]
fn not_det_until_b_is_two_states_and_a_sink() {
    let d = dra("!det U b");
    assert_eq!(d.n_states, 3);
    let q0 = d.initial;
    let win = d.step(q0, letter(&d, &["b", "det"]));
    assert!(is_accepting_sink(&d, win));
    assert_eq!(d.step(q0, letter(&d, &[])), q0);
    assert!(is_rejecting_sink(&d, d.step(q0, letter(&d, &["det"]))));
    assert!(!in_inf(&d, q0));
}

#[test]
fn g_not_bad_and_f_good_f_exit() {
    let d = dra("G !bad");
    assert_eq!(d.n_states, 2);
    let d = dra("F good & F exit");
    // Waiting for both, for good, for exit; done.
    assert_eq!(d.n_states, 4);
}

#[test]
fn infinitely_often_a_is_a_two_state_buchi_automaton() {
    let d = dra("G F a");
    assert_eq!(d.n_states, 2);
    assert_eq!(d.pairs.len(), 1);
    assert!(d.pairs[0].fin.is_empty());
    for q in 0..2 {
        assert!(in_inf(&d, d.step(q, letter(&d, &["a"]))));
        assert!(!in_inf(&d, d.step(q, letter(&d, &[]))));
    }
}

#[test]
fn eventually_always_a_is_a_two_state_co_buchi_automaton() {
    let d = dra("F G a");
    assert_eq!(d.n_states, 2);
    assert_eq!(d.pairs.len(), 1);
    for q in 0..2 {
        let on_a = d.step(q, letter(&d, &["a"]));
        let on_not_a = d.step(q, letter(&d, &[]));
        assert!(in_inf(&d, on_a) && !in_fin(&d, on_a));
        assert!(in_fin(&d, on_not_a));
    }
}

#[test]
fn response_is_a_two_state_buchi_automaton() {
    let d = dra("G(a -> F b)");
    assert_eq!(d.n_states, 2);
    let idle = d.initial;
    assert!(in_inf(&d, idle));
    let waiting = d.step(idle, letter(&d, &["a"]));
    assert_ne!(waiting, idle);
    assert!(!in_inf(&d, waiting));
    assert_eq!(d.step(idle, letter(&d, &["a", "b"])), idle);
    assert_eq!(d.step(waiting, letter(&d, &["a"])), waiting);
    assert_eq!(d.step(waiting, letter(&d, &["b"])), idle);
}

#[test]
fn constants() {
    let t = dra("true");
    assert_eq!(t.n_states, 1);
    assert!(t.accepts_lasso(&[], &[0]));
    let f = dra("false");
    assert_eq!(f.n_states, 1);
    assert!(!f.accepts_lasso(&[], &[0]));
    assert!(dra("a & !a").pairs.is_empty());
}

#[test]
fn hoa_output_has_the_required_headers() {
    let h = hoa::to_hoa(&dra("!C U A & !C U B"));
    for line in [
        "HOA: v1",
        "States: 5",
        "Start: 0",
        "AP: 3 \"A\" \"B\" \"C\"",
        "acc-name: Rabin 1",
        "Acceptance: 2 (Fin(0)&Inf(1))",
        "properties: trans-labels explicit-labels state-acc deterministic complete",
        "--BODY--",
        "[0&1] 3",
        "--END--",
    ] {
        assert!(h.lines().any(|l| l == line), "missing {line:?} in\n{h}");
    }
}

#[test]
fn dot_and_view_show_guards_and_marks() {
    let d = dra("G(a -> F b)");
    let g = dot::to_dot(&d);
    assert!(g.starts_with("digraph"));
    assert!(g.contains("label=\"a & !b\""), "{g}");
    assert!(g.contains("I0"), "{g}");
    let v = AutomatonView::of(&d);
    assert_eq!(v.aps, vec!["a", "b"]);
    assert_eq!(v.states.len(), 2);
    assert_eq!(v.states[0].inf, vec![0]);
    let labels: Vec<&str> = v.edges.iter().map(|e| e.label.as_str()).collect();
    assert_eq!(labels, vec!["!a | b", "a & !b", "b", "!b"]);
    let t = AutomatonView::of(&dra("G !C"));
    assert!(t.edges.iter().any(|e| e.label == "true"));
    let json = serde_json::to_string(&v).unwrap();
    assert!(json.contains("\"label\":\"a & !b\""));
}

#[test]
fn too_many_propositions_is_an_error() {
    let names: Vec<String> = (0..17).map(|i| format!("p{i}")).collect();
    let f = parse(&names.join(" & ")).unwrap();
    assert!(matches!(
        translate(&f),
        Err(TranslateError::TooManyAps { given: 17, .. })
    ));
}

#[test]
fn deep_formulas_translate_or_fail_cleanly() {
    let f = parse(&format!("{}a", "X ".repeat(200))).unwrap();
    let d = translate(&f).unwrap();
    assert_eq!(d.n_states, 203);
    let mut deep = Formula::atom("a");
    for _ in 0..1500 {
        deep = Formula::negation(deep);
    }
    assert!(matches!(
        translate(&deep),
        Err(TranslateError::TooDeep { .. })
    ));
}
