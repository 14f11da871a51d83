//! The worker protocol answered natively by [`pomcheck::service::Session`]: the requests and
//! answers the wasm tests check in the browser, without one.
#![cfg(not(target_arch = "wasm32"))]

mod protocol_common;

use pomcheck::model::load::load_model;
use pomcheck::pipeline::{self, CheckConfig};
use pomcheck::service::{Request, Session};
use serde_json::{json, Value};

/// Runs a check in a session as the worker does (slices of `slice_ms`), then certifies.
fn page_check(spec: &str, formula: &str, max_backups: u64, slice_ms: f64) -> (Value, Value) {
    let mut s = Session::new();
    let mut ask = |v: Value| -> Value {
        let r: Request = serde_json::from_value(v).unwrap();
        serde_json::to_value(s.answer(r).unwrap()).unwrap()
    };
    ask(json!({"kind": "load_model", "source": {"kind": "builtin", "spec": spec}}));
    ask(
        json!({"kind": "check", "formula": formula, "precision": 1e-9,
               "max_backups": max_backups, "timeout_ms": 3_600_000u64}),
    );
    let mut last = Value::Null;
    for _ in 0..1_000_000 {
        last = ask(json!({"kind": "step", "budget_ms": slice_ms}));
        if last["done"] == true {
            break;
        }
    }
    let cert = ask(json!({"kind": "certify"}));
    let fsc = ask(json!({"kind": "export", "what": "controller_fsc"}));
    let mut cert = cert;
    cert["fsc"] = fsc["text"].clone();
    (last, cert)
}

/// The page and the command line give the same result for the same model, formula and work
/// budget — bounds, backups, stop reason and the controller behind the lower bound — because
/// both step the same `pipeline::Check`; on a guarantee formula (the proxy is exact) and on one
/// whose lower bound comes from a controller evaluated on φ.
#[test]
fn the_page_and_the_command_line_give_the_same_result() {
    for (spec, formula, backups) in [
        ("gridworld:3", "!C U A & !C U B", 400),
        ("drone:5", "GF b & FG !det", 300),
    ] {
        let config = CheckConfig {
            precision: 1e-9,
            max_backups: Some(backups),
            timeout: Some(3600.0),
            ..CheckConfig::default()
        };
        let model = load_model(spec).unwrap();
        let cli = pipeline::check_full(&model, formula, &config).unwrap();
        for slice_ms in [1.0, 40.0] {
            let (step, cert) = page_check(spec, formula, backups, slice_ms);
            let r = &cli.report;
            assert_eq!(step["backups"], json!(r.backups), "{spec} {formula}");
            assert_eq!(step["reason"], json!(r.stop), "{spec} {formula}");
            assert_eq!(cert["upper"], json!(r.upper), "{spec} {formula}");
            assert_eq!(cert["lower"], json!(r.lower), "{spec} {formula}");
            assert_eq!(cert["source"], json!(r.lower_source), "{spec} {formula}");
            let controller = cli.certificate.controller.as_ref().unwrap();
            let text = pomcheck::controller::fsc::write(controller, &cli.prepared.model);
            assert_eq!(cert["fsc"], json!(text), "{spec} {formula}");
        }
    }
}

/// A played episode in which the controller makes every move is the episode `pomcheck simulate`
/// runs with the same seed ([`pomcheck::policy::ControllerRunner`], one generator seeded with
/// the seed): the same states, actions and observations, the same verdict.
#[test]
fn a_play_by_the_controller_is_the_episode_simulate_runs() {
    use pomcheck::chain::{self, ChainConfig};
    use pomcheck::policy::{ControllerRunner, SimulationConfig};
    use rand::SeedableRng;
    let (spec, formula, backups) = ("drone:5", "GF b & FG !det", 300);
    let config = CheckConfig {
        precision: 1e-9,
        max_backups: Some(backups),
        timeout: Some(3600.0),
        ..CheckConfig::default()
    };
    let model = load_model(spec).unwrap();
    let cli = pipeline::check_full(&model, formula, &config).unwrap();
    assert!(!cli.report.proxy_exact, "the controller decides here");
    let controller = cli.certificate.controller.as_ref().unwrap();
    let dra = cli.prepared.dra.as_ref().unwrap();
    let ch = chain::build(&model, dra, controller, &ChainConfig::default()).unwrap();
    let runner = ControllerRunner::new(&model, dra, controller, &ch).unwrap();

    let mut s = Session::new();
    let mut ask = |v: Value| -> Value {
        let r: Request = serde_json::from_value(v).unwrap();
        serde_json::to_value(s.answer(r).unwrap()).unwrap()
    };
    ask(json!({"kind": "load_model", "source": {"kind": "builtin", "spec": spec}}));
    ask(
        json!({"kind": "check", "formula": formula, "precision": 1e-9,
               "max_backups": backups, "timeout_ms": 3_600_000u64}),
    );
    for _ in 0..1_000_000 {
        if ask(json!({"kind": "step", "budget_ms": 40.0}))["done"] == true {
            break;
        }
    }
    let max_steps = 400;
    let mut outcomes = [0, 0];
    for seed in 0..6u64 {
        let mut rng = rand::rngs::StdRng::seed_from_u64(seed);
        let sim = SimulationConfig {
            max_steps,
            seed,
            record: true,
        };
        let ep = runner.episode(&mut rng, &sim);
        let play = ask(
            json!({"kind": "play", "seed": seed, "controller_moves": max_steps,
                              "max_steps": max_steps}),
        );
        let steps = play["steps"].as_array().unwrap();
        let states: Vec<u64> = steps
            .iter()
            .map(|st| st["model_state"].as_u64().unwrap())
            .collect();
        let expected: Vec<u64> = ep.states.iter().map(|&x| u64::from(x)).collect();
        // The play may stop earlier: at a sink, before the controller's chain reaches its
        // bottom SCC; the run is the same up to there and the verdict the same.
        assert!(
            !states.is_empty() && expected.starts_with(&states),
            "seed {seed}: {states:?} vs {expected:?}"
        );
        let actions: Vec<u64> = steps
            .iter()
            .filter_map(|st| st["action"].as_u64())
            .collect();
        let expected_actions: Vec<u64> = ep.actions.iter().map(|&x| u64::from(x)).collect();
        assert!(expected_actions.starts_with(&actions), "seed {seed}");
        let ending = &play["ending"];
        assert_eq!(
            ending["satisfied"],
            json!(ep.satisfied),
            "seed {seed}: {ending}"
        );
        if ending["kind"] != "sink" && ending["kind"] != "cut" {
            assert_eq!(states, expected, "seed {seed}");
        }
        outcomes[usize::from(ep.satisfied)] += 1;
        // Every step's node is the controller's own.
        for (st, &n) in steps.iter().zip(&ep.nodes) {
            assert_eq!(st["node"], json!(n), "seed {seed}");
        }
    }
    assert!(outcomes[1] > 0, "{outcomes:?}");
}
