//! The worker protocol's tests, shared by `wasm_browser.rs` (the wasm core on a page's main
//! thread), `wasm_worker.rs` (in a dedicated worker, where the page runs it) and
//! `service_protocol.rs` (the same session natively): the same requests and answers in every
//! place the core serves the page.

use serde_json::{json, Value};
use wasm_bindgen_test::wasm_bindgen_test;

#[cfg(target_arch = "wasm32")]
use pomcheck::wasm::Session;

#[cfg(not(target_arch = "wasm32"))]
use pomcheck::service::Session;

/// Sends `request` (a JSON value) to the session: `Ok(answer)` or `Err(error reply)`.
#[cfg(target_arch = "wasm32")]
fn ask(session: &mut Session, request: Value) -> Result<Value, Value> {
    use wasm_bindgen::JsValue;
    let serializer = serde_wasm_bindgen::Serializer::json_compatible();
    let js = serde::Serialize::serialize(&request, &serializer).unwrap();
    let back = |v: JsValue| -> Value { serde_wasm_bindgen::from_value(v).unwrap_or(Value::Null) };
    session.handle(js).map(back).map_err(back)
}

/// Sends `request` (a JSON value) to the session: `Ok(answer)` or `Err(error reply)`, through
/// serde_json as the wasm adapter goes through serde-wasm-bindgen.
#[cfg(not(target_arch = "wasm32"))]
fn ask(session: &mut Session, request: Value) -> Result<Value, Value> {
    let request = serde_json::from_value(request)
        .map_err(|e| json!({"stage": "protocol", "message": format!("malformed request: {e}")}))?;
    let value = |v: Result<Value, serde_json::Error>| v.unwrap_or(Value::Null);
    session
        .answer(request)
        .map(|r| value(serde_json::to_value(r)))
        .map_err(|e| value(serde_json::to_value(e)))
}

#[wasm_bindgen_test(unsupported = test)]
fn version_matches_the_crate() {
    assert_eq!(pomcheck::VERSION, env!("CARGO_PKG_VERSION"));
    let mut s = Session::new();
    assert_eq!(
        ask(&mut s, json!({"kind": "version", "id": 7})).unwrap(),
        json!(env!("CARGO_PKG_VERSION"))
    );
}

#[wasm_bindgen_test(unsupported = test)]
fn a_malformed_request_is_a_protocol_error() {
    let mut s = Session::new();
    for bad in [
        json!({"kind": "no_such_request"}),
        json!({"no_kind": 1}),
        json!(42),
        json!({"kind": "step"}),
        json!({"kind": "parse_formula", "text": 3}),
    ] {
        let err = ask(&mut s, bad.clone()).expect_err(&format!("{bad} was accepted"));
        assert_eq!(err["stage"], "protocol", "{bad}: {err}");
        assert!(
            err["message"]
                .as_str()
                .unwrap()
                .starts_with("malformed request"),
            "{err}"
        );
    }
}

#[wasm_bindgen_test(unsupported = test)]
fn the_catalog_lists_the_paper_domains_with_formulas() {
    let mut s = Session::new();
    let catalog = ask(&mut s, json!({"kind": "catalog"})).unwrap();
    let specs: Vec<&str> = catalog
        .as_array()
        .unwrap()
        .iter()
        .map(|e| e["spec"].as_str().unwrap())
        .collect();
    for spec in ["gridworld:10", "rocksample:5:3", "drone:5"] {
        assert!(specs.contains(&spec), "{specs:?}");
    }
    let rs = catalog
        .as_array()
        .unwrap()
        .iter()
        .find(|e| e["spec"] == "rocksample:5:3")
        .unwrap();
    assert_eq!(rs["states"], 201);
    assert_eq!(rs["formulas"][0]["text"], "F good & F exit & G !bad");
}

#[wasm_bindgen_test(unsupported = test)]
fn a_builtin_model_loads_with_its_layout_and_labels() {
    let mut s = Session::new();
    let info = ask(
        &mut s,
        json!({"kind": "load_model", "source": {"kind": "builtin", "spec": "gridworld:3"}}),
    )
    .unwrap();
    assert_eq!(info["states"], 10);
    assert_eq!(info["aps"], json!(["A", "B", "C"]));
    let layout = &info["layout"];
    assert_eq!(
        (layout["width"].as_u64(), layout["height"].as_u64()),
        (Some(3), Some(3))
    );
    assert_eq!(layout["positions"].as_array().unwrap().len(), 10);
    assert_eq!(
        layout["positions"][9],
        Value::Null,
        "the terminal state is off the grid"
    );
}

