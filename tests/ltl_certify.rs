//! The certified lower bound on `Pr^max(φ)` itself (issue 12): the four
//! hand-computed cases of `ltl-semantics.md` §5, exact evaluation of given
//! controllers, and random models × formulas where every evaluated
//! controller must stay below the certified upper bound.

use std::path::PathBuf;

use pomcheck::automaton::translate::translate;
use pomcheck::chain::{self, ChainConfig};
use pomcheck::controller::{self, fsc, Controller, Node};
use pomcheck::ltl;
use pomcheck::model::load::load_model;
use pomcheck::model::{Labels, Pomdp, SparseMatrix};
use pomcheck::pipeline::{self, CheckConfig, EvaluateConfig};
use pomcheck::policy::{ControllerRunner, SimulationConfig};
use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};

fn data(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("tests/data/ltl")
        .join(name)
}

fn model(name: &str) -> Pomdp {
    load_model(data(name).to_str().unwrap()).unwrap()
}

fn check(m: &Pomdp, phi: &str) -> pipeline::Checked {
    let config = CheckConfig {
        precision: 1e-6,
        timeout: None,
        max_backups: Some(100_000),
        ..CheckConfig::default()
    };
    pipeline::check_full(m, phi, &config).unwrap()
}

fn evaluate_file(m: &Pomdp, phi: &str, file: &str) -> (f64, f64) {
    let text = std::fs::read_to_string(data(file)).unwrap();
    let ev = pipeline::evaluate(m, phi, &text, &EvaluateConfig::default()).unwrap();
    (ev.report.lower, ev.report.upper)
}

/// `lo ≤ value ≤ hi` and the interval is tight around it.
fn assert_certifies(lo: f64, hi: f64, value: f64, what: &str) {
    assert!(
        lo <= value && value <= hi,
        "{what}: [{lo}, {hi}] misses {value}"
    );
    assert!(hi - lo < 1e-9, "{what}: [{lo}, {hi}] is not tight");
}

#[test]
fn guess_g_p_is_one_half_and_the_proxy_is_not_printed() {
    let m = model("guess.json");
    let c = check(&m, "G p");
    let r = &c.report;
    assert!(r.proxy_lower > 0.999, "the proxy is 1: {}", r.proxy_lower);
    assert!(!r.proxy_exact);
    assert!(
        r.lower <= 0.5,
        "the printed lower bound {} exceeds the truth 1/2",
        r.lower
    );
    assert!(
        r.lower > 0.5 - 1e-9,
        "a controller achieving 1/2 exists: {}",
        r.lower
    );
    assert!(r.upper >= 0.5);
    assert_ne!(r.lower_source, "proxy plan");
    assert!(r.chain_states > 0);
    let (lo, hi) = evaluate_file(&m, "G p", "guess-always-a.fsc.json");
    assert_certifies(lo, hi, 0.5, "always a");
}

#[test]
fn alternate_g_f_p_is_one_but_always_a_gets_one_half() {
    let m = model("alternate.json");
    let c = check(&m, "G F p");
    assert!(
        c.report.lower > 1.0 - 1e-9,
        "uniform or supports win surely: {}",
        c.report.lower
    );
    assert!(c.report.upper >= 1.0 - 1e-12);
    let (lo, hi) = evaluate_file(&m, "G F p", "alternate-always-a.fsc.json");
    assert_certifies(lo, hi, 0.5, "always a");
    let text = std::fs::read_to_string(data("alternate-always-a.fsc.json")).unwrap();
    let ev = pipeline::evaluate(&m, "G F p", &text, &EvaluateConfig::default()).unwrap();
    assert_eq!(
        ev.report.exact.map(|f| f.to_string()),
        Some("1/2".to_string())
    );
    let (lo, hi) = evaluate_file(&m, "G F p", "alternate-two-node.fsc.json");
    assert_certifies(lo, hi, 1.0, "two-node alternation");
}

#[test]
fn co_safe_f_g_is_one_half_and_the_proxy_is_exact() {
    let m = model("cosafe.json");
    let c = check(&m, "F g");
    assert!(c.report.proxy_exact);
    assert!(
        c.report.lower <= 0.5 && c.report.upper >= 0.5,
        "{:?}",
        c.report
    );
    assert!(c.report.gap < 1e-6);
    // Through the automaton (not the shortcut) the proxy is still exact.
    let c = check(&m, "F (g & X g)");
    assert!(
        c.report.proxy_exact,
        "an absorbing accepting sink is closed"
    );
    assert!(c.report.lower <= 0.5 && c.report.lower > 0.5 - 1e-6);
}

#[test]
fn per_pair_f_g_p_is_one() {
    let m = model("perpair.json");
    let c = check(&m, "F G p");
    assert!(
        c.report.upper >= 1.0 - 1e-12,
        "per-pair success states: {}",
        c.report.upper
    );
    assert!(
        c.report.lower > 1.0 - 1e-9,
        "always a wins: {}",
        c.report.lower
    );
}

