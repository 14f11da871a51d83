//! `pomcheck evaluate` and `check --policy-out/--controller-out` end to end:
//! the files `check` writes evaluate to the lower bound it printed, in every
//! format; bad policies are errors, never panics.

use std::process::Command;

use serde_json::Value;

fn pomcheck(args: &[&str]) -> (bool, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_pomcheck"))
        .args(args)
        .output()
        .expect("runs");
    (
        out.status.success(),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

fn data(name: &str) -> String {
    format!("{}/tests/data/ltl/{name}", env!("CARGO_MANIFEST_DIR"))
}

fn json(text: &str) -> Value {
    serde_json::from_str(text).unwrap_or_else(|e| panic!("{e}: {text}"))
}

fn tmp(name: &str) -> String {
    let dir = std::env::temp_dir().join(format!("pomcheck-eval-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir.join(name).to_string_lossy().into_owned()
}

#[test]
fn the_policies_check_writes_evaluate_to_its_lower_bound() {
    for (model, phi) in [
        ("guess.json", "G p"),
        ("sense.json", "G p"),
        ("alternate.json", "G F p"),
    ] {
        let (p_json, c_json) = (
            tmp(&format!("{model}.policy.json")),
            tmp(&format!("{model}.fsc.json")),
        );
        let (ok, out, err) = pomcheck(&[
            "check",
            &data(model),
            phi,
            "--json",
            "--policy-out",
            &p_json,
            "--controller-out",
            &c_json,
        ]);
        assert!(ok, "{err}");
        let report = json(&out);
        let lower = report["lower"].as_f64().unwrap();
        for file in [&p_json, &c_json] {
            let (ok, out, err) =
                pomcheck(&["evaluate", &data(model), phi, "--policy", file, "--json"]);
            assert!(ok, "{model} {file}: {err}");
            let e = json(&out);
            let (lo, hi) = (e["lower"].as_f64().unwrap(), e["upper"].as_f64().unwrap());
            assert!(
                lo - 1e-9 <= lower && lower <= hi + 1e-9,
                "{model} {file}: check printed {lower}, evaluate [{lo}, {hi}]"
            );
            assert!(e["chain_states"].as_u64().unwrap() > 0);
        }
    }
}

#[test]
fn a_sarsop_policy_file_is_evaluated_as_a_greedy_controller() {
    let policy = tmp("cosafe.policy");
    let (ok, _, err) = pomcheck(&[
        "check",
        &data("cosafe.json"),
        "F g",
        "--policy-out",
        &policy,
    ]);
    assert!(ok, "{err}");
    let (ok, out, err) = pomcheck(&[
        "evaluate",
        &data("cosafe.json"),
        "F g",
        "--policy",
        &policy,
        "--json",
    ]);
    assert!(ok, "{err}");
    let e = json(&out);
    assert_eq!(e["kind"], "greedy");
    let (lo, hi) = (e["lower"].as_f64().unwrap(), e["upper"].as_f64().unwrap());
    assert!(
        lo <= 0.5 && 0.5 <= hi + 1e-12 && lo > 0.5 - 1e-9,
        "the greedy policy guesses: [{lo}, {hi}]"
    );
    // A controller α-vectors cannot express is refused for a .policy name.
    let (ok, _, err) = pomcheck(&[
        "check",
        &data("guess.json"),
        "G p",
        "--policy-out",
        &tmp("guess.policy"),
    ]);
    assert!(!ok && err.contains("α-vectors cannot express"), "{err}");
}

#[test]
fn evaluate_prints_the_chain_and_a_monte_carlo_estimate() {
    let (ok, out, err) = pomcheck(&[
        "evaluate",
        &data("alternate.json"),
        "G F p",
        "--policy",
        &data("alternate-always-a.fsc.json"),
        "--episodes",
        "2000",
    ]);
    assert!(ok, "{err}");
    assert!(out.contains("exactly 1/2"), "{out}");
    assert!(
        out.contains("Markov chain:") && out.contains("Monte Carlo:"),
        "{out}"
    );
}

#[test]
fn bad_policies_are_errors_not_panics() {
    let bad = tmp("bad.fsc.json");
    std::fs::write(
        &bad,
        r#"{"format": "pomcheck-fsc/1", "nodes": [{"act": {"a": 1}, "next": {"a": {"o": 4}}}]}"#,
    )
    .unwrap();
    let (ok, _, err) = pomcheck(&["evaluate", &data("guess.json"), "G p", "--policy", &bad]);
    assert!(!ok);
    assert!(
        err.starts_with("error: policy:") && err.contains("nodes[0].next.a.o"),
        "{err}"
    );
    assert!(!err.contains("panicked"), "{err}");
    // A policy of another model.
    let other = tmp("other.policy.json");
    let (ok, _, err) = pomcheck(&["check", &data("sense.json"), "G p", "--policy-out", &other]);
    assert!(ok, "{err}");
    let (ok, _, err) = pomcheck(&["evaluate", &data("guess.json"), "G p", "--policy", &other]);
    assert!(!ok, "a policy of another model must be refused");
    assert!(!err.contains("panicked"), "{err}");
}

#[test]
fn a_support_cap_that_bites_is_reported_and_max_supports_raises_it() {
    // Drone [5,5], `G !det & GF b`: the initial support is almost-surely
    // winning, which the exploration sees only once it has all 3,363
    // supports; at 100 it stops early, says so, and certifies less.
    let run = |cap: &str| {
        let (ok, out, err) = pomcheck(&[
            "check",
            "drone:5",
            "G !det & GF b",
            "--max-backups",
            "500",
            "--max-supports",
            cap,
        ]);
        assert!(ok, "{err}");
        let lower: f64 = out.split_whitespace().next().unwrap().parse().unwrap();
        (lower, out)
    };
    let (capped, out) = run("100");
    assert!(
        out.contains("the exploration stopped at its cap (100 supports"),
        "{out}"
    );
    let (full, out) = run("10000");
    assert!(!out.contains("stopped at its cap"), "{out}");
    assert!(full > 0.999 && capped < full, "{capped} vs {full}");
}