#[wasm_bindgen_test(unsupported = test)]
fn bad_models_and_formulas_are_typed_errors() {
    let mut s = Session::new();
    let err = ask(
        &mut s,
        json!({"kind": "load_model", "source": {"kind": "builtin", "spec": "rocksample:0:0"}}),
    )
    .unwrap_err();
    assert_eq!(err["stage"], "model", "{err}");
    let text = "discount: 0.95\nvalues: reward\nstates: 2\nactions: 1\nobservations: 1\nT: 0 : 0 : 5 1.0\n";
    let err = ask(
        &mut s,
        json!({"kind": "load_model", "source": {"kind": "cassandra", "text": text}}),
    )
    .unwrap_err();
    assert_eq!(err["stage"], "model");
    assert!(err["message"].as_str().unwrap().contains("line 6"), "{err}");
    let err = ask(&mut s, json!({"kind": "parse_formula", "text": "F (a &"})).unwrap_err();
    assert_eq!(err["stage"], "formula");
    assert_eq!(err["column"], 7);
    assert!(err["caret"].as_str().unwrap().contains('^'), "{err}");
    let err = ask(&mut s, json!({"kind": "step", "budget_ms": 10})).unwrap_err();
    assert_eq!(err["stage"], "check", "stepping before a check: {err}");
}

#[wasm_bindgen_test(unsupported = test)]
fn a_check_steps_to_certified_bounds_then_simulates_and_exports() {
    let mut s = Session::new();
    ask(
        &mut s,
        json!({"kind": "load_model", "source": {"kind": "builtin", "spec": "gridworld:3"}}),
    )
    .unwrap();
    // A budget of backups (it converges at once, after 0), not the clock, stops the run; the
    // timeout is only a safety.
    let started = ask(
        &mut s,
        json!({"kind": "check", "formula": "G !C", "precision": 1e-6, "max_backups": 1000, "timeout_ms": 600000}),
    )
    .unwrap();
    assert!(started["automaton"]["dot"]
        .as_str()
        .unwrap()
        .starts_with("digraph"));
    assert!(started["product"]["product_states"].as_u64().unwrap() > 0);
    let mut last = Value::Null;
    for _ in 0..200 {
        last = ask(&mut s, json!({"kind": "step", "budget_ms": 20})).unwrap();
        if last["done"] == true {
            break;
        }
    }
    assert_eq!(last["done"], true, "{last}");
    let (lower, upper) = (
        last["lower"].as_f64().unwrap(),
        last["upper"].as_f64().unwrap(),
    );
    assert!(
        lower <= upper + 1e-12 && upper - lower <= 1e-6 + 1e-12,
        "{last}"
    );
    // G !C on the 3×3 grid: only the terminal state avoids C forever (1/10 of b0).
    assert!((lower - 0.1).abs() < 1e-6, "{last}");

    let episode = ask(
        &mut s,
        json!({"kind": "simulate", "seed": 3, "max_steps": 50}),
    )
    .unwrap();
    let steps = episode["steps"].as_array().unwrap();
    assert!(!steps.is_empty());
    for step in steps {
        let mass: f64 = step["belief"]
            .as_array()
            .unwrap()
            .iter()
            .map(|e| e[1].as_f64().unwrap())
            .sum();
        assert!(mass <= 1.0 + 1e-9, "{step}");
    }
    let mc = ask(
        &mut s,
        json!({"kind": "monte_carlo", "episodes": 20000, "seed": 5, "max_steps": 100}),
    )
    .unwrap();
    let (lo, hi) = (mc["low"].as_f64().unwrap(), mc["high"].as_f64().unwrap());
    assert!(
        lo <= upper && hi >= lower,
        "Monte Carlo [{lo}, {hi}] misses [{lower}, {upper}]"
    );
    for (what, start) in [
        ("hoa", "HOA: v1"),
        ("dot", "digraph"),
        ("policy_xml", "<?xml"),
    ] {
        let file = ask(&mut s, json!({"kind": "export", "what": what})).unwrap();
        assert!(
            file["text"].as_str().unwrap().starts_with(start),
            "{what}: {file}"
        );
    }
    let err = ask(&mut s, json!({"kind": "export", "what": "png"})).unwrap_err();
    assert_eq!(err["stage"], "export");
}

/// Steps the session's check until it is done; its last progress.
fn solve(s: &mut Session) -> Value {
    let mut last = Value::Null;
    for _ in 0..500 {
        last = ask(s, json!({"kind": "step", "budget_ms": 20})).unwrap();
        if last["done"] == true {
            break;
        }
    }
    assert_eq!(last["done"], true, "{last}");
    last
}

