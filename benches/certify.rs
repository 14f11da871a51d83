//! Benchmark: the cost of certifying a lower bound on φ itself (issue 12).
//!
//! For rows of the paper's Table 1: solve as `pomcheck check` does, then
//! evaluate the solver's plan exactly as a finite-state controller on the
//! model ⊗ automaton chain ([`pomcheck::chain`]), and run the almost-sure
//! winning support fixpoint ([`pomcheck::support`]). Prints the chain's size,
//! the plan's exact value next to the proxy's lower bound (equal up to
//! rounding where the proxy is exact: these domains' success states are
//! closed accepting sets), and the times.
//!
//! Run with `cargo bench --bench certify` (add a row filter as the first
//! argument, e.g. `cargo bench --bench certify -- "rock [7,7]"`).

use std::time::Instant;

use pomcheck::automaton::translate::translate;
use pomcheck::chain::{self, ChainConfig};
use pomcheck::model::load::load_model;
use pomcheck::pipeline::{self, certify::plan_controller, CheckConfig};
use pomcheck::support::{self, SupportConfig};

const ROWS: [(&str, &str, &str, f64); 8] = [
    ("grid [10,10] φ1", "gridworld:10", "!C U A & !C U B", 1e-2),
    ("drone [5,5] (U)", "drone:5:unrestricted", "!det U b", 1e-2),
    ("drone [7,7] (U)", "drone:7:unrestricted", "!det U b", 1e-2),
    (
        "rock [4,4] φ3",
        "rocksample:4:2",
        "F good & F exit & G !bad",
        1e-3,
    ),
    (
        "rock [5,5] φ3",
        "rocksample:5:3",
        "F good & F exit & G !bad",
        1e-3,
    ),
    ("rock [7,7] φ1", "rocksample:7:8", "G !bad", 1e-3),
    ("rock [7,7] φ2", "rocksample:7:8", "F good & F exit", 1e-3),
    (
        "rock [7,7] φ3",
        "rocksample:7:8",
        "F good & F exit & G !bad",
        1e-3,
    ),
];

fn main() {
    let filter = std::env::args().skip(1).find(|a| !a.starts_with('-'));
    println!(
        "command: cargo bench --bench certify{}",
        filter
            .as_ref()
            .map_or(String::new(), |f| format!(" -- \"{f}\""))
    );
    println!(
        "{:<16} {:>9} {:>9} {:>7} {:>9} {:>10} {:>8} | {:>8} {:>8} {:>8}",
        "row",
        "proxy LB",
        "plan val",
        "nodes",
        "chain",
        "edges",
        "eval s",
        "supports",
        "winning",
        "supp s"
    );
    for (name, spec, phi, precision) in ROWS {
        if filter.as_ref().is_some_and(|f| !name.contains(f.as_str())) {
            continue;
        }
        let model = load_model(spec).expect("built-in model");
        let config = CheckConfig {
            precision,
            timeout: Some(60.0),
            ..CheckConfig::default()
        };
        let checked = pipeline::check_full(&model, phi, &config).expect("checks");
        let dra = translate(&pomcheck::ltl::parse(phi).unwrap()).unwrap();
        let plan = plan_controller(&checked.prepared.problem, &checked.policy, &model, 10_000)
            .expect("a plan");
        let start = Instant::now();
        let (e, _) =
            chain::evaluate(&model, &dra, &plan, &ChainConfig::default()).expect("evaluates");
        let eval_s = start.elapsed().as_secs_f64();
        let start = Instant::now();
        let sup = support::winning(&model, &dra, &SupportConfig::default()).expect("supports");
        let supp_s = start.elapsed().as_secs_f64();
        let winning: usize = (0..dra.pairs.len()).map(|i| sup.winning_count(i)).sum();
        println!(
            "{:<16} {:>9.6} {:>9.6} {:>7} {:>9} {:>10} {:>8.3} | {:>8}{} {:>8} {:>8.3}",
            name,
            checked.report.proxy_lower,
            e.lower,
            plan.nodes.len(),
            e.states,
            e.transitions,
            eval_s,
            sup.len(),
            if sup.truncated { "+" } else { " " },
            winning,
            supp_s
        );
    }
    println!("plan val: the exact (certified lower) value of the solver's plan as a controller on the model; `+`: the support exploration hit its cap");
}
