//! The HOA output read back by an independent, strict reader written from
//! the format's definition (Babiak et al., *The Hanoi Omega-Automata
//! Format*, CAV 2015) — Spot's `autfilt` is not available here, so this is
//! the check that what we print means what we built: the header fields,
//! the acceptance condition, the state marks and the edge labels (every
//! letter takes exactly one edge: `deterministic complete` is true), and
//! the automaton read back accepts the same language as the original
//! (exact equivalence).

mod common;

use pomcheck::automaton::equiv::equivalent;
use pomcheck::automaton::{hoa, translate, Dra, RabinPair};
use pomcheck::ltl::{self, random};
use rand::rngs::StdRng;
use rand::SeedableRng;

/// A label expression over proposition indices.
enum Label {
    Const(bool),
    Ap(usize),
    Not(Box<Label>),
    And(Box<Label>, Box<Label>),
    Or(Box<Label>, Box<Label>),
}

impl Label {
    fn holds(&self, letter: u32) -> bool {
        match self {
            Label::Const(b) => *b,
            Label::Ap(i) => letter >> i & 1 == 1,
            Label::Not(e) => !e.holds(letter),
            Label::And(a, b) => a.holds(letter) && b.holds(letter),
            Label::Or(a, b) => a.holds(letter) || b.holds(letter),
        }
    }
}

/// Recursive descent over `or := and ('|' and)*`, `and := not ('&' not)*`,
/// `not := '!' not | 't' | 'f' | INT | '(' or ')'`.
struct LabelParser<'a> {
    s: &'a [u8],
    i: usize,
    aps: usize,
}

impl LabelParser<'_> {
    fn skip(&mut self) {
        while self.i < self.s.len() && self.s[self.i] == b' ' {
            self.i += 1;
        }
    }
    fn eat(&mut self, c: u8) -> bool {
        self.skip();
        if self.s.get(self.i) == Some(&c) {
            self.i += 1;
            true
        } else {
            false
        }
    }
    fn or(&mut self) -> Label {
        let mut e = self.and();
        while self.eat(b'|') {
            e = Label::Or(Box::new(e), Box::new(self.and()));
        }
        e
    }
    fn and(&mut self) -> Label {
        let mut e = self.not();
        while self.eat(b'&') {
            e = Label::And(Box::new(e), Box::new(self.not()));
        }
        e
    }
    fn not(&mut self) -> Label {
        if self.eat(b'!') {
            return Label::Not(Box::new(self.not()));
        }
        if self.eat(b'(') {
            let e = self.or();
            assert!(self.eat(b')'), "unbalanced label");
            return e;
        }
        if self.eat(b't') {
            return Label::Const(true);
        }
        if self.eat(b'f') {
            return Label::Const(false);
        }
        self.skip();
        let start = self.i;
        while self.i < self.s.len() && self.s[self.i].is_ascii_digit() {
            self.i += 1;
        }
        let n: usize = std::str::from_utf8(&self.s[start..self.i])
            .unwrap()
            .parse()
            .unwrap_or_else(|_| panic!("bad label at byte {start}"));
        assert!(n < self.aps, "proposition {n} out of range");
        Label::Ap(n)
    }
}

fn parse_label(text: &str, aps: usize) -> Label {
    let mut p = LabelParser {
        s: text.as_bytes(),
        i: 0,
        aps,
    };
    let e = p.or();
    p.skip();
    assert_eq!(p.i, text.len(), "trailing input in label {text:?}");
    e
}

