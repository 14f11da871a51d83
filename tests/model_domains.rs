//! The paper's domains: sizes from Table 1, hand-checked probabilities,
//! the shipped `models/` files, specs and drawing layouts.

use pomcheck::model::domains::{self, layout};
use pomcheck::model::load::{builtin_specs, load_model, parse_spec, LoadError};
use pomcheck::model::{json, validate, Pomdp};

fn model(spec: &str) -> Pomdp {
    load_model(spec).unwrap_or_else(|e| panic!("{spec}: {e}"))
}

fn index(m: &Pomdp, list: &[String], name: &str) -> usize {
    list.iter()
        .position(|s| s == name)
        .unwrap_or_else(|| panic!("no `{name}` in {}", m.n_states()))
}

#[test]
fn sizes_match_the_paper_and_every_builtin_validates() {
    let expected = [
        ("gridworld:10", 101, 4, 101),
        ("rocksample:4:2", 65, 7, 3),
        ("rocksample:5:3", 201, 8, 3),
        ("rocksample:7:8", 12545, 13, 3),
        ("drone:5", 626, 5, 10),
        ("drone:5:unrestricted", 626, 5, 10),
        ("drone:7:unrestricted", 2402, 5, 10),
    ];
    for (spec, s, a, o) in expected {
        let m = model(spec);
        assert_eq!(
            (m.n_states(), m.n_actions(), m.n_observations()),
            (s, a, o),
            "{spec}"
        );
    }
    for b in builtin_specs() {
        let m = model(&b.spec);
        assert_eq!(
            (m.n_states(), m.n_actions(), m.n_observations()),
            (b.states, b.actions, b.observations),
            "{}",
            b.spec
        );
        assert_eq!(validate(&m), Ok(vec![]), "{}", b.spec);
        assert!(layout(&b.spec).is_some(), "{}", b.spec);
    }
}

#[test]
fn gridworld_probabilities() {
    let m = model("gridworld:10");
    let cell = |x: usize, y: usize| (x - 1) + (y - 1) * 10;
    let (up, right) = (0, 3);
    // From the corner (1,1), `up`: 0.7 north, 0.1 east, down and left stay.
    let row = m.transitions[up].row(cell(1, 1));
    assert_eq!(row.get(cell(1, 2) as u32), 0.7);
    assert_eq!(row.get(cell(2, 1) as u32), 0.1);
    assert_eq!(row.get(cell(1, 1) as u32), 0.2);
    assert_eq!(
        m.transitions[right].row(cell(5, 5)).get(cell(6, 5) as u32),
        0.7
    );
    // Observations: 1/4 in a corner, 1/6 on an edge, 1/9 inside, 1/101 in T.
    let o = &m.observation_probs[up];
    assert_eq!(o.row(cell(1, 1)).get(cell(2, 2) as u32), 0.25);
    assert_eq!(o.row(cell(1, 1)).len(), 4);
    assert_eq!(o.row(cell(5, 1)).get(cell(4, 2) as u32), 1.0 / 6.0);
    assert_eq!(o.row(cell(5, 5)).len(), 9);
    assert_eq!(o.row(100).len(), 101);
    assert_eq!(o.row(100).get(3), 1.0 / 101.0);
    // T is absorbing, terminal, and carries 1/101 of the initial belief.
    assert_eq!(m.transitions[up].row(100).cols, &[100]);
    assert_eq!(m.terminal, [100]);
    assert_eq!(m.initial.len(), 101);
    assert_eq!(m.initial[100], (100, 1.0 / 101.0));
    // The paper's layout; no cell leads to T.
    assert_eq!(m.labels.state["A"], [cell(9, 3) as u32]);
    assert_eq!(m.labels.state["B"], [cell(8, 8) as u32]);
    assert_eq!(m.labels.state["C"], [cell(4, 3) as u32, cell(4, 6) as u32]);
    assert!(m
        .transitions
        .iter()
        .all(|t| (0..100).all(|s| t.row(s).get(100) == 0.0)));
    let small = model("gridworld:3");
    assert_eq!(small.labels.state["A"], [8]);
    assert_eq!(small.labels.state["B"], [6]);
    assert_eq!(small.labels.state["C"], [4]);
    let custom = model("gridworld:4:goal=4,4;1,4:wall=2,2");
    assert_eq!(custom.n_states(), 17);
    assert_eq!(custom.labels.state["goal"], [12, 15]);
    assert!(matches!(
        load_model("gridworld:4:goal=5,5"),
        Err(LoadError::Domain { .. })
    ));
}

