//! PRISM's disabled actions, seen by the agent: the proxy is exact among the
//! enabled actions, and the named controller (the plan with disabled
//! actions replaced) is worth at least the solver's lower bound on the
//! formula with `G !"__disabled"` itself, checked on its Markov chain.

mod common;

use pomcheck::chain::{self, ChainConfig};
use pomcheck::model::load::load_model;
use pomcheck::pipeline::{self, CheckConfig};
use pomcheck::props;

/// Checks `formula` on the PRISM model at `path`; returns the certified
/// lower bound and the exact value of the plan's own controller (without
/// replacement) on the formula.
fn check(path: &std::path::Path, formula: &str) -> (f64, (f64, f64)) {
    let name = path.display();
    let model = load_model(path.to_str().unwrap()).unwrap();
    let ltl = props::avoid_disabled(formula, &model);
    assert!(ltl.contains("__disabled"), "{ltl}");
    let config = CheckConfig {
        precision: 1e-3,
        max_backups: Some(3000),
        ..CheckConfig::default()
    };
    let checked = pipeline::check_full(&model, &ltl, &config).unwrap();
    let r = &checked.report;
    assert!(r.proxy_exact, "{name}: exact among the enabled actions");
    assert_eq!(r.lower_source, "proxy plan, disabled actions replaced");
    assert_eq!(r.lower, r.proxy_lower.max(0.0));
    assert!(r.lower > 0.4 && r.lower <= r.upper, "{name}: {r:?}");
    let disabled = checked.prepared.problem.avoid_disabled.as_ref().unwrap();
    let c = checked
        .certificate
        .controller
        .as_ref()
        .expect("a controller");
    // No reachable node plays an action disabled in the set it sees: the
    // initial node the initial set, every other node its observation's.
    // (Node `k` is reached by observation `z` only if its set is `z`'s.)
    for node in &c.nodes {
        for &(a, _) in &node.act {
            for z in 0..c.n_observations {
                let next = &c.nodes[node.next[a as usize * c.n_observations + z] as usize];
                if disabled.of_observation[z].iter().any(|&d| d) {
                    for &(b, _) in &next.act {
                        assert!(!disabled.of_observation[z][b as usize], "{name}");
                    }
                }
            }
        }
    }
    // The controller's exact value on the formula itself reaches the bound.
    let dra = checked.prepared.dra.as_ref().expect("an automaton product");
    let (e, _) = chain::evaluate(&model, dra, c, &ChainConfig::default()).unwrap();
    assert!(
        e.upper >= r.lower && e.lower >= r.lower - 1e-6,
        "{name}: controller [{}, {}], bound {}",
        e.lower,
        e.upper,
        r.lower
    );
    let problem = &checked.prepared.problem;
    let plan = pipeline::certify::plan_controller(problem, &checked.policy, &model, 1 << 16)
        .expect("a plan");
    let (plain, _) = chain::evaluate(&model, dra, &plan, &ChainConfig::default()).unwrap();
    (r.lower, (plain.lower, plain.upper))
}

fn peer(name: &str) -> std::path::PathBuf {
    common::shared(&format!("benchmarks/peer/{name}.prism"))
}

#[test]
fn the_plan_alone_may_play_a_disabled_action_after_the_goal() {
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/tests/data/prism/after_goal.prism"
    );
    let (lower, plain) = check(std::path::Path::new(path), "F \"goal\"");
    assert!((lower - 0.5).abs() < 1e-9, "{lower}");
    // Every action ties once the goal's reward is collected; this plan
    // plays `go`, disabled there, and so never satisfies G !"__disabled".
    assert!(plain.1 < lower, "plain plan {plain:?}");
}

#[test]
fn the_replaced_plan_reaches_the_proxy_bound_on_refuel() {
    check(&peer("refuel-06"), "\"notbad\" U \"goal\"");
}

#[test]
fn the_replaced_plan_reaches_the_proxy_bound_on_the_grid() {
    check(&peer("grid-10"), "!\"bad\" U \"goal\"");
}