#[wasm_bindgen_test(unsupported = test)]
fn the_session_reuses_the_same_model_and_product_and_says_so() {
    let mut s = Session::new();
    let load = |s: &mut Session, spec: &str| {
        ask(
            s,
            json!({"kind": "load_model", "source": {"kind": "builtin", "spec": spec}}),
        )
        .unwrap()
    };
    // A budget of backups (G !C converges at once, after 0), not the clock, stops each run.
    let check = |s: &mut Session, formula: &str, precision: f64| {
        ask(
            s,
            json!({"kind": "check", "formula": formula, "precision": precision, "max_backups": 1000}),
        )
        .unwrap()
    };
    let first = load(&mut s, "gridworld:3");
    assert_eq!(first["timings"]["reused"], false, "{first}");
    assert!(first["timings"]["build_ms"].as_f64().unwrap() >= 0.0);
    let started = check(&mut s, "G !C", 1e-3);
    let timings = &started["timings"];
    assert_eq!(timings["reused_product"], false, "{timings}");
    for key in [
        "parse_ms",
        "translate_ms",
        "automaton_view_ms",
        "product_ms",
        "solver_init_ms",
    ] {
        assert!(timings[key].as_f64().unwrap() >= 0.0, "{key}: {timings}");
    }
    let a = solve(&mut s);

    // The same spec again: kept, but the check is dropped as for any load.
    let again = load(&mut s, "gridworld:3");
    assert_eq!(again["timings"]["reused"], true, "{again}");
    assert_eq!(again["states"], first["states"]);
    let err = ask(&mut s, json!({"kind": "step", "budget_ms": 10})).unwrap_err();
    assert_eq!(err["stage"], "check", "{err}");

    // The same formula at another precision reuses the product; the answer is the same problem's.
    let started = check(&mut s, "G !C", 1e-6);
    assert_eq!(started["timings"]["reused_product"], true, "{started}");
    assert!(started["automaton"]["dot"]
        .as_str()
        .unwrap()
        .starts_with("digraph"));
    let b = solve(&mut s);
    let (la, ua) = (a["lower"].as_f64().unwrap(), a["upper"].as_f64().unwrap());
    let (lb, ub) = (b["lower"].as_f64().unwrap(), b["upper"].as_f64().unwrap());
    assert!(
        lb <= ua + 1e-9 && la <= ub + 1e-9 && ub - lb <= 1e-6 + 1e-12,
        "1e-3: [{la}, {ua}], 1e-6: [{lb}, {ub}]"
    );

    // Another formula, or another model, builds afresh.
    let started = check(&mut s, "F A", 1e-3);
    assert_eq!(started["timings"]["reused_product"], false, "{started}");
    let other = load(&mut s, "rocksample:4:2");
    assert_eq!(other["timings"]["reused"], false, "{other}");
    // Each state's good rocks as a bit mask over the 2 rocks; the terminal state has none.
    let masks = other["layout"]["rock_bits"].as_array().unwrap();
    assert_eq!(masks.len() as u64, other["states"].as_u64().unwrap());
    assert_eq!(masks.last().unwrap(), &Value::Null);
    let seen: std::collections::BTreeSet<u64> = masks.iter().filter_map(Value::as_u64).collect();
    assert_eq!(seen, (0..4).collect(), "{masks:?}");
    let started = check(&mut s, "G !bad", 1e-3);
    assert_eq!(started["timings"]["reused_product"], false, "{started}");
    assert!(
        started["product"]["pomdp_states"].as_u64().unwrap() > 0,
        "{started}"
    );
}

/// A two-state PRISM model where `b` is disabled in state 1 (so the sink exists).
const PRISM: &str = "pomdp\nobservables o endobservables\nmodule m\n  s : [0..1] init 0;\n  o : [0..1] init 0;\n  [a] s=0 -> 0.5 : (s'=1) & (o'=1) + 0.5 : (s'=0);\n  [b] s=0 -> (s'=0);\n  [a] s=1 -> (s'=1);\nendmodule\nlabel \"goal\" = s=1;\n";

#[wasm_bindgen_test(unsupported = test)]
fn prism_files_and_properties_load_with_line_column_errors() {
    let mut s = Session::new();
    let info = ask(
        &mut s,
        json!({"kind": "load_model", "source": {"kind": "file", "name": "two.prism", "text": PRISM}}),
    )
    .unwrap();
    assert_eq!(info["format"], "prism", "{info}");
    assert_eq!(info["disabled_sink"], true, "{info}");
    // Pasted text (no name) is recognised by its content.
    let pasted = ask(
        &mut s,
        json!({"kind": "load_model", "source": {"kind": "file", "text": format!("// c\n{PRISM}")}}),
    )
    .unwrap();
    assert_eq!(pasted["format"], "prism", "{pasted}");
    let props = ask(
        &mut s,
        json!({"kind": "load_props", "text": "\"r\": Pmax=? [ F \"goal\" ]\nPmax=? [ F s=1 ]\n"}),
    )
    .unwrap();
    let list = props["properties"].as_array().unwrap();
    assert_eq!(list.len(), 2, "{props}");
    assert_eq!(list[0]["name"], "r");
    assert!(
        list[1]["ltl"].as_str().unwrap().contains("\"s=1\""),
        "{props}"
    );
    assert!(props["aps"].as_array().unwrap().iter().any(|a| a == "s=1"));
    let bad = ask(
        &mut s,
        json!({"kind": "load_props", "name": "x.props", "text": "\n  Pmax=? [ F \"nowhere\" ]"}),
    )
    .unwrap_err();
    assert_eq!(
        (bad["line"].as_u64(), bad["column"].as_u64()),
        (Some(2), Some(14)),
        "{bad}"
    );
    assert!(
        bad["message"]
            .as_str()
            .unwrap()
            .starts_with("x.props: line 2, column 14"),
        "{bad}"
    );
    assert!(bad["caret"].as_str().unwrap().ends_with('^'), "{bad}");
    let broken = ask(
        &mut s,
        json!({"kind": "load_model", "source": {"kind": "file", "name": "b.prism", "text": "pomdp\nmodule m\n  x : bool init 3;\nendmodule\n"}}),
    )
    .unwrap_err();
    assert_eq!(broken["line"].as_u64(), Some(3), "{broken}");
    assert!(
        broken["caret"]
            .as_str()
            .unwrap()
            .contains("x : bool init 3"),
        "{broken}"
    );
}