/// Reads our HOA back into a [`Dra`]; panics on anything the format does
/// not allow or the header does not announce.
fn read_hoa(text: &str) -> Dra {
    let (header, body) = text.split_once("--BODY--\n").expect("--BODY--");
    let body = body.strip_suffix("--END--\n").expect("--END--");
    let field = |name: &str| -> &str {
        let lines: Vec<&str> = header
            .lines()
            .filter_map(|l| l.strip_prefix(name))
            .collect();
        assert_eq!(lines.len(), 1, "exactly one {name} line");
        lines[0].trim()
    };
    assert_eq!(header.lines().next(), Some("HOA: v1"));
    let n: usize = field("States:").parse().unwrap();
    let initial: u32 = field("Start:").parse().unwrap();
    let ap_line = field("AP:");
    let (k, names) = ap_line.split_once(' ').unwrap_or((ap_line, ""));
    let k: usize = k.parse().unwrap();
    let aps: Vec<String> = names
        .split('"')
        .enumerate()
        .filter(|(i, _)| i % 2 == 1)
        .map(|(_, s)| s.to_string())
        .collect();
    assert_eq!(aps.len(), k, "AP count");
    let props = field("properties:");
    for p in ["deterministic", "complete", "state-acc", "explicit-labels"] {
        assert!(props.split(' ').any(|x| x == p), "property {p}");
    }
    // Acceptance: `2m (Fin(0)&Inf(1)) | (Fin(2)&Inf(3)) | …` or `0 f`.
    let acc = field("Acceptance:");
    let (sets, cond) = acc.split_once(' ').unwrap();
    let sets: usize = sets.parse().unwrap();
    let name = field("acc-name:");
    assert_eq!(name, format!("Rabin {}", sets / 2));
    let pairs_of_cond: Vec<(usize, usize)> = if cond == "f" {
        assert_eq!(sets, 0);
        vec![]
    } else {
        cond.split(" | ")
            .map(|t| {
                let t = t.strip_prefix("(Fin(").unwrap().strip_suffix("))").unwrap();
                let (f, i) = t.split_once(")&Inf(").unwrap();
                (f.parse().unwrap(), i.parse().unwrap())
            })
            .collect()
    };
    assert_eq!(pairs_of_cond.len() * 2, sets);
    let mut fin = vec![Vec::new(); pairs_of_cond.len()];
    let mut inf = vec![Vec::new(); pairs_of_cond.len()];
    let l = 1usize << k;
    let mut delta = vec![u32::MAX; n * l];
    let mut current: Option<usize> = None;
    let mut seen = vec![false; n];
    for line in body.lines() {
        if let Some(rest) = line.strip_prefix("State: ") {
            let (q, marks) = rest.split_once(' ').unwrap_or((rest, ""));
            let q: usize = q.parse().unwrap();
            assert!(q < n && !seen[q], "state {q} declared once");
            seen[q] = true;
            current = Some(q);
            let marks = marks.trim();
            if !marks.is_empty() {
                let inner = marks.strip_prefix('{').unwrap().strip_suffix('}').unwrap();
                for m in inner.split(' ') {
                    let m: usize = m.parse().unwrap();
                    assert!(m < sets, "mark {m} out of range");
                    for (p, &(f, i)) in pairs_of_cond.iter().enumerate() {
                        if m == f {
                            fin[p].push(q as u32);
                        }
                        if m == i {
                            inf[p].push(q as u32);
                        }
                    }
                }
            }
        } else {
            let q = current.expect("edge before any state");
            let rest = line.strip_prefix('[').expect("explicit label");
            let (label, target) = rest.split_once("] ").unwrap();
            let t: u32 = target.trim().parse().unwrap();
            assert!((t as usize) < n, "edge target {t} out of range");
            let label = parse_label(label, k);
            for x in 0..l {
                if label.holds(x as u32) {
                    assert_eq!(
                        delta[q * l + x],
                        u32::MAX,
                        "state {q}: two edges on letter {x}"
                    );
                    delta[q * l + x] = t;
                }
            }
        }
    }
    assert!(seen.iter().all(|&s| s), "every state has a State: line");
    assert!(delta.iter().all(|&t| t != u32::MAX), "complete");
    Dra {
        aps,
        n_states: n,
        initial,
        delta,
        pairs: fin
            .into_iter()
            .zip(inf)
            .map(|(fin, inf)| RabinPair { fin, inf })
            .collect(),
    }
}

fn round_trip(text: &str) {
    let f = ltl::parse(text).unwrap_or_else(|e| panic!("{text}: {e}"));
    let dra = translate(&f).unwrap();
    let back = read_hoa(&hoa::to_hoa(&dra));
    assert_eq!(back.aps, dra.aps, "{text}");
    assert!(
        equivalent(&back, &dra),
        "{text}: HOA means another language"
    );
}

#[test]
fn specification_patterns_and_paper_formulas_read_back_to_the_same_language() {
    let text = common::read_shared("reference/dac-patterns.ltl");
    for p in text.lines().map(str::trim).filter(|l| !l.is_empty()) {
        round_trip(p);
    }
    for p in [
        "G !C",
        "!C U A & !C U B",
        "F good & F exit & G !bad",
        "!det U b",
        "true",
        "false",
    ] {
        round_trip(p);
    }
}

#[test]
fn random_formulas_read_back_to_the_same_language() {
    let mut rng = StdRng::seed_from_u64(31);
    let config = random::Config {
        aps: vec!["a".into(), "b".into(), "c".into()],
        max_size: 12,
    };
    for _ in 0..500 {
        let f = random::formula(&mut rng, &config);
        round_trip(&f.to_string());
    }
}
