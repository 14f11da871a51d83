//! The PRISM and DRN readers on small hand-written models whose structure
//! is known: state counts, probabilities, labels, observations, the sink for
//! disabled actions, and that a PRISM file and a DRN file of one model give
//! the same POMDP up to state order.

use pomcheck::model::drn;
use pomcheck::model::prism::{self, PrismModel, DISABLED_LABEL};
use pomcheck::model::Pomdp;

fn data(name: &str) -> String {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/data/prism/").to_string() + name;
    std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{path}: {e}"))
}

fn state(m: &PrismModel, name: &str) -> u32 {
    m.pomdp
        .states
        .iter()
        .position(|s| s == name)
        .unwrap_or_else(|| panic!("no state {name} in {:?}", m.pomdp.states)) as u32
}

fn action(p: &Pomdp, name: &str) -> usize {
    p.actions.iter().position(|a| a == name).unwrap()
}

/// `T(to | from, a)`.
fn prob(m: &PrismModel, from: &str, a: &str, to: &str) -> f64 {
    let p = &m.pomdp;
    p.transitions[action(p, a)]
        .row(state(m, from) as usize)
        .get(state(m, to))
}

fn observation(p: &Pomdp, s: u32) -> u32 {
    let row = p.observation_probs[0].row(s as usize);
    assert_eq!(row.len(), 1, "deterministic observations");
    assert_eq!(row.vals[0], 1.0);
    row.cols[0]
}

/// Asserts that `b` is `a` with its states renamed: `map[i]` is the state of
/// `a` that plays `b`'s state `i`. Actions are matched by name, observations
/// by the partition they induce, labels by name (over the labels of `b`).
fn assert_same_up_to_order(a: &Pomdp, b: &Pomdp, map: &[u32]) {
    assert_eq!(a.n_states(), b.n_states());
    assert_eq!(map.len(), b.n_states());
    let mut sorted = map.to_vec();
    sorted.sort_unstable();
    sorted.dedup();
    assert_eq!(sorted.len(), map.len(), "the map is a bijection");
    let mut an = a.actions.clone();
    let mut bn = b.actions.clone();
    an.sort();
    bn.sort();
    assert_eq!(an, bn, "same action names");
    for (bi, name) in b.actions.iter().enumerate() {
        let ai = action(a, name);
        for s in 0..b.n_states() {
            let rb = b.transitions[bi].row(s);
            let ra = a.transitions[ai].row(map[s] as usize);
            assert_eq!(ra.len(), rb.len(), "action {name}, state {}", b.states[s]);
            for (t, p) in rb.iter() {
                let q = ra.get(map[t as usize]);
                assert!(
                    (p - q).abs() < 1e-12,
                    "action {name}, {} -> {}: {p} vs {q}",
                    b.states[s],
                    b.states[t as usize]
                );
            }
        }
    }
    for s in 0..b.n_states() as u32 {
        for t in 0..b.n_states() as u32 {
            assert_eq!(
                observation(b, s) == observation(b, t),
                observation(a, map[s as usize]) == observation(a, map[t as usize]),
                "observation partition at {} and {}",
                b.states[s as usize],
                b.states[t as usize]
            );
        }
    }
    assert_eq!(a.n_observations(), b.n_observations());
    for (name, states) in &b.labels.state {
        let mut mapped: Vec<u32> = states.iter().map(|&s| map[s as usize]).collect();
        mapped.sort_unstable();
        assert_eq!(Some(&mapped), a.labels.state.get(name), "label {name}");
    }
    assert_eq!(b.initial.len(), 1);
    assert_eq!(a.initial, vec![(map[b.initial[0].0 as usize], 1.0)]);
    let mut at: Vec<u32> = b.terminal.iter().map(|&s| map[s as usize]).collect();
    at.sort_unstable();
    assert_eq!(at, a.terminal);
    assert_eq!((a.discount, b.discount), (1.0, 1.0));
}