/// A PRISM program with an undefined constant: from state 0, `a` reaches the goal with
/// probability `p` (else a trap), `b` goes to the trap. Pmax(F goal) = p, Pmin(F goal) = 0.
const PRISM_P: &str = "pomdp\nconst double p;\nobservables o endobservables\nmodule m\n  s : [0..2] init 0;\n  o : [0..1] init 0;\n  [a] s=0 -> p : (s'=1) & (o'=1) + (1-p) : (s'=2) & (o'=1);\n  [b] s=0 -> (s'=2) & (o'=1);\n  [a] s>0 -> (s'=s);\nendmodule\nlabel \"goal\" = s=1;\n";

/// Steps the session's check to its end and certifies it: `(lower on φ, upper)`.
fn finish_and_certify(s: &mut Session) -> (f64, f64) {
    for _ in 0..500 {
        if ask(s, json!({"kind": "step", "budget_ms": 20})).unwrap()["done"] == true {
            break;
        }
    }
    let cert = ask(s, json!({"kind": "certify"})).unwrap();
    (
        cert["lower"].as_f64().unwrap(),
        cert["upper"].as_f64().unwrap(),
    )
}

#[wasm_bindgen_test(unsupported = test)]
fn a_prism_program_asks_for_its_constants_and_its_pmin_property_is_checked_as_one_minus_pmax() {
    let mut s = Session::new();
    let asked = ask(
        &mut s,
        json!({"kind": "model_constants", "name": "p.prism", "text": PRISM_P}),
    )
    .unwrap();
    assert_eq!(
        asked,
        json!([{"name": "p", "type": "double", "line": 2, "column": 14}]),
        "{asked}"
    );
    // Other formats have none.
    let none = ask(
        &mut s,
        json!({"kind": "model_constants", "name": "x.json", "text": "{}"}),
    )
    .unwrap();
    assert_eq!(none, json!([]));
    // Without a value the load fails and the message says how to give one.
    let missing = ask(
        &mut s,
        json!({"kind": "load_model", "source": {"kind": "file", "name": "p.prism", "text": PRISM_P}}),
    )
    .unwrap_err();
    assert!(
        missing["message"].as_str().unwrap().contains("--const p="),
        "{missing}"
    );
    let bad = ask(
        &mut s,
        json!({"kind": "load_model", "source": {"kind": "file", "name": "p.prism", "text": PRISM_P, "constants": "p"}}),
    )
    .unwrap_err();
    assert_eq!(bad["stage"], "constants", "{bad}");
    let info = ask(
        &mut s,
        json!({"kind": "load_model", "source": {"kind": "file", "name": "p.prism", "text": PRISM_P, "constants": "p=0.25"}}),
    )
    .unwrap();
    assert_eq!(
        info["states"].as_u64(),
        Some(4),
        "three states and the sink: {info}"
    );
    // The props file's own constant and the program's are both in scope; the reward property is
    // refused, the others load.
    let props = ask(
        &mut s,
        json!({"kind": "load_props", "name": "p.props", "text": "const int K = 1;\n\"max\": Pmax=? [ F s=K ]\n\"min\": Pmin=? [ F \"goal\" ]\n\"cost\": R=? [ F \"goal\" ]\n"}),
    )
    .unwrap();
    let list = props["properties"].as_array().unwrap();
    assert_eq!(list.len(), 2, "{props}");
    assert_eq!(
        (list[0]["negated"].as_bool(), list[1]["negated"].as_bool()),
        (Some(false), Some(true)),
        "{props}"
    );
    let refused = props["refused"].as_array().unwrap();
    assert_eq!(refused.len(), 1, "{props}");
    assert_eq!(refused[0]["name"], "cost");
    assert_eq!(refused[0]["line"].as_u64(), Some(4), "{props}");
    // Pmax(F s=1) = p = 0.25.
    let run = |s: &mut Session, ltl: &str| {
        ask(
            s,
            json!({"kind": "check", "formula": ltl, "precision": 1e-6, "max_backups": 1000, "timeout_ms": 600000}),
        )
        .unwrap();
        finish_and_certify(s)
    };
    let (lo, hi) = run(&mut s, list[0]["ltl"].as_str().unwrap());
    assert!(lo <= 0.25 && 0.25 <= hi && hi - lo < 1e-6, "[{lo}, {hi}]");
    // Pmin(F goal) = 1 − Pmax(¬F goal) = 1 − 1 = 0 (play b).
    let (lo, hi) = run(&mut s, list[1]["ltl"].as_str().unwrap());
    assert!(lo <= 1.0 && hi >= 1.0 && hi - lo < 1e-6, "[{lo}, {hi}]");
}