#[test]
fn rocksample_probabilities_and_labels() {
    let m = model("rocksample:5:3");
    let s = |name: &str| index(&m, &m.states, name);
    let a = |name: &str| index(&m, &m.actions, name);
    let (good, bad, none) = (0u32, 1u32, 2u32);
    // Rock 1 at (2,3): η = 1 at distance 0, in both directions.
    let on_rock = s("x2y3_GBG");
    assert_eq!(
        m.observation_probs[a("check_1")].row(on_rock).get(good),
        1.0
    );
    assert_eq!(m.observation_probs[a("check_1")].row(on_rock).len(), 1);
    assert_eq!(
        m.observation_probs[a("check_2")].row(on_rock).get(bad),
        0.5 * (1.0 + (-(5.0f64).sqrt() / 10.0).exp())
    );
    // From the start (1,1), rock 1 is at distance √5.
    let start = s("x1y1_BBB");
    let eta = domains::rocksample_sensor(5f64.sqrt());
    assert_eq!(m.observation_probs[a("check_1")].row(start).get(bad), eta);
    assert_eq!(
        m.observation_probs[a("check_1")].row(start).get(good),
        1.0 - eta
    );
    assert_eq!(m.observation_probs[a("north")].row(start).get(none), 1.0);
    // Moves: deterministic, clamped, `east` at x = 5 exits.
    assert_eq!(
        m.transitions[a("north")].row(start).cols,
        &[s("x1y2_BBB") as u32]
    );
    assert_eq!(m.transitions[a("west")].row(start).cols, &[start as u32]);
    let exit = s("exit");
    assert_eq!(
        m.transitions[a("east")].row(s("x5y4_GGG")).cols,
        &[exit as u32]
    );
    assert_eq!(m.rewards[a("east")][s("x5y4_GGG")], 10.0);
    // Sampling a good rock makes it bad and is labelled `good` on `sample`.
    assert_eq!(
        m.transitions[a("sample")].row(on_rock).cols,
        &[s("x2y3_BBG") as u32]
    );
    let sample = a("sample") as u32;
    assert!(m.labels.state_action["good"].contains(&(on_rock as u32, sample)));
    assert!(m.labels.state_action["bad"].contains(&(s("x2y3_BBG") as u32, sample)));
    assert_eq!(m.labels.state_action["good"].len(), 12);
    assert_eq!(m.labels.state["exit"], [exit as u32]);
    assert_eq!(m.terminal, [exit as u32]);
    // Start (1,1), uniform over the 8 rock configurations.
    assert_eq!(m.initial.len(), 8);
    assert!(m
        .initial
        .iter()
        .all(|&(st, p)| m.states[st as usize].starts_with("x1y1_") && p == 0.125));
    assert!(matches!(
        parse_spec("rocksample:6:2"),
        Err(LoadError::Spec { .. })
    ));
}