#[test]
fn tiger_structure() {
    let m = prism::parse(&data("tiger.prism")).unwrap();
    let p = &m.pomdp;
    // 11 reachable valuations (w=3 is not reachable) and the sink.
    assert_eq!(p.n_states(), 12);
    assert_eq!(m.sink, Some(11));
    assert_eq!(p.states[0], "t=2,o=0,w=0", "the initial state comes first");
    assert_eq!(p.initial, vec![(0, 1.0)]);
    assert_eq!(m.variables, vec!["t", "o", "w"]);
    assert_eq!(m.valuations[0], vec![2, 0, 0]);
    assert!(m.valuations[11].is_empty(), "the sink has no valuation");
    // `bonus` is enabled in no reachable state and is dropped.
    assert_eq!(
        p.actions,
        vec!["place", "listen", "open_left", "open_right"]
    );
    // o=0..4 and the sink.
    assert_eq!(
        p.observations,
        vec!["o=0", "o=1", "o=2", "o=3", "o=4", "sink"]
    );
    assert_eq!(prob(&m, "t=2,o=0,w=0", "place", "t=0,o=1,w=0"), 0.5);
    assert_eq!(prob(&m, "t=2,o=0,w=0", "place", "t=1,o=1,w=0"), 0.5);
    assert_eq!(prob(&m, "t=0,o=1,w=0", "listen", "t=0,o=2,w=0"), 0.85);
    assert!((prob(&m, "t=0,o=1,w=0", "listen", "t=0,o=3,w=0") - 0.15).abs() < 1e-15);
    assert_eq!(prob(&m, "t=1,o=2,w=0", "open_left", "t=1,o=4,w=1"), 1.0);
    // Disabled actions lead to the sink: no listening twice, no placing twice.
    assert_eq!(prob(&m, "t=0,o=2,w=0", "listen", "sink"), 1.0);
    assert_eq!(prob(&m, "t=0,o=1,w=0", "place", "sink"), 1.0);
    assert_eq!(prob(&m, "t=2,o=0,w=0", "open_left", "sink"), 1.0);
    // Done states enable nothing: deadlocks loop on every action.
    assert_eq!(m.deadlocks.len(), 4);
    for &d in &m.deadlocks {
        for a in 0..p.n_actions() {
            assert_eq!(p.transitions[a].row(d as usize).cols, &[d]);
        }
    }
    let mut terminal = m.deadlocks.clone();
    terminal.push(11);
    assert_eq!(p.terminal, terminal);
    // Labels.
    let names = |label: &str| -> Vec<&str> {
        p.labels.state[label]
            .iter()
            .map(|&s| p.states[s as usize].as_str())
            .collect()
    };
    let mut won = names("won");
    won.sort();
    assert_eq!(won, vec!["t=0,o=4,w=1", "t=1,o=4,w=1"]);
    assert_eq!(names("done").len(), 4);
    assert_eq!(names("informed").len(), 4);
    assert!(names("informed")
        .iter()
        .all(|s| s.contains("o=2") || s.contains("o=3")));
    assert!(names("never").is_empty());
    assert_eq!(names(DISABLED_LABEL), vec!["sink"]);
    assert!(p.rewards.iter().all(|r| r.iter().all(|&x| x == 0.0)));
}

#[test]
fn tiger_prism_and_drn_agree() {
    let a = prism::parse(&data("tiger.prism")).unwrap();
    let b = drn::parse(&data("tiger.drn")).unwrap();
    // The DRN's state order, written in its comments.
    let order = [
        "t=0,o=4,w=1",
        "t=2,o=0,w=0",
        "t=0,o=1,w=0",
        "t=1,o=1,w=0",
        "t=0,o=2,w=0",
        "t=0,o=3,w=0",
        "t=0,o=4,w=2",
        "t=1,o=3,w=0",
        "t=1,o=2,w=0",
        "t=1,o=4,w=2",
        "t=1,o=4,w=1",
        "sink",
    ];
    let map: Vec<u32> = order.iter().map(|n| state(&a, n)).collect();
    assert_same_up_to_order(&a.pomdp, &b.pomdp, &map);
    assert_eq!(b.sink, Some(11));
    assert!(b.variables.is_empty());
}

#[test]
fn grid_structure_and_agreement() {
    let a = prism::parse(&data("grid.prism")).unwrap();
    let p = &a.pomdp;
    // Nine cells; cell 9 is unreachable; every live cell enables all four
    // moves and trap and goal enable none, so there is no sink.
    assert_eq!(p.n_states(), 9);
    assert_eq!(a.sink, None);
    assert_eq!(p.n_observations(), 3);
    assert_eq!(p.actions, vec!["north", "south", "east", "west"]);
    // From the corner: north 4/5, east slip 1/10, west slip into the wall.
    assert!((prob(&a, "s=0,o=0", "north", "s=3,o=1") - 0.8).abs() < 1e-15);
    assert!((prob(&a, "s=0,o=0", "north", "s=1,o=0") - 0.1).abs() < 1e-15);
    assert!((prob(&a, "s=0,o=0", "north", "s=0,o=0") - 0.1).abs() < 1e-15);
    // Two branches into the same wall are merged.
    assert!((prob(&a, "s=0,o=0", "south", "s=0,o=0") - 0.9).abs() < 1e-15);
    let mut dead: Vec<&str> = a
        .deadlocks
        .iter()
        .map(|&s| p.states[s as usize].as_str())
        .collect();
    dead.sort();
    assert_eq!(dead, vec!["s=4,o=1", "s=8,o=2"]);
    let lab = |l: &str| -> Vec<&str> {
        let mut v: Vec<&str> = p.labels.state[l]
            .iter()
            .map(|&s| p.states[s as usize].as_str())
            .collect();
        v.sort();
        v
    };
    assert_eq!(
        lab("corner"),
        vec!["s=0,o=0", "s=2,o=0", "s=6,o=2", "s=8,o=2"]
    );
    assert_eq!(lab("safe_middle"), vec!["s=3,o=1", "s=5,o=1"]);
    assert_eq!(lab("trap"), vec!["s=4,o=1"]);
    // Observations are the row.
    assert_eq!(
        observation(p, state(&a, "s=3,o=1")),
        observation(p, state(&a, "s=4,o=1"))
    );
    assert_ne!(
        observation(p, state(&a, "s=3,o=1")),
        observation(p, state(&a, "s=6,o=2"))
    );

    let b = drn::parse(&data("grid.drn")).unwrap();
    let map: Vec<u32> = (0..9)
        .map(|s| state(&a, &format!("s={s},o={}", s / 3)))
        .collect();
    assert_same_up_to_order(&a.pomdp, &b.pomdp, &map);
}
