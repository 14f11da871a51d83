//! The exact inclusion check of deterministic Rabin automata against the
//! semantics of LTL: every counterexample it returns must separate the two
//! formulas, and when it finds none, no sampled lasso word may separate
//! them.

use pomcheck::automaton::equiv::{counterexample, equivalent};
use pomcheck::automaton::translate;
use pomcheck::ltl::{self, lasso, random, Formula};
use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};

/// `f` conjoined with tautologies over `a` and `b`, so that every automaton
/// reads the same alphabet.
fn over_ab(f: &Formula) -> Formula {
    ltl::parse(&format!("({f}) & (a | !a) & (b | !b)")).expect("reparses")
}

#[test]
fn counterexamples_separate_the_formulas_and_inclusions_hold_on_samples() {
    let mut rng = StdRng::seed_from_u64(7);
    let config = random::Config {
        aps: vec!["a".into(), "b".into()],
        max_size: 8,
    };
    let (mut separated, mut included) = (0, 0);
    for _ in 0..1500 {
        let f = over_ab(&random::formula(&mut rng, &config));
        let g = over_ab(&random::formula(&mut rng, &config));
        let (a, b) = (translate(&f).expect("f"), translate(&g).expect("g"));
        match counterexample(&a, &b) {
            Some((u, v)) => {
                assert!(!v.is_empty(), "{f} vs {g}: empty cycle");
                assert!(
                    lasso::holds(&f, &u, &v) && !lasso::holds(&g, &u, &v),
                    "{f} vs {g}: {u:?}·{v:?}^ω does not separate them"
                );
                separated += 1;
            }
            None => {
                for _ in 0..100 {
                    let u: Vec<u32> = (0..rng.random_range(0..4))
                        .map(|_| rng.random_range(0..4))
                        .collect();
                    let v: Vec<u32> = (0..rng.random_range(1..5))
                        .map(|_| rng.random_range(0..4))
                        .collect();
                    assert!(
                        !lasso::holds(&f, &u, &v) || lasso::holds(&g, &u, &v),
                        "{f} is said to imply {g}, but not on {u:?}·{v:?}^ω"
                    );
                }
                included += 1;
            }
        }
    }
    // Both outcomes are exercised.
    assert!(
        separated > 100 && included > 100,
        "{separated} / {included}"
    );
}

#[test]
fn equivalent_rewritings_are_recognised() {
    for (x, y) in [
        ("G F a", "!F G !a"),
        ("a U b", "!(!a R !b)"),
        ("G (a -> F b)", "!F (a & G !b)"),
        ("F G a | F G b", "F (G a | G b)"),
    ] {
        let (f, g) = (
            over_ab(&ltl::parse(x).unwrap()),
            over_ab(&ltl::parse(y).unwrap()),
        );
        assert!(
            equivalent(&translate(&f).unwrap(), &translate(&g).unwrap()),
            "{x} ≡ {y}"
        );
    }
}