#[test]
fn drone_probabilities_and_start_beliefs() {
    let m = model("drone:5");
    let s = |name: &str| index(&m, &m.states, name);
    let a = |name: &str| index(&m, &m.actions, name);
    let o = |name: &str| index(&m, &m.observations, name) as u32;
    // Drone (1,1), agent (3,3), N: the drone moves, the agent has 5 moves.
    let row = m.transitions[a("N")].row(s("d1_1_g3_3"));
    assert_eq!(row.len(), 5);
    assert_eq!(row.get(s("d1_2_g3_4") as u32), 0.2);
    // Restricted: from (4,5) the agent may not enter B = (5,5).
    let row = m.transitions[a("hover")].row(s("d1_1_g4_5"));
    assert_eq!(row.len(), 3);
    assert_eq!(row.get(s("d1_1_g5_5") as u32), 0.0);
    let u = model("drone:5:unrestricted");
    let su = |name: &str| index(&u, &u.states, name);
    let row = u.transitions[4].row(su("d1_1_g4_5"));
    assert_eq!(row.len(), 4);
    assert_eq!(row.get(su("d1_1_g5_5") as u32), 0.25);
    // Leaving the grid or being detected ends in T.
    let t = s("T") as u32;
    assert_eq!(m.transitions[a("W")].row(s("d1_1_g3_3")).cols, &[t]);
    assert_eq!(m.transitions[a("E")].row(s("d3_3_g3_3")).cols, &[t]);
    // Observations after the move.
    let obs = &m.observation_probs[0];
    assert_eq!(obs.row(s("d2_2_g3_3")).cols, &[o("NE")]);
    assert_eq!(obs.row(s("d2_2_g2_1")).cols, &[o("S")]);
    assert_eq!(obs.row(s("d2_2_g4_4")).cols, &[o("OUT")]);
    assert_eq!(obs.row(s("d2_2_g2_2")).cols, &[o("DET")]);
    assert_eq!(obs.row(t as usize).cols, &[o("DET")]);
    // Start beliefs: 21 cells outside [1,2]² vs 24 cells other than (1,1).
    assert_eq!(m.initial.len(), 21);
    assert!(m.initial.iter().all(|&(_, p)| p == 1.0 / 21.0));
    assert_eq!(u.initial.len(), 24);
    assert!(m.initial.iter().any(|&(st, _)| st == s("d1_1_g5_5") as u32));
    assert!(!m.initial.iter().any(|&(st, _)| st == s("d1_1_g2_2") as u32));
    assert_eq!(m.labels.state["det"].len(), 25);
    assert!(m.labels.state["b"].contains(&(s("d5_5_g1_1") as u32)));
}

#[test]
fn shipped_models_equal_the_generators() {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("models");
    for (file, spec) in [
        ("gridworld-3.json", "gridworld:3"),
        ("gridworld-10.json", "gridworld:10"),
        ("rocksample-4-2.json", "rocksample:4:2"),
        ("rocksample-5-3.json", "rocksample:5:3"),
        ("drone-5.json", "drone:5"),
    ] {
        let path = dir.join(file);
        let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{file}: {e}"));
        let generated = model(spec);
        assert!(text == json::write(&generated), "{file} differs from `{spec}`: regenerate with `pomcheck convert {spec} -o models/{file}`");
        assert!(
            load_model(path.to_str().unwrap()).unwrap() == generated,
            "{file}"
        );
    }
}

#[test]
fn layouts_describe_agents_cells_and_rocks() {
    let g = layout("gridworld:10").unwrap();
    assert_eq!((g.width, g.height, g.positions.len()), (10, 10, 101));
    assert_eq!(g.positions[12], vec![[3, 2]]);
    assert!(g.positions[100].is_empty());
    assert!(g
        .cells
        .iter()
        .any(|c| c.label == "A" && (c.x, c.y) == (9, 3)));
    let r = layout("rocksample:5:3").unwrap();
    assert_eq!(r.rocks, vec![[2, 3], [4, 4], [4, 2]]);
    assert_eq!(r.positions.len(), 201);
    let m = model("rocksample:5:3");
    let st = index(&m, &m.states, "x2y3_GBG");
    assert_eq!(r.positions[st], vec![[2, 3]]);
    assert_eq!(r.rock_bits[st], vec![true, false, true]);
    let d = layout("drone:5").unwrap();
    let dm = model("drone:5");
    let st = index(&dm, &dm.states, "d2_1_g4_5");
    assert_eq!(d.positions[st], vec![[2, 1], [4, 5]]);
    assert_eq!(d.agents.len(), 2);
    assert!(layout("Tiger.pomdp").is_none());
    assert!(serde_json::to_string(&d).unwrap().contains("\"rock_bits\""));
}
