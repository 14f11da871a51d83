//! The translator against the direct semantics of LTL on lasso words:
//! random formulas, the specification patterns and the paper's formulas.

mod common;

use pomcheck::automaton::{translate, Dra};
use pomcheck::ltl::{self, lasso, nnf::Store, random, Formula};
use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};

fn random_word(rng: &mut StdRng, n_letters: u32, max_len: usize, min_len: usize) -> Vec<u32> {
    let len = rng.random_range(min_len..=max_len);
    (0..len).map(|_| rng.random_range(0..n_letters)).collect()
}

/// Compares the automaton with the semantics on `n_words` random lassos;
/// returns the first disagreement.
fn check(f: &Formula, dra: &Dra, rng: &mut StdRng, n_words: usize) -> Result<(), String> {
    assert_eq!(dra.aps, f.atoms(), "automaton propositions of {f}");
    let (store, root) = Store::from_formula(f);
    let n_letters = 1u32 << dra.aps.len();
    for _ in 0..n_words {
        let u = random_word(rng, n_letters, 4, 0);
        let v = random_word(rng, n_letters, 4, 1);
        let want = lasso::holds_in(&store, root, &u, &v);
        let got = dra.accepts_lasso(&u, &v);
        if want != got {
            return Err(format!(
                "{f}: on {u:?}·{v:?}^ω the formula is {want} but the automaton says {got}"
            ));
        }
    }
    Ok(())
}

fn dac_patterns() -> Vec<String> {
    let text = common::read_shared("reference/dac-patterns.ltl");
    text.lines()
        .map(str::trim)
        .filter(|l| !l.is_empty())
        .map(String::from)
        .collect()
}

#[test]
fn ten_thousand_random_formulas_agree_with_the_semantics() {
    let mut rng = StdRng::seed_from_u64(20200207);
    let config = random::Config {
        aps: vec!["a".into(), "b".into(), "c".into()],
        max_size: 15,
    };
    let mut failures = Vec::new();
    for _ in 0..10_000 {
        let f = random::formula(&mut rng, &config);
        let dra = translate(&f).unwrap_or_else(|e| panic!("{f}: {e}"));
        if let Err(e) = check(&f, &dra, &mut rng, 12) {
            failures.push(e);
        }
    }
    assert!(
        failures.is_empty(),
        "{} disagreements, first ones:\n{}",
        failures.len(),
        failures[..failures.len().min(10)].join("\n")
    );
}

#[test]
fn specification_patterns_agree_with_the_semantics() {
    let patterns = dac_patterns();
    assert_eq!(patterns.len(), 55);
    let mut rng = StdRng::seed_from_u64(1999);
    for p in &patterns {
        let f = ltl::parse(p).unwrap_or_else(|e| panic!("{p}: {e}"));
        let dra = translate(&f).unwrap_or_else(|e| panic!("{p}: {e}"));
        check(&f, &dra, &mut rng, 300).unwrap();
        // The size target of the translator (the benchmark reports them all).
        assert!(dra.n_states <= 30, "{p}: {} states", dra.n_states);
    }
}

#[test]
fn paper_formulas_agree_with_the_semantics() {
    let mut rng = StdRng::seed_from_u64(2020);
    for p in [
        "G !C",
        "!C U A & !C U B",
        "F good & F exit & G !bad",
        "!det U b",
        "G !bad",
        "F good & F exit",
        "G F a",
        "F G a",
        "G(a -> F b)",
    ] {
        let f = ltl::parse(p).unwrap();
        let dra = translate(&f).unwrap();
        check(&f, &dra, &mut rng, 2000).unwrap();
    }
}
