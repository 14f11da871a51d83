//! A small deterministic mutation fuzzer over the test models: every
//! mutated PRISM, DRN or property text is read without a panic, and each
//! accepted model has distributions as rows. (The libFuzzer targets in
//! `fuzz/` explore further; this keeps the property in the normal suite.)

use pomcheck::model::drn;
use pomcheck::model::prism::{self, PrismConfig};
use pomcheck::props;

fn data(name: &str) -> String {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/data/prism/").to_string() + name;
    std::fs::read_to_string(path).unwrap()
}

struct Rng(u64);

impl Rng {
    fn below(&mut self, n: usize) -> usize {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        (self.0 % n.max(1) as u64) as usize
    }
}

const PIECES: &[&str] = &[
    " ",
    "\n",
    "(",
    ")",
    "[",
    "]",
    "{",
    "}",
    ";",
    ":",
    "'",
    "=",
    "<=",
    "->",
    "+",
    "-",
    "/",
    "*",
    "&",
    "|",
    "!",
    "..",
    "0",
    "1",
    "7",
    "0.5",
    "1/3",
    "99999999999999999999",
    "s",
    "o",
    "t",
    "\"",
    "state ",
    "action ",
    "init",
    "module m\n",
    "endmodule",
    "label ",
    "const ",
    "U",
    "F",
    "G",
    "é",
    "//",
];

fn mutate(rng: &mut Rng, text: &str) -> String {
    let mut s: Vec<char> = text.chars().collect();
    for _ in 0..1 + rng.below(4) {
        let at = rng.below(s.len() + 1);
        match rng.below(4) {
            0 => {
                let end = (at + 1 + rng.below(12)).min(s.len());
                s.drain(at.min(end)..end);
            }
            1 | 2 => {
                let piece: Vec<char> = PIECES[rng.below(PIECES.len())].chars().collect();
                s.splice(at..at, piece);
            }
            _ => {
                let from = rng.below(s.len());
                let len = rng.below(40).min(s.len() - from);
                let copy: Vec<char> = s[from..from + len].to_vec();
                s.splice(at..at, copy);
            }
        }
    }
    s.into_iter().collect()
}

fn check_rows(m: &prism::PrismModel) {
    let p = &m.pomdp;
    for t in &p.transitions {
        assert_eq!(t.n_rows(), p.n_states());
        for row in t.rows() {
            assert!((row.sum() - 1.0).abs() < 1e-6);
        }
    }
}

#[test]
fn mutated_inputs_never_panic() {
    let config = PrismConfig {
        max_states: 5_000,
        max_transitions: 50_000,
        ..PrismConfig::default()
    };
    let mut rng = Rng(0x9E37_79B9_7F4A_7C15);
    let mut accepted = 0;
    for name in ["tiger.prism", "grid.prism"] {
        let base = data(name);
        for _ in 0..1500 {
            let text = mutate(&mut rng, &base);
            if let Ok(m) = prism::parse_with(&text, &config) {
                check_rows(&m);
                accepted += 1;
                let _ = props::parse_property("Pmax=? [ F s=1 & \"won\" U o>2 ]", &m);
            }
        }
    }
    for name in ["tiger.drn", "grid.drn"] {
        let base = data(name);
        for _ in 0..1500 {
            let text = mutate(&mut rng, &base);
            if let Ok(m) = drn::parse_with(&text, &config) {
                check_rows(&m);
                accepted += 1;
            }
        }
    }
    let base = "\"n\": Pmax=? [ (\"goal\" U s>=3) & G !\"trap\" | X F o=1 ]\n";
    for _ in 0..3000 {
        let _ = props::parse_props_file(&mutate(&mut rng, base));
    }
    assert!(
        accepted > 100,
        "mutations should keep some models valid ({accepted})"
    );
}
