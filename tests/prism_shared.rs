//! The PRISM programs of the published POMDP benchmarks
//! (`../shared/benchmarks/prism-src/`): every instance of its README's table
//! loads with exactly Storm's states, choices, transitions, observations and
//! label sizes; the explicit program `convert` writes reads back with the
//! same sizes; the property files give the queries they should.

use pomcheck::model::prism::{self, PrismConfig, PrismModel};
use pomcheck::props::{self, QueryOptions, Variables};

mod common;

/// One row of the README's instance table.
struct Instance {
    file: String,
    consts: Vec<(String, String)>,
    states: usize,
    choices: usize,
    transitions: usize,
    observations: usize,
    labels: Vec<(String, usize)>,
}

fn unquote(cell: &str) -> String {
    cell.trim().trim_matches('`').to_string()
}

fn instances() -> Vec<Instance> {
    let readme = common::read_shared("benchmarks/prism-src/README.md");
    let mut out = Vec::new();
    for line in readme.lines() {
        let cells: Vec<&str> = line.split('|').map(str::trim).collect();
        // | # | family | file | -const | property | states | choices | transitions | observations | labels | …
        if cells.len() < 11 || cells[1].parse::<usize>().is_err() {
            continue;
        }
        let consts = match unquote(cells[4]).as_str() {
            "—" | "-" | "" => Vec::new(),
            c => prism::parse_constants(c).unwrap(),
        };
        let num = |k: usize| cells[k].parse::<usize>().unwrap();
        let labels = cells[10]
            .split(',')
            .map(|l| {
                let (name, n) = l.trim().rsplit_once(' ').unwrap();
                (name.to_string(), n.parse().unwrap())
            })
            .collect();
        out.push(Instance {
            file: format!("{}/{}", unquote(cells[2]), unquote(cells[3])),
            consts,
            states: num(6),
            choices: num(7),
            transitions: num(8),
            observations: num(9),
            labels,
        });
    }
    out
}

fn load(i: &Instance) -> PrismModel {
    let text = common::read_shared(&format!("benchmarks/prism-src/{}", i.file));
    let config = PrismConfig {
        constants: i.consts.clone(),
        ..PrismConfig::default()
    };
    prism::parse_with(&text, &config).unwrap_or_else(|e| panic!("{}: {e}", i.file))
}

#[test]
fn every_instance_has_storms_sizes() {
    let all = instances();
    assert_eq!(all.len(), 18, "the README lists 18 instances");
    for i in &all {
        let m = load(i);
        let c = m.counts.unwrap();
        let what = format!("{} {:?}", i.file, i.consts);
        assert_eq!(
            (c.states, c.choices, c.transitions, c.observations),
            (i.states, i.choices, i.transitions, i.observations),
            "{what}"
        );
        // Pomcheck's own sizes: Storm's plus the sink, when there is one.
        let sink = usize::from(m.sink.is_some());
        assert_eq!(m.pomdp.n_states(), c.states + sink, "{what}");
        assert_eq!(m.pomdp.n_observations(), c.observations + sink, "{what}");
        for (name, n) in &i.labels {
            let got = match name.as_str() {
                "init" => m.pomdp.initial.len(),
                "deadlock" => m.deadlocks.len(),
                _ => m.pomdp.labels.state[name].len(),
            };
            assert_eq!(got, *n, "{what}: label {name}");
        }
        pomcheck::model::validate(&m.pomdp).unwrap_or_else(|e| panic!("{what}: {e}"));
    }
}

#[test]
fn converted_programs_read_back_with_the_same_sizes() {
    for i in instances() {
        let m = load(&i);
        let text = prism::explicit_program(&m.pomdp, Some(&m.enabled), &m.rewards, &i.file);
        let back = prism::parse(&text).unwrap_or_else(|e| panic!("{}: {e}", i.file));
        assert_eq!(back.counts, m.counts, "{}", i.file);
        assert_eq!(back.pomdp.n_states(), m.pomdp.n_states(), "{}", i.file);
        assert_eq!(back.pomdp.n_actions(), m.pomdp.n_actions(), "{}", i.file);
        assert_eq!(
            back.pomdp.transitions_nonzero(),
            m.pomdp.transitions_nonzero(),
            "{}",
            i.file
        );
        assert_eq!(back.pomdp.labels.state, m.pomdp.labels.state, "{}", i.file);
        assert_eq!(back.rewards.len(), m.rewards.len(), "{}", i.file);
        // Same states in the same order: the rows are equal entry by entry
        // (actions matched by name; the file lists them in another order).
        for (a, name) in m.pomdp.actions.iter().enumerate() {
            let b = back.pomdp.actions.iter().position(|x| x == name).unwrap();
            for s in 0..m.pomdp.n_states() {
                let (x, y) = (
                    m.pomdp.transitions[a].row(s),
                    back.pomdp.transitions[b].row(s),
                );
                // Values within 1e-12: a row whose probabilities sum to
                // 1 ± 1ulp is rescaled once more when read back.
                let close = x
                    .vals
                    .iter()
                    .zip(y.vals)
                    .all(|(p, q)| (p - q).abs() < 1e-12);
                assert!(
                    x.cols == y.cols && close,
                    "{} [{name}] state {s}: {:?} vs {:?}",
                    i.file,
                    x.iter().collect::<Vec<_>>(),
                    y.iter().collect::<Vec<_>>()
                );
            }
        }
    }
}

