//! `pomcheck product` and `pomcheck mdp` end to end.

use std::process::Command;

fn pomcheck(args: &[&str]) -> (bool, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_pomcheck"))
        .args(args)
        .output()
        .expect("the binary runs");
    (
        out.status.success(),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

#[test]
fn product_writes_a_pomdp_file_at_discount_one() {
    let dir = std::env::temp_dir().join(format!("pomcheck-product-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("grid.pomdp");
    let path = path.to_str().unwrap();
    let (ok, stdout, stderr) = pomcheck(&["product", "gridworld:3", "!C U A & !C U B", "-o", path]);
    assert!(ok, "{stderr}");
    assert!(stdout.contains("automaton states:"), "{stdout}");
    assert!(stdout.contains("MECs:"));
    let text = std::fs::read_to_string(path).unwrap();
    let m = pomcheck::model::cassandra::parse(&text).unwrap();
    assert_eq!(m.discount, 1.0);
    assert_eq!(m.states.last().map(String::as_str), Some("done"));
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn product_says_when_the_shortcut_applied() {
    let (ok, stdout, stderr) = pomcheck(&["product", "drone:5", "!det U b", "--format", "json"]);
    assert!(ok, "{stderr}");
    assert!(
        stderr.contains("pure reachability: no automaton product"),
        "{stderr}"
    );
    assert!(stdout.trim_start().starts_with('{'));
}

#[test]
fn mdp_json_brackets_one_over_101() {
    let (ok, stdout, stderr) = pomcheck(&["mdp", "gridworld:10", "G !C", "--json"]);
    assert!(ok, "{stderr}");
    let v: serde_json::Value = serde_json::from_str(&stdout).unwrap();
    let (lo, hi) = (v["lower"].as_f64().unwrap(), v["upper"].as_f64().unwrap());
    assert!(lo <= 1.0 / 101.0 && 1.0 / 101.0 <= hi, "[{lo}, {hi}]");
    assert!(hi - lo < 1e-9);
    assert_eq!(v["automaton_states"], 2);
}

#[test]
fn bad_formulas_and_labels_are_errors() {
    let (ok, _, stderr) = pomcheck(&["mdp", "gridworld:3", "F (A"]);
    assert!(!ok);
    assert!(stderr.starts_with("error:"), "{stderr}");
    let (ok, _, stderr) = pomcheck(&["mdp", "gridworld:3", "F gold"]);
    assert!(!ok);
    assert!(
        stderr.contains("proposition `gold` is not a label of the model"),
        "{stderr}"
    );
}

#[test]
fn lovejoy_grid_limit_is_a_flag_and_its_error_names_it() {
    let base = [
        "check",
        "gridworld:3",
        "!C U A & !C U B",
        "--solver",
        "lovejoy:2",
    ];
    let (ok, _, err) = pomcheck(&[&base[..], &["--max-grid-points", "100"]].concat());
    assert!(!ok);
    assert!(err.contains("--max-grid-points"), "{err}");
    let (ok, out, err) = pomcheck(&[&base[..], &["--max-grid-points", "1000", "--json"]].concat());
    assert!(ok, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).expect("json");
    let (lower, upper) = (v["lower"].as_f64().unwrap(), v["upper"].as_f64().unwrap());
    assert!(0.0 <= lower && lower <= upper && upper <= 1.0, "{v}");
}