#[test]
fn planning_towards_a_winning_support_finds_the_sensing_action() {
    // "guess" with a `look` action that reveals x or y at a 10% risk (and
    // loses when repeated): the proxy (1) guesses blindly, the truth (0.9)
    // looks once, then keeps the revealed side.
    // The controller search finds it too ("look, then play the side seen"
    // is memoryless observation-based): without it, the support planner must.
    let m = model("sense.json");
    let mut config = CheckConfig {
        precision: 1e-6,
        timeout: None,
        max_backups: Some(100_000),
        ..CheckConfig::default()
    };
    config.certify.search = None;
    let c = pipeline::check_full(&m, "G p", &config).unwrap();
    assert!(c.report.proxy_lower > 0.999);
    assert!(c.report.lower <= 0.9, "{:?}", c.report);
    assert!(c.report.lower > 0.9 - 1e-9, "{:?}", c.report);
    assert_eq!(c.report.lower_source, "support plan");
    let c = check(&m, "G p");
    assert!(c.report.lower > 0.9 - 1e-9, "{:?}", c.report);
    assert!(
        c.report.upper < 0.9 + 1e-9,
        "the safety fixpoint: {:?}",
        c.report
    );
}

#[test]
fn the_plan_and_the_supports_meet_the_same_automaton_states() {
    // Drone [5,5], "patrol b for ever, detected only finitely often": the
    // drone reaches B undetected and hovers there (the agent cannot enter
    // B), so the value is that of `!det U b`. The proxy plan reaches success
    // on entering B; the supports must read that letter on entry too, or the
    // support just entered is still in the automaton's `Fin` state, no
    // winning support is ever met, and the plan alone wanders into the agent
    // (0.0015 when the supports read on leaving).
    let m = load_model("drone:5").unwrap();
    let config = CheckConfig {
        precision: 1e-2,
        timeout: None,
        max_backups: Some(3_000),
        ..CheckConfig::default()
    };
    let c = pipeline::check_full(&m, "GF b & FG !det", &config).unwrap();
    let r = &c.report;
    assert!(!r.proxy_exact);
    assert_eq!(r.lower_source, "plan+supports", "{r:?}");
    assert!(r.lower > 0.98 && r.lower <= r.upper, "{r:?}");
    // Whatever the plan, no controller beats the stronger formula's bound.
    let strong = pipeline::check_full(&m, "GF b & G !det", &config).unwrap();
    assert!(strong.report.lower <= r.upper);
}

#[test]
fn a_controller_file_agrees_with_its_monte_carlo_run() {
    let m = model("alternate.json");
    let text = std::fs::read_to_string(data("alternate-always-a.fsc.json")).unwrap();
    let ev = pipeline::evaluate(&m, "G F p", &text, &EvaluateConfig::default()).unwrap();
    let runner = ControllerRunner::new(&m, &ev.dra, &ev.controller, &ev.chain).unwrap();
    let n = 4000;
    let mc = runner.monte_carlo(
        n,
        0,
        &SimulationConfig {
            max_steps: 1000,
            seed: 7,
            record: false,
        },
    );
    let p = ev.report.lower;
    let se = (p * (1.0 - p) / n as f64).sqrt();
    assert!(
        (mc.estimate - p).abs() <= 4.0 * se,
        "MC {} vs exact {p}",
        mc.estimate
    );
    assert_eq!(mc.truncated, 0, "every run enters a bottom SCC");
}

