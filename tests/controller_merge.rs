//! Merging a controller's equivalent nodes keeps its value exactly: the
//! merged controller's chain is the original's with the states `(s, q, n)`
//! of equivalent nodes lumped, which these tests check transition by
//! transition (a lumping that keeps `(s, q)` keeps the probability of every
//! ω-regular property of the `(s, q)` sequence, φ among them), besides the
//! certified intervals and, on small models, the exact fractions.

use std::collections::HashMap;

use pomcheck::automaton::translate::translate;
use pomcheck::chain::{self, Chain, ChainConfig};
use pomcheck::controller::{fsc, merge, Controller, Node};
use pomcheck::ltl;
use pomcheck::model::load::load_model;
use pomcheck::model::Pomdp;
use pomcheck::pipeline::{check_full, CheckConfig};

fn data(name: &str) -> String {
    format!("{}/tests/data/ltl/{name}", env!("CARGO_MANIFEST_DIR"))
}

fn model(name: &str) -> Pomdp {
    load_model(&data(name)).expect("model")
}

/// Checks that `merged`'s chain is the lumping of `original`'s by `class`.
fn assert_lumped(original: &Chain, merged: &Chain, class: &[u32]) {
    let image = |s: u32| {
        let (m, q, n) = original.triple[s as usize];
        let n2 = class[n as usize];
        assert_ne!(n2, u32::MAX, "a chain state's node is reachable");
        merged
            .state(m, q, n2)
            .unwrap_or_else(|| panic!("({m}, {q}, {n}) has no image"))
    };
    let mut hit = vec![false; merged.triple.len()];
    for s in 0..original.triple.len() as u32 {
        let t = image(s);
        hit[t as usize] = true;
        let mut lumped: HashMap<u32, f64> = HashMap::new();
        for c in original.mdp.choices(s as usize) {
            for (&u, &p) in original
                .mdp
                .successors(c)
                .iter()
                .zip(original.mdp.probabilities(c))
            {
                *lumped.entry(image(u)).or_default() += p;
            }
        }
        let mut row: HashMap<u32, f64> = HashMap::new();
        for c in merged.mdp.choices(t as usize) {
            for (&u, &p) in merged
                .mdp
                .successors(c)
                .iter()
                .zip(merged.mdp.probabilities(c))
            {
                *row.entry(u).or_default() += p;
            }
        }
        assert_eq!(lumped.len(), row.len(), "state {s}: the same successors");
        for (u, p) in &lumped {
            let q = row.get(u).copied().unwrap_or(f64::NAN);
            assert!(
                (p - q).abs() <= 1e-12,
                "state {s} → {u}: {p} lumped, {q} merged"
            );
        }
    }
    assert!(
        hit.iter().all(|&h| h),
        "every merged chain state is an image"
    );
    let mut initial: HashMap<u32, f64> = HashMap::new();
    for &(s, p) in &original.initial {
        *initial.entry(image(s)).or_default() += p;
    }
    for &(t, p) in &merged.initial {
        assert!((initial.get(&t).copied().unwrap_or(0.0) - p).abs() <= 1e-12);
    }
}

/// Merges `c`, checks the lumping, and compares the values; returns the
/// node counts before and after, and the exact value when there is one.
fn check_merge(m: &Pomdp, formula: &str, c: &Controller) -> (usize, usize, Option<String>) {
    let dra = translate(&ltl::parse(formula).expect("formula")).expect("automaton");
    let config = ChainConfig::default();
    let c = c.restrict(&c.reachable_nodes());
    let (e, original) = chain::evaluate(m, &dra, &c, &config).expect("chain");
    let mg = merge(&c);
    let (e2, merged) = chain::evaluate(m, &dra, &mg.controller, &config).expect("merged chain");
    assert_lumped(&original, &merged, &mg.class);
    assert!(
        e.lower <= e2.upper && e2.lower <= e.upper,
        "{formula}: [{}, {}] and merged [{}, {}] are disjoint",
        e.lower,
        e.upper,
        e2.lower,
        e2.upper
    );
    assert_eq!(e.exact, e2.exact, "{formula}: the exact values");
    assert!(e2.states <= e.states);
    let again = merge(&mg.controller);
    assert_eq!(again.nodes_after, mg.nodes_after, "merging is idempotent");
    (
        mg.nodes_before,
        mg.nodes_after,
        e.exact.map(|f| f.to_string()),
    )
}