#[wasm_bindgen_test(unsupported = test)]
fn a_check_on_a_prism_model_avoids_the_sink_then_certifies_and_evaluates() {
    let mut s = Session::new();
    ask(
        &mut s,
        json!({"kind": "load_model", "source": {"kind": "file", "name": "two.prism", "text": PRISM}}),
    )
    .unwrap();
    let started = ask(
        &mut s,
        // Converges at once (0 backups); the budget, not the clock, would stop it otherwise.
        json!({"kind": "check", "formula": "F goal", "precision": 1e-6, "max_backups": 1000, "timeout_ms": 600000}),
    )
    .unwrap();
    assert_eq!(
        started["formula"], "(F goal) & G !\"__disabled\"",
        "{started}"
    );
    for _ in 0..200 {
        if ask(&mut s, json!({"kind": "step", "budget_ms": 20})).unwrap()["done"] == true {
            break;
        }
    }
    let cert = ask(&mut s, json!({"kind": "certify"})).unwrap();
    let lower = cert["lower"].as_f64().unwrap();
    assert!(
        lower > 1.0 - 1e-6 && lower <= cert["upper"].as_f64().unwrap() + 1e-9,
        "{cert}"
    );
    assert!(
        cert["controller"]["dot"]
            .as_str()
            .unwrap()
            .starts_with("digraph controller"),
        "{cert}"
    );
    let fsc = ask(&mut s, json!({"kind": "export", "what": "controller_fsc"})).unwrap();
    let text = fsc["text"].as_str().unwrap().to_string();
    assert!(text.contains("pomcheck-fsc/1"), "{text}");
    let evaluated = ask(
        &mut s,
        json!({"kind": "evaluate", "formula": "F goal", "policy": text}),
    )
    .unwrap();
    assert!(
        evaluated["lower"].as_f64().unwrap() > 1.0 - 1e-6,
        "{evaluated}"
    );
    assert!(
        evaluated["chain_states"].as_u64().unwrap() > 0,
        "{evaluated}"
    );
}

#[wasm_bindgen_test(unsupported = test)]
fn a_reachability_formula_is_solved_as_the_command_line_does_and_rollouts_show_automaton_states() {
    let mut s = Session::new();
    ask(
        &mut s,
        json!({"kind": "load_model", "source": {"kind": "builtin", "spec": "drone:5"}}),
    )
    .unwrap();
    let started = ask(
        &mut s,
        json!({"kind": "check", "formula": "!det U b", "precision": 1e-2, "max_backups": 300, "timeout_ms": 600000}),
    )
    .unwrap();
    // `stay U goal`: the pure reachability shortcut, as in `pomcheck check` (its 578 states are
    // the model's reachable states and `done`), with the automaton still drawn.
    let product = &started["product"];
    assert_eq!(product["shortcut"], true, "{product}");
    assert_eq!(product["pomdp_states"], 578, "{product}");
    let n_q = product["automaton_states"].as_u64().unwrap();
    assert!(n_q >= 2, "{product}");
    for _ in 0..200 {
        if ask(&mut s, json!({"kind": "step", "budget_ms": 20})).unwrap()["done"] == true {
            break;
        }
    }
    let episode = ask(
        &mut s,
        json!({"kind": "simulate", "seed": 1, "max_steps": 60}),
    )
    .unwrap();
    let steps = episode["steps"].as_array().unwrap();
    assert!(steps.len() >= 2, "{episode}");
    for step in steps {
        if step["model_state"].is_null() {
            continue;
        }
        // The automaton's run on the letters read (the shortcut's product has no automaton
        // states of its own).
        let q = step["automaton_state"]
            .as_u64()
            .expect("an automaton state");
        assert!(q < n_q, "{step}");
    }
}

/// The "guess" model of `ltl-semantics.md` §5: `G p` is worth exactly 1/2, the proxy says 1.
const GUESS: &str = include_str!("../data/ltl/guess.json");

