//! `pomcheck evaluate` grading a folder of submissions: one row per file in
//! every output (table, CSV, JSON), broken files as rows with their error,
//! the exit status, threshold errors, controllers for another model, and
//! the controller outputs (`--merge`, `--controller-table`, `--controller-dot`).
//!
//! The model (`tests/data/ltl/listen.json`): the hidden side `x` or `y` is
//! drawn at the start; `listen` keeps it and reports it right with
//! probability 0.8; `a` reaches the goal from `x`, `b` from `y`, the other
//! the trap. So "always a" is worth 1/2, "listen once, then act on what was
//! heard" 4/5, and listening longer more.

use std::path::{Path, PathBuf};
use std::process::Command;

use serde_json::Value;

fn pomcheck(args: &[&str]) -> (Option<i32>, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_pomcheck"))
        .args(args)
        .output()
        .expect("runs");
    (
        out.status.code(),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

fn data(name: &str) -> String {
    format!("{}/tests/data/ltl/{name}", env!("CARGO_MANIFEST_DIR"))
}

fn fresh_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("pomcheck-grade-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// A memoryless controller playing `act`.
fn memoryless(act: &str) -> String {
    format!(
        r#"{{"format": "pomcheck-fsc/1", "nodes": [{{"act": {act}, "next": {{"*": {{"*": 0}}}}}}]}}"#
    )
}

/// Listens `k` times, then plays `a` if `ox` was heard more often than `oy`,
/// else `b` (ties: `b`); `swap` acts on the opposite.
fn listen_k(k: usize, swap: bool) -> String {
    // Node (i, d): i listens heard so far, d = #ox − #oy + k; then act.
    let id = |i: usize, d: usize| i * (2 * k + 1) + d;
    let (act_x, act_y) = if swap { ("b", "a") } else { ("a", "b") };
    let mut nodes = Vec::new();
    let total = (k + 1) * (2 * k + 1);
    for i in 0..=k {
        for d in 0..=2 * k {
            if i < k {
                let (up, down) = (
                    id(i + 1, (d + 1).min(2 * k)),
                    id(i + 1, d.saturating_sub(1)),
                );
                nodes.push(format!(
                    r#"{{"act": {{"listen": 1}}, "next": {{"listen": {{"ox": {up}, "oy": {down}, "*": {}}}}}}}"#,
                    id(i, d)
                ));
            } else {
                let a = if d > k { act_x } else { act_y };
                nodes.push(format!(
                    r#"{{"act": {{"{a}": 1}}, "next": {{"*": {{"*": {}}}}}}}"#,
                    id(i, d)
                ));
            }
        }
    }
    assert_eq!(nodes.len(), total);
    format!(
        "{{\"format\": \"pomcheck-fsc/1\", \"initial\": {},\n \"nodes\": [{}]}}",
        id(0, k),
        nodes.join(",\n  ")
    )
}

/// A folder of 20 submissions (18 that evaluate, 2 broken, one of them for
/// another model), one in a subfolder, plus a hidden file that is skipped.
fn submissions() -> PathBuf {
    let dir = fresh_dir("subs");
    let write = |name: &str, text: &str| {
        let path = dir.join(name);
        std::fs::create_dir_all(path.parent().unwrap()).unwrap();
        std::fs::write(path, text).unwrap();
    };
    write("01-always-a.json", &memoryless(r#"{"a": 1}"#));
    write("02-always-b.json", &memoryless(r#"{"b": 1}"#));
    write("03-always-listen.json", &memoryless(r#"{"listen": 1}"#));
    write(
        "04-uniform.json",
        &memoryless(r#"{"listen": 0.5, "a": 0.25, "b": 0.25}"#),
    );
    for k in 1..=5 {
        write(&format!("0{}-listen-{k}.json", 4 + k), &listen_k(k, false));
    }
    write("10-listen-1-swapped.json", &listen_k(1, true));
    write("11-listen-3-swapped.json", &listen_k(3, true));
    write(
        "12-random.json",
        &memoryless(r#"{"listen": 0.7, "a": 0.2, "b": 0.1}"#),
    );
    write(
        "13-broken.json",
        r#"{"format": "pomcheck-fsc/1", "nodes": [{"act": {"a": 1},"#,
    );
    write(
        "14-drone.json",
        r#"{"format": "pomcheck-fsc/1", "nodes": [{"act": {"N": 1}, "next": {"N": {"OUT": 0, "*": 0}}}]}"#,
    );
    write("15-listen-2.json", &listen_k(2, false));
    write("16-always-a-again.json", &memoryless(r#"{"a": 1.0}"#));
    // The solver's own policies, in both α-vector formats.
    for name in ["17-plan.policy.json", "18-sarsop.policy"] {
        let (code, _, err) = pomcheck(&[
            "check",
            &data("listen.json"),
            "F g",
            "--policy-out",
            dir.join(name).to_str().unwrap(),
        ]);
        assert_eq!(code, Some(0), "{err}");
    }
    write("late/19-listen-4.json", &listen_k(4, false));
    write("late/20-always-b.json", &memoryless(r#"{"b": 1}"#));
    write(".hidden.json", "not a submission");
    dir
}

/// RFC 4180 CSV (quoted fields with doubled quotes).
fn parse_csv(text: &str) -> Vec<Vec<String>> {
    let mut rows = Vec::new();
    let mut row = Vec::new();
    let mut field = String::new();
    let mut quoted = false;
    let mut chars = text.chars().peekable();
    while let Some(c) = chars.next() {
        match (quoted, c) {
            (true, '"') if chars.peek() == Some(&'"') => {
                field.push('"');
                chars.next();
            }
            (true, '"') => quoted = false,
            (true, c) => field.push(c),
            (false, '"') => quoted = true,
            (false, ',') => row.push(std::mem::take(&mut field)),
            (false, '\n') => {
                row.push(std::mem::take(&mut field));
                rows.push(std::mem::take(&mut row));
            }
            (false, c) => field.push(c),
        }
    }
    assert!(
        row.is_empty() && field.is_empty(),
        "the CSV ends with a line break"
    );
    rows
}

fn text_of(v: &Value) -> String {
    match v {
        Value::Null => String::new(),
        Value::String(s) => s.clone(),
        other => other.to_string(),
    }
}

#[test]
fn grading_a_folder_gives_one_row_per_file_in_every_format() {
    let dir = submissions();
    let d = dir.to_str().unwrap();
    let model = data("listen.json");
    let grade = |extra: &[&str]| {
        let mut args = vec![
            "evaluate",
            &model,
            "F g",
            "--policy",
            d,
            "--threshold",
            "0.75",
        ];
        args.extend_from_slice(extra);
        pomcheck(&args)
    };
    let (code, out, err) = grade(&["--json"]);
    assert_eq!(code, Some(1), "fails and errors: exit 1 ({err})");
    assert!(
        err.contains("20 policies, threshold 0.75") && !err.contains("panicked"),
        "{err}"
    );
    let doc: Value = serde_json::from_str(&out).unwrap();
    assert_eq!(doc["format"], "pomcheck-grades/1");
    assert_eq!(doc["threshold"], 0.75);
    let rows = doc["rows"].as_array().unwrap();
    assert_eq!(rows.len(), 20, "the hidden file is skipped");
    let files: Vec<String> = rows.iter().map(|r| text_of(&r["file"])).collect();
    let mut sorted = files.clone();
    sorted.sort();
    assert_eq!(files, sorted, "sorted by path");
    assert_eq!(files[0], format!("{d}/01-always-a.json"));
    assert_eq!(files[19], format!("{d}/late/20-always-b.json"));
    let row = |name: &str| {
        rows.iter()
            .find(|r| text_of(&r["file"]).ends_with(name))
            .unwrap_or_else(|| panic!("no row {name}"))
    };
    // Values a person can check by hand.
    assert_eq!(row("01-always-a.json")["exact"], "1/2");
    assert_eq!(row("01-always-a.json")["verdict"], "fail");
    assert_eq!(row("03-always-listen.json")["exact"], "0");
    assert_eq!(row("05-listen-1.json")["exact"], "4/5");
    assert_eq!(row("05-listen-1.json")["verdict"], "pass");
    assert_eq!(row("10-listen-1-swapped.json")["exact"], "1/5");
    assert_eq!(row("17-plan.policy.json")["kind"], "plan");
    assert_eq!(row("18-sarsop.policy")["kind"], "greedy");
    // Broken files are rows with their error, nothing else.
    let broken = row("13-broken.json");
    assert_eq!(broken["verdict"], "error");
    assert!(text_of(&broken["error"]).contains("line 1"), "{broken}");
    assert!(broken["lower"].is_null() && broken["nodes"].is_null());
    let foreign = text_of(&row("14-drone.json")["error"]);
    assert!(
        foreign.contains("actions `N`")
            && foreign.contains("observations `OUT`")
            && foreign.contains("another model"),
        "{foreign}"
    );
    // Every verdict follows from its row; more listening is worth more.
    let mut summary = [0usize; 4];
    for r in rows {
        let verdict = text_of(&r["verdict"]);
        if verdict == "error" {
            summary[3] += 1;
            continue;
        }
        let (lo, hi) = (r["lower"].as_f64().unwrap(), r["upper"].as_f64().unwrap());
        assert!(0.0 <= lo && lo <= hi && hi <= 1.0, "{r}");
        assert!(r["nodes"].as_u64().unwrap() >= 1 && r["chain_states"].as_u64().unwrap() >= 1);
        match verdict.as_str() {
            "pass" => {
                summary[0] += 1;
                assert!(lo >= 0.75 || (r["exact"].is_string() && hi >= 0.75), "{r}");
            }
            "fail" => {
                summary[1] += 1;
                assert!(hi < 0.75 || (r["exact"].is_string() && lo < 0.75), "{r}");
            }
            other => panic!("{other}: {r}"),
        }
    }
    let s = &doc["summary"];
    assert_eq!(
        [
            s["pass"].clone(),
            s["fail"].clone(),
            s["undecided"].clone(),
            s["error"].clone()
        ],
        [
            summary[0].into(),
            summary[1].into(),
            Value::from(0),
            summary[3].into()
        ]
    );
    assert_eq!(summary[3], 2);
    let value = |name: &str| row(name)["lower"].as_f64().unwrap();
    for k in 1..5 {
        let (a, b) = (format!("listen-{k}.json"), format!("listen-{}.json", k + 1));
        let (a, b) = (
            value(&format!("0{}-{a}", 4 + k)),
            value(&format!("0{}-{b}", 5 + k)),
        );
        assert!(a <= b + 1e-9, "listening {k} times: {a}, once more: {b}");
    }

    // The CSV has the same rows, column by column.
    let (code, out, _) = grade(&["--csv"]);
    assert_eq!(code, Some(1));
    let csv = parse_csv(&out);
    assert_eq!(
        csv[0],
        [
            "file",
            "verdict",
            "lower",
            "upper",
            "exact",
            "kind",
            "nodes",
            "chain_states",
            "chain_transitions",
            "error"
        ]
    );
    assert_eq!(csv.len(), 21);
    for (line, r) in csv[1..].iter().zip(rows) {
        for (column, cell) in csv[0].iter().zip(line) {
            match column.as_str() {
                "lower" | "upper" if !cell.is_empty() => {
                    assert_eq!(cell.parse::<f64>().unwrap(), r[column].as_f64().unwrap())
                }
                _ => assert_eq!(
                    cell,
                    &text_of(&r[column]),
                    "{column} of {}",
                    text_of(&r["file"])
                ),
            }
        }
    }

    // The table: a header, 20 rows, the summary on stderr.
    let (code, out, err) = grade(&[]);
    assert_eq!(code, Some(1));
    assert_eq!(out.lines().count(), 21, "{out}");
    assert!(out.lines().nth(1).unwrap().contains("01-always-a.json"));
    assert!(err.contains("2 error"), "{err}");

    // Exit status 0 when every row passes; without a threshold, when every
    // row was evaluated.
    let pass = [
        dir.join("05-listen-1.json"),
        dir.join("17-plan.policy.json"),
    ];
    let pass: Vec<&str> = pass.iter().map(|p| p.to_str().unwrap()).collect();
    let (code, out, err) = pomcheck(&[
        "evaluate",
        &model,
        "F g",
        "--policy",
        pass[0],
        pass[1],
        "--threshold",
        "0.75",
    ]);
    assert_eq!(code, Some(0), "{out}{err}");
    assert!(out.contains("2 policies, threshold 0.75: 2 pass"), "{out}");
    let (code, _, _) = pomcheck(&["evaluate", &model, "F g", "--policy", d]);
    assert_eq!(code, Some(1), "two rows erred");
    let late = dir.join("late");
    let (code, out, _) = pomcheck(&[
        "evaluate",
        &model,
        "F g",
        "--policy",
        late.to_str().unwrap(),
        "--csv",
    ]);
    assert_eq!(code, Some(0));
    assert_eq!(out.lines().count(), 3, "{out}");
}

#[test]
fn the_rows_match_single_evaluations() {
    let model = data("listen.json");
    let dir = fresh_dir("single");
    let path = dir.join("listen-3.json");
    std::fs::write(&path, listen_k(3, false)).unwrap();
    let p = path.to_str().unwrap();
    let (code, out, err) = pomcheck(&["evaluate", &model, "F g", "--policy", p, "--json"]);
    assert_eq!(code, Some(0), "{err}");
    let single: Value = serde_json::from_str(&out).unwrap();
    let (code, out, _) = pomcheck(&[
        "evaluate",
        &model,
        "F g",
        "--policy",
        p,
        "--threshold",
        "0.9",
        "--json",
    ]);
    let graded: Value = serde_json::from_str(&out).unwrap();
    let row = &graded["rows"][0];
    for key in [
        "lower",
        "upper",
        "exact",
        "nodes",
        "chain_states",
        "chain_transitions",
        "kind",
    ] {
        assert_eq!(row[key], single[key], "{key}");
    }
    // 0.8³ + 3·0.8²·0.2 = 112/125 = 0.896 < 0.9.
    assert_eq!(row["exact"], "112/125");
    assert_eq!(row["verdict"], "fail");
    assert_eq!(code, Some(1));
}

#[test]
fn thresholds_outside_the_unit_interval_are_errors() {
    let model = data("listen.json");
    let policy = data("guess-always-a.fsc.json");
    for bad in ["1.5", "-0.1", "NaN", "inf"] {
        let (code, out, err) = pomcheck(&[
            "evaluate",
            &model,
            "F g",
            "--policy",
            &policy,
            &format!("--threshold={bad}"),
        ]);
        assert_eq!(code, Some(1), "{bad}: {out}");
        assert!(
            err.contains("threshold") && err.contains("[0, 1]"),
            "{bad}: {err}"
        );
        assert!(out.is_empty(), "nothing is graded: {out}");
    }
    let (code, _, err) = pomcheck(&[
        "evaluate",
        &model,
        "F g",
        "--policy",
        &policy,
        "--threshold",
        "high",
    ]);
    assert_ne!(code, Some(0));
    assert!(err.contains("--threshold"), "{err}");
}

#[test]
fn policies_for_another_model_name_what_differs() {
    let model = data("listen.json");
    let dir = fresh_dir("foreign");
    // A controller file for the drone.
    let c = dir.join("drone.fsc.json");
    std::fs::write(
        &c,
        r#"{"format": "pomcheck-fsc/1", "nodes": [{"act": {"N": 0.5, "hover": 0.5}, "next": {"*": {"OUT": 0, "NE": 0, "*": 0}}}]}"#,
    )
    .unwrap();
    let (code, _, err) = pomcheck(&["evaluate", &model, "F g", "--policy", c.to_str().unwrap()]);
    assert_eq!(code, Some(1));
    assert!(
        err.contains("actions `N`, `hover`")
            && err.contains("observations `NE`, `OUT`")
            && err.contains("the model's actions: `listen`, `a`, `b`"),
        "{err}"
    );
    // A policy JSON of another model with the same sizes: the names differ.
    let p = dir.join("p.json");
    let (code, _, err) = pomcheck(&["check", &model, "F g", "--policy-out", p.to_str().unwrap()]);
    assert_eq!(code, Some(0), "{err}");
    let renamed = std::fs::read_to_string(&p)
        .unwrap()
        .replace("\"listen\"", "\"wait\"");
    std::fs::write(&p, renamed).unwrap();
    let (code, _, err) = pomcheck(&["evaluate", &model, "F g", "--policy", p.to_str().unwrap()]);
    assert_eq!(code, Some(1));
    assert!(err.contains("actions `wait` are not the model's"), "{err}");
    // A formula whose propositions the model lacks stops before any row.
    let (code, out, err) = pomcheck(&[
        "evaluate",
        &model,
        "F goal",
        "--policy",
        dir.to_str().unwrap(),
    ]);
    assert_eq!(code, Some(1));
    assert!(out.is_empty() && err.contains("goal"), "{err}");
}

#[test]
fn a_merged_controller_keeps_its_value_and_prints_as_a_table() {
    let model = data("listen.json");
    let dir = fresh_dir("merge");
    let path = dir.join("listen-4.json");
    std::fs::write(&path, listen_k(4, false)).unwrap();
    let p = path.to_str().unwrap();
    let out_path = dir.join("merged.json");
    let dot = dir.join("c.dot");
    let (code, out, err) = pomcheck(&[
        "evaluate",
        &model,
        "F g",
        "--policy",
        p,
        "--merge",
        "--json",
        "--controller-out",
        out_path.to_str().unwrap(),
        "--controller-dot",
        dot.to_str().unwrap(),
        "--max-nodes",
        "5",
    ]);
    assert_eq!(code, Some(0), "{err}");
    let v: Value = serde_json::from_str(&out).unwrap();
    // The counter's saturated and unreachable corners merge away.
    let (before, after) = (
        v["nodes"].as_u64().unwrap(),
        v["merged"]["nodes"].as_u64().unwrap(),
    );
    assert!(after < before, "{before} → {after}");
    assert_eq!(v["merged"]["exact"], v["exact"]);
    assert!(v["exact"].is_string());
    // The merged file evaluates to the same value and does not merge further.
    let (code, out, _) = pomcheck(&[
        "evaluate",
        &model,
        "F g",
        "--policy",
        out_path.to_str().unwrap(),
        "--merge",
        "--json",
    ]);
    assert_eq!(code, Some(0));
    let w: Value = serde_json::from_str(&out).unwrap();
    assert_eq!(
        (
            w["exact"].clone(),
            w["nodes"].as_u64(),
            w["merged"]["nodes"].as_u64()
        ),
        (v["exact"].clone(), Some(after), Some(after))
    );
    let dot = std::fs::read_to_string(&dot).unwrap();
    assert!(
        dot.contains("more reachable nodes not drawn")
            && dot.contains("a run visits one with probability"),
        "{dot}"
    );
    // The table: searched by observation, paged.
    let (code, out, err) = pomcheck(&[
        "evaluate",
        &model,
        "F g",
        "--policy",
        p,
        "--controller-table",
        "--table-search",
        "ox",
        "--table-limit",
        "3",
    ]);
    assert_eq!(code, Some(0), "{err}");
    let lines: Vec<&str> = out.lines().collect();
    let start = lines
        .iter()
        .position(|l| l.starts_with("controller table:"))
        .unwrap();
    assert!(lines[start].contains("rows 1–3 of"), "{out}");
    assert_eq!(lines[start + 1], "node\treach\taction\tsuccessors");
    assert_eq!(lines.len(), start + 5, "{out}");
    assert!(
        lines[start + 2].contains("(initial)") && lines[start + 2].contains("1.000"),
        "{out}"
    );
    for l in &lines[start + 2..] {
        assert!(l.contains("ox → "), "{l}");
    }
    // Grading refuses the single-policy outputs.
    let (code, _, err) = pomcheck(&["evaluate", &model, "F g", "--policy", p, p, "--merge"]);
    assert_eq!(code, Some(1));
    assert!(err.contains("apply to one policy"), "{err}");
    let _ = Path::new(p);
}