/// `(checked, refused)` property counts of a family's props file on one of
/// its instances, and the negated ones.
fn props_of(i: &Instance, props_file: &str) -> (Vec<props::Query>, usize) {
    let m = load(i);
    let text = common::read_shared(&format!("benchmarks/prism-src/{props_file}"));
    let mut pomdp = m.pomdp.clone();
    let options = QueryOptions {
        property: None,
        constants: &i.consts,
    };
    let set = props::queries_with(
        &text,
        &mut pomdp,
        Variables::of_prism(&m),
        Some(&m.scope),
        &options,
    )
    .unwrap_or_else(|e| panic!("{props_file}: {e}"));
    for q in &set.queries {
        pomcheck::ltl::parse(&q.ltl).unwrap_or_else(|e| panic!("{}: {e:?}", q.ltl));
        for a in pomcheck::ltl::parse(&q.ltl).unwrap().atoms() {
            assert!(pomdp.labels.contains(&a), "{props_file}: atom {a}");
        }
    }
    (set.queries, set.refused.len())
}

#[test]
fn property_files_give_their_queries() {
    let all = instances();
    let find = |file: &str| all.iter().find(|i| i.file.ends_with(file)).unwrap();
    // crypt: Pmin and Pmax over `correct=1`, an expression atom.
    let (q, refused) = props_of(find("crypt4.prism"), "crypt/crypt.props");
    assert_eq!((q.len(), refused), (2, 0));
    assert!(q[0].negated && q[0].name == "prbmin" && !q[1].negated);
    assert!(q[1].ltl.contains("\"correct=1\""), "{}", q[1].ltl);
    // grid-avoid: an unnamed reward property (refused, the model loads) and
    // two named probabilities.
    let (q, refused) = props_of(find("4x4grid-avoid.prism"), "grid-avoid/grid-avoid.props");
    assert_eq!((q.len(), refused), (2, 1));
    assert_eq!(
        (q[0].name.as_str(), q[1].name.as_str()),
        ("prbmaxgoal", "prbmax")
    );
    // network: reward properties only; the expression over constants
    // `sched=0 & t=T-1 & k=K-1` still parses, so the refusal is about rewards.
    let net = all
        .iter()
        .find(|i| i.file.ends_with("network2.prism"))
        .unwrap();
    let m = load(net);
    let text = common::read_shared("benchmarks/prism-src/network/network.props");
    let e = props::queries_with(
        &text,
        &mut m.pomdp.clone(),
        Variables::of_prism(&m),
        Some(&m.scope),
        &QueryOptions {
            property: None,
            constants: &net.consts,
        },
    )
    .unwrap_err();
    assert!(e.to_string().contains("reward"), "{e}");
    // The same atom in a probability property: the label of the goal states.
    let (q, _) = {
        let mut pomdp = m.pomdp.clone();
        let set = props::queries_with(
            "Pmax=? [ F sched=0 & t=T-1 & k=K-1 ]",
            &mut pomdp,
            Variables::of_prism(&m),
            Some(&m.scope),
            &QueryOptions::default(),
        )
        .unwrap();
        assert_eq!(
            pomdp.labels.state["sched=0&t=T-1&k=K-1"],
            pomdp.labels.state["goal"]
        );
        (set.queries, ())
    };
    assert_eq!(q.len(), 1);
    // drone and refuel: labels defined through formulas.
    for (file, props_file) in [
        ("drone.prism", "drone/drone.props"),
        ("refuel.prism", "refuel/refuel.props"),
        ("nrp.prism", "nrp/nrp.props"),
        ("4x4grid.prism", "grid/grid.props"),
    ] {
        let (q, refused) = props_of(find(file), props_file);
        assert!(!q.is_empty(), "{file}");
        assert!(q.iter().all(|q| !q.negated), "{file}");
        let _ = refused;
    }
    // maze2: its only property is a reward property: an error naming it.
    let maze = find("maze2.prism");
    let m = load(maze);
    let text = common::read_shared("benchmarks/prism-src/maze2/maze2.props");
    let e = props::queries_with(
        &text,
        &mut m.pomdp.clone(),
        Variables::of_prism(&m),
        Some(&m.scope),
        &QueryOptions::default(),
    )
    .unwrap_err();
    assert!(e.to_string().contains("reward properties"), "{e}");
}

/// Two programs written here to exercise what the shared set does not
/// (globals, `init … endinit`, several `[]` modules, unbounded integers,
/// every function), with the sizes Storm gave for them (recorded in the
/// files; the transition rows were compared state by state when written).
#[test]
fn programs_written_against_storm_keep_storms_sizes() {
    let data = |n: &str| {
        std::fs::read_to_string(
            concat!(env!("CARGO_MANIFEST_DIR"), "/tests/data/prism/").to_string() + n,
        )
        .unwrap()
    };
    for (file, m, want) in [
        ("storm_mix.prism", Some("4"), (116, 256, 516, 48)),
        ("storm_mix.prism", Some("7"), (320, 736, 1508, 64)),
        ("storm_functions.prism", None, (15, 24, 33, 10)),
    ] {
        let config = PrismConfig {
            constants: m
                .map(|v| vec![("M".to_string(), v.to_string())])
                .unwrap_or_default(),
            ..PrismConfig::default()
        };
        let got = prism::parse_with(&data(file), &config)
            .unwrap()
            .counts
            .unwrap();
        assert_eq!(
            (got.states, got.choices, got.transitions, got.observations),
            want,
            "{file} {m:?}"
        );
    }
}
