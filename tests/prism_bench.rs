//! The benchmark-set runner: discovery of models with properties, one row
//! per property, failures as rows, the JSON keys.

use std::path::Path;

use pomcheck::cli::bench::{self, CheckFailure, CheckLimits, Outcome};
use pomcheck::model::Pomdp;

fn data(name: &str) -> String {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/data/prism/").to_string() + name;
    std::fs::read_to_string(path).unwrap()
}

fn set_up(tag: &str) -> std::path::PathBuf {
    let dir = std::env::temp_dir().join(format!("pomcheck-bench-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(dir.join("grid")).unwrap();
    let w = |p: &str, t: &str| std::fs::write(dir.join(p), t).unwrap();
    w("tiger.prism", &data("tiger.prism"));
    w(
        "tiger.props",
        "// two properties\n\"win\": Pmax=? [ F \"won\" ]\nPmax=? [ F \"nolabel\" ]\n",
    );
    w("grid/grid.drn", &data("grid.drn"));
    w("grid/sketch.props", "Pmax=? [ !\"trap\" U \"goal\" ]\n");
    w("broken.prism", "pomdp\nmodule m\n");
    w("broken.props", "Pmax=? [ F \"x\" ]\n");
    w("noprops.prism", &data("grid.prism"));
    w("refused.pm", &data("grid.prism"));
    w(
        "refused.props",
        "Rmin=? [ F \"goal\" ]\n\"low\": Pmin=? [ F \"goal\" ]\n",
    );
    dir
}

/// A stand-in checker that reports the model's size, so that the rows show
/// what reached the checker.
fn sizes(p: &Pomdp, ltl: &str, _: CheckLimits) -> Result<Outcome, CheckFailure> {
    pomcheck::ltl::parse(ltl).map_err(|e| CheckFailure::from(format!("{e:?}")))?;
    Ok(Outcome {
        product_states: p.n_states(),
        lower: 0.0,
        upper: 1.0,
        converged: false,
    })
}

#[test]
fn rows_for_every_property_and_errors_as_rows() {
    let dir = set_up("rows");
    let limits = CheckLimits {
        timeout: 1.0,
        precision: 1e-3,
        max_backups: None,
    };
    let found: Vec<String> = bench::discover(&dir)
        .iter()
        .map(|(m, _)| m.strip_prefix(&dir).unwrap().display().to_string())
        .collect();
    assert_eq!(
        found,
        vec!["broken.prism", "grid/grid.drn", "refused.pm", "tiger.prism"]
    );
    let rows = bench::run_dir(&dir, limits, &sizes);
    let names: Vec<&str> = rows.iter().map(|r| r.model.as_str()).collect();
    assert_eq!(
        names,
        vec![
            "broken.prism",
            "grid/grid.drn",
            "refused.pm#1",
            "refused.pm#low",
            "tiger.prism#win",
            "tiger.prism#2"
        ]
    );
    assert!(
        rows[0].error.as_deref().unwrap().contains("endmodule"),
        "{:?}",
        rows[0]
    );
    assert_eq!(rows[0].states, None);
    assert_eq!(
        (rows[1].states, rows[1].actions, rows[1].observations),
        (Some(9), Some(4), Some(3))
    );
    assert_eq!(rows[1].product_states, Some(9));
    assert_eq!(rows[1].gap, Some(1.0));
    assert!(rows[1].error.is_none());
    assert!(
        rows[2].error.as_deref().unwrap().contains("reward"),
        "{:?}",
        rows[2]
    );
    // Pmin: the stand-in reports [0, 1] on Pmax(¬φ), so [0, 1] on Pmin.
    assert!(rows[3].negated && rows[3].error.is_none(), "{:?}", rows[3]);
    assert_eq!((rows[3].lower, rows[3].upper), (Some(0.0), Some(1.0)));
    assert_eq!(rows[4].states, Some(12));
    assert!(rows[4].error.is_none());
    assert!(
        rows[5].error.as_deref().unwrap().contains("unknown label"),
        "{:?}",
        rows[5]
    );
    let table = bench::table(&rows);
    assert!(table.starts_with("model"));
    assert_eq!(table.matches("error:").count(), 3, "{table}");
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn json_rows_have_the_documented_keys() {
    let dir = set_up("json");
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_pomcheck"))
        .args(["bench", dir.to_str().unwrap(), "--timeout", "1", "--json"])
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let rows = v.as_array().unwrap();
    assert_eq!(rows.len(), 6);
    for r in rows {
        let mut keys: Vec<&str> = r.as_object().unwrap().keys().map(String::as_str).collect();
        keys.sort();
        assert_eq!(
            keys,
            vec![
                "actions",
                "converged",
                "error",
                "gap",
                "lower",
                "model",
                "negated",
                "observations",
                "product_states",
                "seconds",
                "states",
                "upper"
            ]
        );
    }
    assert!(!Path::new(&dir).join("missing").exists());
    std::fs::remove_dir_all(&dir).ok();
}

/// Rows with two jobs are the rows with one, in the same order, at the same work budget: each
/// check is the same deterministic pipeline, only when it runs changes.
#[test]
fn two_jobs_give_the_rows_of_one() {
    let dir = set_up("jobs");
    let run = |jobs: &str| {
        let out = std::process::Command::new(env!("CARGO_BIN_EXE_pomcheck"))
            .args([
                "bench",
                dir.to_str().unwrap(),
                "--timeout",
                "600",
                "--precision",
                "0",
            ])
            .args(["--max-backups", "300", "--json", "--jobs", jobs])
            .output()
            .unwrap();
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        let mut v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
        for r in v.as_array_mut().unwrap() {
            r["seconds"] = serde_json::Value::Null;
        }
        v
    };
    let one = run("1");
    assert_eq!(one.as_array().unwrap().len(), 6);
    assert!(one[1]["lower"].as_f64().is_some(), "{one}");
    assert_eq!(one, run("2"));
    std::fs::remove_dir_all(&dir).ok();
}