/// Loads `text` as a model file, checks `formula` at a work budget, certifies; the certificate.
fn checked(s: &mut Session, name: &str, text: &str, formula: &str) -> Value {
    ask(
        s,
        json!({"kind": "load_model", "source": {"kind": "file", "name": name, "text": text}}),
    )
    .unwrap();
    ask(
        s,
        json!({"kind": "check", "formula": formula, "precision": 1e-6, "max_backups": 1000, "timeout_ms": 600000}),
    )
    .unwrap();
    solve(s);
    ask(s, json!({"kind": "certify"})).unwrap()
}

fn option<'a>(reply: &'a Value, action: &str) -> &'a Value {
    reply["options"]
        .as_array()
        .unwrap()
        .iter()
        .find(|o| o["name"] == action)
        .unwrap_or_else(|| panic!("no option {action}: {reply}"))
}

#[wasm_bindgen_test(unsupported = test)]
fn playing_guess_both_first_actions_are_worth_exactly_one_half_and_the_controller_decides() {
    let mut s = Session::new();
    let cert = checked(&mut s, "guess.json", GUESS, "G p");
    assert_eq!(cert["proxy_exact"], false, "{cert}");
    let first = ask(&mut s, json!({"kind": "play", "seed": 1})).unwrap();
    assert_eq!(first["mode"], "controller", "{first}");
    assert_eq!(first["steps"].as_array().unwrap().len(), 1);
    assert_eq!(first["ending"], Value::Null, "{first}");
    for a in ["a", "b"] {
        let o = option(&first, a);
        assert_eq!(o["lower_exact"], "1/2", "{o}");
        let (lo, hi) = (o["lower"].as_f64().unwrap(), o["upper"].as_f64().unwrap());
        assert!(lo <= 0.5 && (0.5..=1.0).contains(&hi), "{o}");
        assert!(lo > 0.5 - 1e-9, "{o}");
        // Rounded outward: never above the bound computed.
        assert!(
            o["lower_text"].as_str().unwrap().parse::<f64>().unwrap() <= lo,
            "{o}"
        );
        assert!(
            o["upper_text"].as_str().unwrap().parse::<f64>().unwrap() >= hi,
            "{o}"
        );
    }
    assert_eq!(first["value_exact"], "1/2", "{first}");
    assert!(
        first["lower_means"].as_str().unwrap().contains("always a"),
        "{first}"
    );
    // (Compared as numbers: through JavaScript, 1.0 comes back as the integer 1.)
    let choice = &first["controller_choice"];
    assert_eq!(choice.as_array().map(Vec::len), Some(1), "{first}");
    assert_eq!(choice[0][0], "a", "{first}");
    assert_eq!(choice[0][1].as_f64(), Some(1.0), "{first}");
    // From {x: ½, y: ½}, `a` keeps x and loses y; `b` the other way round; a second step
    // is worth ½ either way, and at most ½ (y → bad: an automaton state that accepts nothing).
    let mut decided = 0;
    for seed in 0..12u64 {
        let run = ask(
            &mut s,
            json!({"kind": "play", "seed": seed, "controller_moves": 50}),
        )
        .unwrap();
        let ending = &run["ending"];
        let steps = run["steps"].as_array().unwrap();
        // "Always a": from x the run stays in x forever (accepting), from y it goes to bad.
        let satisfied = steps[1]["model_state"] == 1;
        assert_eq!(ending["satisfied"], satisfied, "{run}");
        let kind = ending["kind"].as_str().unwrap();
        assert!(
            if satisfied {
                kind == "accepting_bscc"
            } else {
                kind == "sink" || kind == "rejecting_bscc"
            },
            "{run}"
        );
        decided += usize::from(satisfied);
        // Seed and actions replay it.
        let again = ask(
            &mut s,
            json!({"kind": "play", "seed": seed, "actions": run["actions"]}),
        )
        .unwrap();
        let trace = |r: &Value| -> Vec<(Value, Value, Value)> {
            r["steps"]
                .as_array()
                .unwrap()
                .iter()
                .map(|st| {
                    (
                        st["model_state"].clone(),
                        st["action"].clone(),
                        st["belief"].clone(),
                    )
                })
                .collect()
        };
        assert_eq!(trace(&again), trace(&run), "seed {seed}");
        assert_eq!(again["ending"], run["ending"], "seed {seed}");
    }
    assert!(
        decided > 0 && decided < 12,
        "both outcomes occur: {decided}"
    );
    // After `b` and observation o the belief is {x: ½, y: ½} again, or the run is in x.
    let after_b = ask(&mut s, json!({"kind": "play", "seed": 3, "actions": ["b"]})).unwrap();
    let steps = after_b["steps"].as_array().unwrap();
    assert_eq!(steps[0]["by"], "you");
    if after_b["ending"].is_null() {
        let a = option(&after_b, "a");
        assert_eq!(a["lower_exact"], "1/2", "{after_b}");
        assert!(a["upper"].as_f64().unwrap() >= 0.5, "{after_b}");
    }
    let err = ask(
        &mut s,
        json!({"kind": "play", "seed": 1, "actions": ["jump"]}),
    )
    .unwrap_err();
    assert_eq!(err["stage"], "play");
    assert!(
        err["message"].as_str().unwrap().contains("`a`, `b`"),
        "{err}"
    );
}

