//! No panic on damaged input: seeded random mutations of real models fed to
//! the `.pomdp`, JSON and label parsers and to spec parsing (a cheap, always
//! run complement to the cargo-fuzz targets).

use pomcheck::model::domains::layout;
use pomcheck::model::load::load_model;
use pomcheck::model::{cassandra, json, labels, validate};
use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};

const ALPHABET: &[u8] = b" \n:*#.0123456789+-eEabsTORuniformidentystartcludexv\"[]{},";

fn mutate(rng: &mut StdRng, text: &str) -> String {
    let mut b = text.as_bytes().to_vec();
    for _ in 0..rng.random_range(1..6) {
        if b.is_empty() {
            break;
        }
        let i = rng.random_range(0..b.len());
        match rng.random_range(0..4) {
            0 => b[i] = ALPHABET[rng.random_range(0..ALPHABET.len())],
            1 => {
                b.remove(i);
            }
            2 => b.insert(i, ALPHABET[rng.random_range(0..ALPHABET.len())]),
            _ => b.truncate(i),
        }
    }
    String::from_utf8_lossy(&b).into_owned()
}

#[test]
fn mutated_pomdp_and_json_texts_never_panic() {
    let mut rng = StdRng::seed_from_u64(7);
    let tiger = "discount: 0.95\nvalues: reward\nstates: tiger-left tiger-right\nactions: listen open-left open-right\nobservations: obs-left obs-right\nstart: uniform\nT:listen\nidentity\nT:open-left\nuniform\nT: open-right : * : * 0.5\nO:listen\n0.85 0.15\n0.15 0.85\nO: * : * : obs-left 0.5\nO:open-left\nuniform\nO:open-right\nuniform\nR:listen : * : * : * -1\nR: open-left : tiger-left\n1 2\n3 4\nR:open-right : tiger-left : * : * 10\n";
    let small_json = json::write(&load_model("gridworld:3").unwrap());
    for _ in 0..3000 {
        let t = mutate(&mut rng, tiger);
        if let Ok(m) = cassandra::parse(&t) {
            if validate(&m).is_ok() {
                assert!(cassandra::parse(&cassandra::write(&m)).unwrap() == m, "{t}");
            }
        }
        let j = mutate(&mut rng, &small_json);
        if let Ok(m) = json::parse(&j) {
            if validate(&m).is_ok() {
                assert!(json::parse(&json::write(&m)).unwrap() == m);
            }
        }
        let _ = labels::parse_sidecar(&j);
    }
}

#[test]
fn odd_specs_give_errors_not_panics() {
    for spec in [
        "gridworld:0",
        "gridworld:70000",
        "gridworld:60000",
        "gridworld:x",
        "gridworld:3:A",
        "gridworld:3:A=1",
        "gridworld:3:A=9,9",
        "rocksample",
        "rocksample:7",
        "rocksample:1:99",
        "drone:",
        "drone:2",
        "drone:65",
        "drone:64",
        "drone:5:sideways",
        "drone:5:u:x",
    ] {
        assert!(load_model(spec).is_err(), "{spec}");
        let _ = layout(spec);
    }
    assert!(load_model("no-such-file.pomdp").is_err());
    assert!(load_model("model.prism")
        .unwrap_err()
        .to_string()
        .contains("not supported yet"));
}
