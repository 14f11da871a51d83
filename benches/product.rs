//! Benchmark: product construction and MEC time for every row of the
//! paper's Table 1 (Bouton, Tumova, Kochenderfer, AAAI 2020), plus the sound
//! MDP value each row reduces to.
//!
//! Run with `cargo bench --bench product`. Each row is reduced three times;
//! the table shows the fastest run. The paper's "MEC" column for
//! RockSample[7,7] φ3 is 53.5 s; the target here is under 2 s.

use pomcheck::ltl::parse;
use pomcheck::model::load::load_model;
use pomcheck::product::{reduce, ProductConfig, ReachabilityProblem};

const ROWS: [(&str, &str, &str); 14] = [
    ("grid world", "gridworld:10", "!C U A & !C U B"),
    ("grid world", "gridworld:10", "G !C"),
    ("RockSample[4,4]", "rocksample:4:2", "G !bad"),
    ("RockSample[4,4]", "rocksample:4:2", "F good & F exit"),
    (
        "RockSample[4,4]",
        "rocksample:4:2",
        "F good & F exit & G !bad",
    ),
    ("RockSample[5,5]", "rocksample:5:3", "G !bad"),
    ("RockSample[5,5]", "rocksample:5:3", "F good & F exit"),
    (
        "RockSample[5,5]",
        "rocksample:5:3",
        "F good & F exit & G !bad",
    ),
    ("RockSample[7,7]", "rocksample:7:8", "G !bad"),
    ("RockSample[7,7]", "rocksample:7:8", "F good & F exit"),
    (
        "RockSample[7,7]",
        "rocksample:7:8",
        "F good & F exit & G !bad",
    ),
    ("drone[5,5]", "drone:5", "!det U b"),
    ("drone[5,5](U)", "drone:5:unrestricted", "!det U b"),
    ("drone[7,7](U)", "drone:7:unrestricted", "!det U b"),
];

fn best_of(n: usize, run: impl Fn() -> ReachabilityProblem) -> ReachabilityProblem {
    let mut best: Option<(f64, ReachabilityProblem)> = None;
    for _ in 0..n {
        let p = run();
        let s = &p.stats;
        let t = s.automaton_seconds + s.product_seconds + s.mec_seconds;
        if best.as_ref().is_none_or(|(b, _)| t < *b) {
            best = Some((t, p));
        }
    }
    best.expect("at least one run").1
}

fn main() {
    println!("command: cargo bench --bench product");
    println!(
        "{:<16} {:<26} {:>6} {:>3} {:>8} {:>5} {:>7} {:>9} {:>9} {:>9} {:>9}  mdp value [lower, upper]",
        "domain", "formula", "|S|", "|Q|", "S×Q", "MECs", "success", "aut s", "prod s", "MEC s", "MDP s"
    );
    for (name, spec, formula) in ROWS {
        let model = load_model(spec).expect("built-in model");
        let f = parse(formula).expect("formula");
        let p = best_of(3, || {
            reduce(&model, &f, &ProductConfig::default()).expect("reduction")
        });
        let s = &p.stats;
        let (lo, hi) = p.mdp_value();
        let q = if s.shortcut {
            "-".to_string()
        } else {
            s.automaton_states.to_string()
        };
        println!(
            "{:<16} {:<26} {:>6} {:>3} {:>8} {:>5} {:>7} {:>9.4} {:>9.4} {:>9.4} {:>9.4}  [{lo:.9}, {hi:.9}]{}",
            name,
            formula,
            model.n_states(),
            q,
            s.product_states,
            s.mecs,
            s.success_states,
            s.automaton_seconds,
            s.product_seconds,
            s.mec_seconds,
            s.mdp_seconds,
            if s.shortcut { "  (pure reachability)" } else { "" }
        );
    }
}