#[wasm_bindgen_test(unsupported = test)]
fn playing_with_an_exact_proxy_bounds_like_the_check_and_ends_at_success_or_a_sink() {
    let mut s = Session::new();
    ask(
        &mut s,
        json!({"kind": "load_model", "source": {"kind": "builtin", "spec": "rocksample:4:2"}}),
    )
    .unwrap();
    ask(
        &mut s,
        json!({"kind": "check", "formula": "F good & F exit & G !bad", "precision": 1e-6, "max_backups": 1000, "timeout_ms": 600000}),
    )
    .unwrap();
    let last = solve(&mut s);
    let cert = ask(&mut s, json!({"kind": "certify"})).unwrap();
    assert_eq!(cert["proxy_exact"], true, "{cert}");
    let (lower, upper) = (
        cert["lower"].as_f64().unwrap(),
        last["upper"].as_f64().unwrap(),
    );
    let first = ask(&mut s, json!({"kind": "play", "seed": 2})).unwrap();
    assert_eq!(first["mode"], "plan", "{first}");
    let options = first["options"].as_array().unwrap();
    assert_eq!(options.len(), 7);
    let best_lower = options
        .iter()
        .map(|o| o["lower"].as_f64().unwrap())
        .fold(0.0, f64::max);
    let best_upper = options
        .iter()
        .map(|o| o["upper"].as_f64().unwrap())
        .fold(0.0, f64::max);
    for o in options {
        assert!(
            o["lower"].as_f64().unwrap() <= o["upper"].as_f64().unwrap(),
            "{o}"
        );
    }
    // One step of the plan behind the check's lower bound is among the options; no option
    // is worth more than the check's upper bound allows.
    assert!(best_lower >= lower - 1e-9, "{best_lower} < {lower}");
    assert!(
        best_lower <= upper + 1e-9 && best_upper >= upper - 1e-9,
        "{first}"
    );
    for seed in 0..4u64 {
        let run = ask(
            &mut s,
            json!({"kind": "play", "seed": seed, "controller_moves": 300}),
        )
        .unwrap();
        let ending = &run["ending"];
        let kind = ending["kind"].as_str().unwrap_or("none");
        assert!(matches!(kind, "success" | "sink"), "{run}");
        assert_eq!(ending["satisfied"], kind == "success", "{run}");
        assert!(run["steps"]
            .as_array()
            .unwrap()
            .iter()
            .all(|st| st["node"].is_null()));
    }
}

const ALWAYS_A: &str =
    r#"{"format": "pomcheck-fsc/1", "nodes": [{"act": {"a": 1}, "next": {"*": {"*": 0}}}]}"#;
const UNIFORM: &str = r#"{"format": "pomcheck-fsc/1", "nodes": [{"act": {"a": 0.5, "b": 0.5}, "next": {"*": {"*": 0}}}]}"#;
const FOREIGN: &str = r#"{"format": "pomcheck-fsc/1", "nodes": [{"act": {"hover": 1}, "next": {"*": {"NE": 0, "*": 0}}}]}"#;