/// `c` unrolled `k` times: `k` copies of every node, each copy's moves
/// going to the next copy (the last to the first) — equivalent nodes a merge
/// must find again.
fn unrolled(c: &Controller, k: usize) -> Controller {
    let n = c.nodes.len() as u32;
    let nodes = (0..k as u32)
        .flat_map(|copy| {
            let next_copy = (copy + 1) % k as u32;
            c.nodes.iter().map(move |node| Node {
                act: node.act.clone(),
                next: node.next.iter().map(|&m| next_copy * n + m).collect(),
            })
        })
        .collect();
    Controller { nodes, ..c.clone() }
}

#[test]
fn merging_keeps_the_exact_value_on_small_models() {
    for (name, formula, file) in [
        ("alternate.json", "G F p", "alternate-two-node.fsc.json"),
        ("alternate.json", "G F p", "alternate-always-a.fsc.json"),
        ("guess.json", "G p", "guess-always-a.fsc.json"),
    ] {
        let m = model(name);
        let text = std::fs::read_to_string(data(file)).unwrap();
        let c = fsc::parse(&text, &m).unwrap();
        let base = c.restrict(&c.reachable_nodes()).nodes.len();
        let (before, after, exact) = check_merge(&m, formula, &unrolled(&c, 5));
        assert_eq!(
            (before, after),
            (5 * base, base),
            "{file} unrolled five times"
        );
        assert!(exact.is_some(), "{file}: an exact value to compare");
    }
    // The controllers `check` certifies.
    for (name, formula) in [
        ("guess.json", "G p"),
        ("sense.json", "G p"),
        ("alternate.json", "G F p"),
        ("perpair.json", "F G p"),
    ] {
        let m = model(name);
        let checked = check_full(&m, formula, &CheckConfig::default()).expect("check");
        if let Some(c) = &checked.certificate.controller {
            check_merge(&m, formula, c);
            check_merge(&m, formula, &unrolled(c, 3));
        }
    }
}

#[test]
fn a_certified_drone_controller_merges_with_the_same_value() {
    // drone [5,5], `GF b & FG !det`: the lower bound comes from the
    // plan+supports controller, thousands of nodes on a chain of tens of
    // thousands of states (within a fixed work budget, so the same on every
    // machine; the default run's 33,823 nodes are in docs/results.md).
    let m = load_model("drone:5").unwrap();
    let formula = "GF b & FG !det";
    let config = CheckConfig {
        max_backups: Some(3_000),
        ..CheckConfig::default()
    };
    let checked = check_full(&m, formula, &config).expect("check");
    let c = checked
        .certificate
        .controller
        .as_ref()
        .expect("a controller");
    let (before, after, _) = check_merge(&m, formula, c);
    assert!(before > 1_000, "a large controller: {before} nodes");
    assert!(after < before, "{before} → {after}");
    eprintln!("drone:5 {formula}: {before} nodes → {after}");
}

#[test]
fn the_lumping_check_refuses_a_wrong_merge() {
    // alternate-two-node plays a, b, a, b, …; lumping its two nodes into one
    // (as if "always a") changes the chain, and the check must say so.
    let m = model("alternate.json");
    let dra = translate(&ltl::parse("G F p").unwrap()).unwrap();
    let text = std::fs::read_to_string(data("alternate-two-node.fsc.json")).unwrap();
    let c = fsc::parse(&text, &m).unwrap();
    let (_, original) = chain::evaluate(&m, &dra, &c, &ChainConfig::default()).unwrap();
    let always_a = pomcheck::controller::memoryless(vec![(0, 1.0)], 2, 2);
    let (_, wrong) = chain::evaluate(&m, &dra, &always_a, &ChainConfig::default()).unwrap();
    let refused = std::panic::catch_unwind(|| assert_lumped(&original, &wrong, &[0, 0]));
    assert!(refused.is_err());
}