#[test]
fn bad_controllers_and_policies_are_named_errors() {
    let m = model("guess.json");
    let err = |text: &str| {
        pipeline::evaluate(&m, "G p", text, &EvaluateConfig::default())
            .unwrap_err()
            .to_string()
    };
    let good = r#"{"format": "pomcheck-fsc/1", "initial": 0,
      "nodes": [{"act": {"a": 1}, "next": {"a": {"o": 0, "ob": 0}}}]}"#;
    assert!(pipeline::evaluate(&m, "G p", good, &EvaluateConfig::default()).is_ok());
    let e = err(&good.replace(", \"ob\": 0", ""));
    assert!(e.contains("nodes[0].next.a") && e.contains("`ob`"), "{e}");
    let e = err(&good.replace("\"o\": 0", "\"o\": 3"));
    assert!(e.contains("out of range"), "{e}");
    let e = err(&good.replace("\"a\": 1", "\"a\": 0.7"));
    assert!(e.contains("nodes[0].act") && e.contains("0.7"), "{e}");
    let e = err(&good.replace("\"initial\": 0", "\"initial\": 2"));
    assert!(e.contains("initial"), "{e}");
    // α-vectors for another model: the length is named.
    let e = err(r#"{"vectors": [{"action": 0, "values": [0, 1, 2]}]}"#);
    assert!(e.contains("3 values") && e.contains("states"), "{e}");
    let e = err(r#"{"vectors": [{"action": 9, "values": [0, 0, 0, 0]}]}"#);
    assert!(e.contains("action 9"), "{e}");
    let e = err("<Policy><AlphaVector vectorLength=\"2\"><Vector action=\"0\" obsValue=\"0\">0 1 2</Vector></AlphaVector></Policy>");
    assert!(e.contains("3 values") || e.contains("vectorLength"), "{e}");
    let e = err("{not json");
    assert!(e.contains("line 1"), "{e}");
}

#[test]
fn a_chain_over_the_limit_is_an_error_and_the_lower_bound_falls_back() {
    let m = model("guess.json");
    let mut config = CheckConfig::default();
    config.certify.chain.max_states = 2;
    let c = pipeline::check_full(&m, "G p", &config).unwrap();
    // Every chain of "guess" has more than 2 states: nothing is certified.
    assert_eq!(c.report.lower, 0.0, "never the proxy's 1: {:?}", c.report);
    assert!(c.certificate.candidates.iter().all(|k| k.error.is_some()));
    let e = chain::evaluate(
        &m,
        &translate(&ltl::parse("G p").unwrap()).unwrap(),
        &controller::memoryless(vec![(0, 1.0)], 2, 2),
        &ChainConfig {
            max_states: 2,
            ..ChainConfig::default()
        },
    )
    .unwrap_err();
    assert!(e.to_string().contains("limit of 2 states"), "{e}");
}

#[test]
fn the_controller_behind_the_lower_bound_round_trips_and_evaluates_to_it() {
    let m = model("alternate.json");
    let c = check(&m, "G F p");
    let ctrl = c.certificate.controller.clone().expect("a controller");
    let text = fsc::write(&ctrl, &m);
    let ev = pipeline::evaluate(&m, "G F p", &text, &EvaluateConfig::default()).unwrap();
    assert!((ev.report.lower - c.report.lower).abs() < 1e-9);
}

/// A random POMDP with `n` states, 2 actions, `k` observations and labels
/// `p`, `q`; fully observable when `k == n`.
fn random_pomdp(rng: &mut StdRng, n: usize, k: usize) -> Pomdp {
    let row = |rng: &mut StdRng, cols: usize, max: usize| -> Vec<(u32, f64)> {
        let m = rng.random_range(1..=max.min(cols));
        let mut c: Vec<u32> = (0..m).map(|_| rng.random_range(0..cols as u32)).collect();
        c.sort_unstable();
        c.dedup();
        let w: Vec<f64> = c.iter().map(|_| rng.random_range(1..4) as f64).collect();
        let t: f64 = w.iter().sum();
        c.into_iter().zip(w).map(|(j, x)| (j, x / t)).collect()
    };
    let mut transitions = Vec::new();
    let mut observation_probs = Vec::new();
    for _ in 0..2 {
        transitions.push(SparseMatrix::from_rows(n, (0..n).map(|_| row(rng, n, 3))));
        observation_probs.push(if k == n {
            SparseMatrix::from_rows(k, (0..n).map(|s| [(s as u32, 1.0)]))
        } else {
            SparseMatrix::from_rows(k, (0..n).map(|_| row(rng, k, 2)))
        });
    }
    let mut labels = Labels::default();
    for name in ["p", "q"] {
        let v: Vec<u32> = (0..n as u32).filter(|_| rng.random_bool(0.5)).collect();
        labels.state.insert(name.into(), v);
    }
    Pomdp {
        states: (0..n).map(|i| format!("s{i}")).collect(),
        actions: vec!["a".into(), "b".into()],
        observations: (0..k).map(|i| format!("o{i}")).collect(),
        discount: 1.0,
        transitions,
        observation_probs,
        rewards: vec![vec![0.0; n]; 2],
        initial: vec![(0, 1.0)],
        labels,
        terminal: Vec::new(),
    }
}

/// A random two-node controller.
fn random_controller(rng: &mut StdRng, n_o: usize) -> Controller {
    let nodes = (0..2)
        .map(|_| {
            let p = [0.0, 0.5, 1.0][rng.random_range(0..3)];
            let act: Vec<(u32, f64)> = [(0u32, p), (1, 1.0 - p)]
                .into_iter()
                .filter(|&(_, x)| x > 0.0)
                .collect();
            Node {
                act,
                next: (0..2 * n_o).map(|_| rng.random_range(0..2)).collect(),
            }
        })
        .collect();
    Controller {
        initial: 0,
        nodes,
        n_actions: 2,
        n_observations: n_o,
    }
}

#[test]
fn random_models_and_formulas_keep_every_controller_below_the_upper_bound() {
    let mut rng = StdRng::seed_from_u64(12);
    let aps = vec!["p".to_string(), "q".to_string()];
    let config = CheckConfig {
        precision: 1e-3,
        timeout: None,
        max_backups: Some(5_000),
        ..CheckConfig::default()
    };
    let mut checked = 0;
    for round in 0..60 {
        let n = rng.random_range(2..6);
        let k = rng.random_range(1..=n);
        let m = random_pomdp(&mut rng, n, k);
        let size = rng.random_range(2..7);
        let phi = ltl::random::of_size(&mut rng, &aps, size);
        let text = phi.to_string();
        let Ok(c) = pipeline::check_full(&m, &text, &config) else {
            continue;
        };
        let r = &c.report;
        assert!(r.lower <= r.upper + 1e-12, "round {round} {text}: {r:?}");
        let dra = translate(&phi).unwrap();
        let mut controllers = vec![
            controller::memoryless(vec![(0, 1.0)], 2, k),
            controller::memoryless(vec![(1, 1.0)], 2, k),
            controller::memoryless(vec![(0, 0.5), (1, 0.5)], 2, k),
        ];
        for _ in 0..3 {
            controllers.push(random_controller(&mut rng, k));
        }
        for ctrl in &controllers {
            let (e, _) = chain::evaluate(&m, &dra, ctrl, &ChainConfig::default()).unwrap();
            assert!(
                e.lower <= r.upper + 1e-12,
                "round {round} {text}: a controller achieves {} above the upper bound {}",
                e.lower,
                r.upper
            );
        }
        checked += 1;
    }
    assert!(checked >= 40, "only {checked} rounds ran");
}

#[test]
fn on_fully_observable_models_lower_and_upper_meet_the_mdp_value() {
    let mut rng = StdRng::seed_from_u64(5);
    let aps = vec!["p".to_string(), "q".to_string()];
    let config = CheckConfig {
        precision: 1e-4,
        timeout: None,
        max_backups: Some(100_000),
        ..CheckConfig::default()
    };
    for round in 0..30 {
        let n = rng.random_range(2..6);
        let m = random_pomdp(&mut rng, n, n);
        let size = rng.random_range(2..7);
        let phi = ltl::random::of_size(&mut rng, &aps, size);
        let text = phi.to_string();
        let c = pipeline::check_full(&m, &text, &config).unwrap();
        let r = &c.report;
        let (mdp_lo, mdp_hi) = c.prepared.problem.mdp_value();
        assert!(r.upper <= mdp_hi + 1e-9, "round {round} {text}: {r:?}");
        assert!(
            r.lower >= mdp_lo - 2e-4,
            "round {round} {text}: certified {} vs the MDP value {mdp_lo} (source {}, proxy {})",
            r.lower,
            r.lower_source,
            r.proxy_lower
        );
    }
}

#[test]
fn the_certified_controller_simulated_meets_the_lower_bound() {
    for (file, phi) in [
        ("guess.json", "G p"),
        ("sense.json", "G p"),
        ("alternate.json", "G F p"),
    ] {
        let m = model(file);
        let c = check(&m, phi);
        let ctrl = c.certificate.controller.as_ref().expect("a controller");
        let dra = c.prepared.dra.as_ref().expect("an automaton");
        let ch = chain::build(&m, dra, ctrl, &ChainConfig::default()).unwrap();
        let runner = ControllerRunner::new(&m, dra, ctrl, &ch).unwrap();
        let mc = runner.monte_carlo(
            3000,
            0,
            &SimulationConfig {
                max_steps: 10_000,
                seed: 3,
                record: false,
            },
        );
        assert!(
            mc.ci_low <= c.report.lower + 1e-9 && c.report.lower <= mc.ci_high + 1e-9,
            "{file}: lower {} outside the Monte Carlo interval [{}, {}]",
            c.report.lower,
            mc.ci_low,
            mc.ci_high
        );
    }
}

#[test]
fn a_memory_budget_ends_the_check_with_a_certified_controller() {
    // Drone [5,5] with 4 MiB for the solver (it holds ~16 MiB at 19,000
    // backups): the solver stops on the budget after some work, and the
    // check still names a controller whose exact value is the lower bound.
    let m = load_model("drone:5").unwrap();
    let config = CheckConfig {
        precision: 1e-4,
        timeout: None,
        max_backups: Some(100_000),
        memory: Some(4 << 20),
        ..CheckConfig::default()
    };
    let c = pipeline::check_full(&m, "GF b & FG !det", &config).unwrap();
    let r = &c.report;
    assert_eq!(r.stop, "memory", "{r:?}");
    assert!(r.backups > 0 && r.backups < 100_000, "{r:?}");
    assert_eq!(r.lower_source, "plan+supports", "{r:?}");
    assert!(r.lower > 0.5 && r.lower <= r.upper, "{r:?}");
}