#[wasm_bindgen_test(unsupported = test)]
fn grading_gives_the_command_line_rows_and_refuses_bad_thresholds() {
    let mut s = Session::new();
    ask(
        &mut s,
        json!({"kind": "load_model", "source": {"kind": "file", "name": "guess.json", "text": GUESS}}),
    )
    .unwrap();
    for bad in [1.5, -0.1] {
        let err = ask(
            &mut s,
            json!({"kind": "grade_start", "formula": "G p", "threshold": bad}),
        )
        .unwrap_err();
        assert_eq!(err["stage"], "threshold", "{err}");
        assert!(err["message"].as_str().unwrap().contains("[0, 1]"), "{err}");
    }
    let err = ask(&mut s, json!({"kind": "grade_start", "formula": "G (p"})).unwrap_err();
    assert_eq!(err["stage"], "formula", "{err}");
    let started = ask(
        &mut s,
        json!({"kind": "grade_start", "formula": "G p", "threshold": 0.5}),
    )
    .unwrap();
    assert_eq!(started["formula"], "G p");
    let grade = |s: &mut Session, name: &str, text: &str| {
        ask(s, json!({"kind": "grade", "name": name, "text": text})).unwrap()
    };
    let a = grade(&mut s, "subs/always-a.json", ALWAYS_A);
    assert_eq!(a["row"]["verdict"], "pass", "{a}");
    assert_eq!(a["row"]["exact"], "1/2", "{a}");
    assert_eq!(a["row"]["kind"], "fsc");
    assert_eq!(a["lower_text"].as_str().unwrap().len(), 8, "{a}");
    let u = grade(&mut s, "subs/uniform.json", UNIFORM);
    assert_eq!(u["row"]["verdict"], "fail", "{u}");
    let f = grade(&mut s, "subs/foreign.json", FOREIGN);
    assert_eq!(f["row"]["verdict"], "error", "{f}");
    let why = f["row"]["error"].as_str().unwrap();
    assert!(
        why.contains("`hover`") && why.contains("another model"),
        "{why}"
    );
    let broken = grade(
        &mut s,
        "subs/broken.json",
        "{\"format\": \"pomcheck-fsc/1\", \"nodes\": [",
    );
    assert_eq!(broken["row"]["verdict"], "error", "{broken}");
    assert_eq!(broken["summary"]["total"], 4, "{broken}");
    assert_eq!(broken["summary"]["pass"], 1);
    assert_eq!(broken["summary"]["error"], 2);
    let csv = ask(&mut s, json!({"kind": "export", "what": "grades_csv"})).unwrap();
    let lines: Vec<&str> = csv["text"].as_str().unwrap().lines().collect();
    assert_eq!(
        lines[0],
        "file,verdict,lower,upper,exact,kind,nodes,chain_states,chain_transitions,error"
    );
    assert_eq!(lines.len(), 5, "{csv}");
    assert!(lines[1].starts_with("subs/always-a.json,pass,"), "{csv}");
    let doc = ask(&mut s, json!({"kind": "export", "what": "grades_json"})).unwrap();
    let doc: Value = serde_json::from_str(doc["text"].as_str().unwrap()).unwrap();
    assert_eq!(doc["format"], "pomcheck-grades/1");
    assert_eq!(doc["threshold"], 0.5);
    assert_eq!(doc["rows"].as_array().unwrap().len(), 4);
    // Without a threshold: the values, no verdicts.
    ask(&mut s, json!({"kind": "grade_start", "formula": "G p"})).unwrap();
    let v = grade(&mut s, "a.json", ALWAYS_A);
    assert_eq!(v["row"]["verdict"], Value::Null, "{v}");
    assert_eq!(v["index"], 0);
}

#[wasm_bindgen_test(unsupported = test)]
fn the_controller_is_drawn_merged_by_reach_and_paged_as_a_table_with_the_same_value() {
    let mut s = Session::new();
    ask(
        &mut s,
        json!({"kind": "load_model", "source": {"kind": "builtin", "spec": "rocksample:4:2"}}),
    )
    .unwrap();
    ask(
        &mut s,
        json!({"kind": "check", "formula": "F good & F exit & G !bad", "precision": 1e-6, "max_backups": 1000, "timeout_ms": 600000}),
    )
    .unwrap();
    solve(&mut s);
    let cert = ask(&mut s, json!({"kind": "certify"})).unwrap();
    let c = &cert["controller"];
    assert_eq!(c["order"], "reach", "{c}");
    let reachable = c["reachable_nodes"].as_u64().unwrap();
    assert!(c["unmerged_nodes"].as_u64().unwrap() >= reachable, "{c}");
    if c["hidden_nodes"] == 0 {
        assert_eq!(c["hidden_reach"], 0.0, "{c}");
    }
    let page = ask(&mut s, json!({"kind": "controller_table", "limit": 2})).unwrap();
    assert_eq!(page["total"].as_u64(), Some(reachable), "{page}");
    let rows = page["rows"].as_array().unwrap();
    assert_eq!(rows.len() as u64, reachable.min(2));
    assert_eq!(
        rows[0]["initial"], true,
        "the initial node is visited surely: {page}"
    );
    let action = rows[0]["act"][0][0].as_str().unwrap().to_string();
    let found = ask(
        &mut s,
        json!({"kind": "controller_table", "search": action, "limit": 1000}),
    )
    .unwrap();
    let matching = found["matching"].as_u64().unwrap();
    assert!(matching >= 1 && matching <= reachable, "{found}");
    let none = ask(
        &mut s,
        json!({"kind": "controller_table", "search": "no-such-name"}),
    )
    .unwrap();
    assert_eq!(none["matching"], 0);
    // The merged controller (drawn and exported) and the unmerged one: the same value.
    let mut values = Vec::new();
    for what in ["controller_fsc_merged", "controller_fsc"] {
        let file = ask(&mut s, json!({"kind": "export", "what": what})).unwrap();
        let e = ask(
            &mut s,
            json!({"kind": "evaluate", "formula": "F good & F exit & G !bad", "policy": file["text"]}),
        )
        .unwrap();
        values.push((e["lower"].as_f64().unwrap(), e["upper"].as_f64().unwrap()));
    }
    let ((l1, u1), (l2, u2)) = (values[0], values[1]);
    assert!(
        l1 <= u2 + 1e-12 && l2 <= u1 + 1e-12 && (l1 - l2).abs() < 1e-9,
        "{values:?}"
    );
}
