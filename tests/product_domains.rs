//! The product on the paper's domains: values known in closed form or from
//! the reference, and the shortcut against the automaton product.

use pomcheck::automaton::translate::translate;
use pomcheck::ltl::parse;
use pomcheck::model::load::load_model;
use pomcheck::product::{build, reduce, ProductConfig, ReachabilityProblem};

fn problem(spec: &str, formula: &str) -> ReachabilityProblem {
    let model = load_model(spec).unwrap();
    reduce(&model, &parse(formula).unwrap(), &ProductConfig::default()).unwrap()
}

fn assert_contains(p: &ReachabilityProblem, value: f64, width: f64) {
    let (lo, hi) = p.mdp_value();
    assert!(
        lo - width <= value && value <= hi + width,
        "{value} not in [{lo}, {hi}]"
    );
    assert!(hi - lo <= 1e-8, "[{lo}, {hi}] is too wide");
}

#[test]
fn gridworld_always_not_c_succeeds_only_in_t() {
    let p = problem("gridworld:10", "G !C");
    assert!(!p.stats.shortcut);
    let t = 100; // The terminal state `T` of the 10×10 grid.
    assert!(p.stats.success_states >= 1);
    for (s, &ok) in p.success.iter().enumerate() {
        if ok {
            assert_eq!(p.origin[s].map(|o| o.0), Some(t), "{}", p.pomdp.states[s]);
        }
    }
    // Only the initial mass on T (1/101) satisfies G !C.
    assert_contains(&p, 1.0 / 101.0, 0.0);
}

#[test]
fn gridworld_phi1_matches_the_reference_mdp_value() {
    // domains.md: the fully observable value at discount 1 is 0.955498.
    let p = problem("gridworld:10", "!C U A & !C U B");
    assert_contains(&p, 0.955498, 5e-7);
}

#[test]
fn rocksample_always_not_bad_is_one() {
    let p = problem("rocksample:4:2", "G !bad");
    assert_eq!(p.mdp_value(), (1.0, 1.0));
    // Already satisfied: every initial product state is a success state.
    assert!(p.pomdp.initial.iter().all(|&(s, _)| p.success[s as usize]));
}

#[test]
fn rocksample_mdp_value_is_the_chance_of_a_good_rock() {
    // Fully observable: sample a good rock if there is one, then exit.
    for (formula, k) in [("F good & F exit", 3), ("F good & F exit & G !bad", 3)] {
        let p = problem("rocksample:5:3", formula);
        assert_contains(&p, 1.0 - 0.5f64.powi(k), 0.0);
    }
    let p = problem("rocksample:4:2", "F good");
    // `good` is a state–action label: no shortcut.
    assert!(!p.stats.shortcut);
    assert_contains(&p, 0.75, 0.0);
}

#[test]
fn drone_shortcut_agrees_with_the_automaton_product() {
    let model = load_model("drone:5").unwrap();
    let f = parse("!det U b").unwrap();
    let short = reduce(&model, &f, &ProductConfig::default()).unwrap();
    assert!(short.stats.shortcut);
    assert_eq!(short.stats.automaton_states, 0);
    let dra = translate(&f).unwrap();
    let full = build(&model, &dra, &ProductConfig::default()).unwrap();
    assert!(!full.stats.shortcut);
    let (a, b) = (short.mdp_value(), full.mdp_value());
    assert!(b.1 - b.0 <= 1e-8 && a.1 - a.0 <= 1e-8, "{a:?} {b:?}");
    assert!(a.0 <= b.1 && b.0 <= a.1, "{a:?} and {b:?} disagree");
    // The shortcut's states are the model's: no more than |S| + done.
    assert!(short.pomdp.n_states() <= model.n_states() + 1);
}
