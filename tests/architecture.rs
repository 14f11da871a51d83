//! ARCHITECTURE.md's code map, checked against the code: every room of `src/` (a folder or a
//! top-level file) has a heading there that lists the rooms it may use, every `crate::…` path in
//! the room's code names one of them (or `util`, the foundation every room may use), every room
//! listed is used, and the declared graph has no circle — so no import runs back up, and no two
//! files of different rooms depend on each other in a circle.
//!
//! A heading reads ``### `src/ROOM/` → `a`, `b` (what for), `c` `` (or `→ (nothing)`); only the
//! first backticked word of each comma-separated item counts, the rest is commentary.

use std::collections::{BTreeMap, BTreeSet};
use std::path::Path;

const ROOT: &str = env!("CARGO_MANIFEST_DIR");
/// The foundation: every room may use it.
const FOUNDATION: &str = "util";

/// The allowed dependencies of each room, from ARCHITECTURE.md.
fn declared() -> BTreeMap<String, BTreeSet<String>> {
    let text = std::fs::read_to_string(Path::new(ROOT).join("ARCHITECTURE.md")).unwrap();
    let mut rooms = BTreeMap::new();
    for line in text.lines() {
        let Some(rest) = line.strip_prefix("### `src/") else {
            continue;
        };
        let Some((path, after)) = rest.split_once('`') else {
            continue;
        };
        let room = path
            .trim_end_matches('/')
            .trim_end_matches(".rs")
            .to_string();
        let Some((_, list)) = after.split_once('→') else {
            panic!("ARCHITECTURE.md: the heading of `{room}` lists no dependencies (`→ …`)");
        };
        let mut deps = BTreeSet::new();
        let mut depth = 0;
        let mut item = String::new();
        let mut items = Vec::new();
        for c in list.chars() {
            match c {
                '(' => depth += 1,
                ')' => depth -= 1,
                ',' if depth == 0 => items.push(std::mem::take(&mut item)),
                _ if depth == 0 => item.push(c),
                _ => {}
            }
        }
        items.push(item);
        for item in items {
            if let Some(name) = item.split('`').nth(1) {
                deps.insert(name.to_string());
            }
        }
        assert!(
            rooms.insert(room.clone(), deps).is_none(),
            "ARCHITECTURE.md: two headings for `{room}`"
        );
    }
    rooms
}

/// Every `.rs` file under `dir`.
fn files(dir: &Path, out: &mut Vec<std::path::PathBuf>) {
    for e in std::fs::read_dir(dir).unwrap().flatten() {
        let p = e.path();
        if p.is_dir() {
            files(&p, out);
        } else if p.extension().is_some_and(|x| x == "rs") {
            out.push(p);
        }
    }
}

/// The rooms each room's code uses (`crate::room` outside comments), with a file that does.
fn used() -> BTreeMap<String, BTreeMap<String, String>> {
    let src = Path::new(ROOT).join("src");
    let mut all = Vec::new();
    files(&src, &mut all);
    let mut rooms: BTreeMap<String, BTreeMap<String, String>> = BTreeMap::new();
    for path in all {
        let rel = path.strip_prefix(&src).unwrap().display().to_string();
        let room = rel
            .split('/')
            .next()
            .unwrap()
            .trim_end_matches(".rs")
            .to_string();
        if room == "lib" || room == "main" {
            continue;
        }
        let uses = rooms.entry(room.clone()).or_default();
        for line in std::fs::read_to_string(&path).unwrap().lines() {
            let code = line.split("//").next().unwrap_or("");
            for (i, _) in code.match_indices("crate::") {
                let name: String = code[i + 7..]
                    .chars()
                    .take_while(|c| c.is_ascii_lowercase() || *c == '_')
                    .collect();
                if !name.is_empty() && name != room {
                    uses.entry(name).or_insert_with(|| rel.clone());
                }
            }
        }
    }
    rooms
}

#[test]
fn every_import_is_one_the_code_map_allows() {
    let declared = declared();
    let used = used();
    let mut problems = Vec::new();
    for room in used.keys() {
        if !declared.contains_key(room) {
            problems.push(format!(
                "`src/{room}` has no heading in ARCHITECTURE.md's code map"
            ));
        }
    }
    for (room, deps) in &declared {
        let Some(uses) = used.get(room) else {
            problems.push(format!(
                "ARCHITECTURE.md names `src/{room}`, which does not exist"
            ));
            continue;
        };
        for (dep, file) in uses {
            if dep == "VERSION" || dep == FOUNDATION {
                continue;
            }
            if !deps.contains(dep) {
                problems.push(format!(
                    "{file} uses `crate::{dep}`, which `{room}` may not use"
                ));
            }
        }
        for dep in deps {
            if !uses.contains_key(dep) {
                problems.push(format!(
                    "ARCHITECTURE.md lets `{room}` use `{dep}`, which it does not use: drop it"
                ));
            }
        }
    }
    assert!(problems.is_empty(), "\n{}", problems.join("\n"));
}

#[test]
fn the_rooms_form_no_circle() {
    let declared = declared();
    // Kahn's algorithm: a room is placed once every room it uses is.
    let mut placed: BTreeSet<&str> = BTreeSet::new();
    loop {
        let ready: Vec<&str> = declared
            .iter()
            .filter(|(room, deps)| {
                !placed.contains(room.as_str())
                    && deps
                        .iter()
                        .all(|d| placed.contains(d.as_str()) || !declared.contains_key(d))
            })
            .map(|(room, _)| room.as_str())
            .collect();
        if ready.is_empty() {
            break;
        }
        placed.extend(ready);
    }
    let left: Vec<&String> = declared
        .keys()
        .filter(|r| !placed.contains(r.as_str()))
        .collect();
    assert!(
        left.is_empty(),
        "these rooms depend on each other in a circle: {left:?}"
    );
    assert!(
        declared.get(FOUNDATION).is_some_and(BTreeSet::is_empty),
        "the foundation `{FOUNDATION}` must use no other room"
    );
}
