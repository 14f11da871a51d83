//! `pomcheck info` and `pomcheck convert` end to end.

use std::process::Command;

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

#[test]
fn info_json_has_the_documented_keys() {
    let (ok, out, err) = pomcheck(&["info", "rocksample:5:3", "--json"]);
    assert!(ok, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(v["states"], 201);
    assert_eq!(v["actions"], 8);
    assert_eq!(v["observations"], 3);
    assert_eq!(v["discount"], 0.95);
    assert_eq!(v["labels"]["good"], 12);
    assert_eq!(v["transitions_nonzero"], 1608);
    assert_eq!(v["valid"], true);
}

#[test]
fn convert_round_trips_and_labels_apply() {
    let dir = std::env::temp_dir().join(format!("pomcheck-model-cli-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let pomdp = dir.join("g.pomdp");
    let json = dir.join("g.json");
    let (ok, _, err) = pomcheck(&["convert", "gridworld:3", "-o", pomdp.to_str().unwrap()]);
    assert!(ok && err.contains("labels"), "{err}");
    let (ok, _, err) = pomcheck(&[
        "convert",
        pomdp.to_str().unwrap(),
        "--label",
        "A=x3y3",
        "--label",
        "C=4",
        "-o",
        json.to_str().unwrap(),
    ]);
    assert!(ok, "{err}");
    let (ok, out, _) = pomcheck(&["info", json.to_str().unwrap(), "--json"]);
    assert!(ok);
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(v["labels"]["A"], 1);
    assert_eq!(v["labels"]["C"], 1);
    let (ok, _, err) = pomcheck(&["info", pomdp.to_str().unwrap(), "--label", "A=x9y9"]);
    assert!(!ok && err.contains("unknown state `x9y9`"), "{err}");
    let bad = dir.join("bad.pomdp");
    std::fs::write(
        &bad,
        "states: 2\nactions: 1\nobservations: 1\nT: 0 : 0 : 1 0.5\nO: * uniform\n",
    )
    .unwrap();
    let (ok, out, _) = pomcheck(&["info", bad.to_str().unwrap()]);
    assert!(!ok && out.contains("sums to 0.5"), "{out}");
    std::fs::remove_dir_all(&dir).ok();
}

/// `pomcheck table | head -1`: once the reader is gone the CLI ends the way
/// `cat` does (killed by `SIGPIPE`), without a panic message.
#[cfg(unix)]
#[test]
fn a_closed_pipe_ends_the_cli_quietly() {
    use std::io::{BufRead, BufReader};
    use std::os::unix::process::ExitStatusExt;
    use std::process::Stdio;
    let mut child = Command::new(env!("CARGO_BIN_EXE_pomcheck"))
        .args(["table", "--budget", "1", "--only", "rock [4"])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("runs");
    let mut first = String::new();
    BufReader::new(child.stdout.take().expect("piped"))
        .read_line(&mut first)
        .expect("reads");
    assert!(first.starts_with("Table 1"), "{first}");
    // The reader is dropped here: the rows still to come meet a closed pipe.
    let out = child.wait_with_output().expect("waits");
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!err.contains("panicked"), "{err}");
    assert_eq!(out.status.signal(), Some(13), "{:?}: {err}", out.status);
}
