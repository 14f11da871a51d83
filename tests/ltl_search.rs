//! The certificate against an independent brute force (issue 24): random
//! small POMDPs × formula shapes, every memoryless observation-based and
//! every two-node controller (deterministic or uniform at each node)
//! evaluated exactly by code written here — a hand-written monitor per
//! formula, bottom SCCs by reachability, a dense linear solve — never by
//! the crate's automaton, chain or controller code. The printed lower bound
//! should reach the best of them (within 1e-6) on at least 99.5 % of cases;
//! the printed upper bound must lie above it on all.
//!
//! `cargo test --release --test ltl_search -- --ignored --nocapture` runs
//! the 2,000-case version and prints the figures.

use pomcheck::model::{Labels, Pomdp, SparseMatrix};
use pomcheck::pipeline::{self, CheckConfig};
use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};

/// A formula shape: its text and its semantics on a finite-state chain, as
/// a deterministic monitor read on each state's letter (`p`, `q`), and the
/// acceptance of a bottom SCC from its (letter, monitor) pairs.
#[derive(Clone, Copy, Debug)]
struct Shape {
    text: &'static str,
    /// The monitor's initial state.
    start: u8,
    /// The monitor's step on reading a state's letter.
    step: fn(u8, bool, bool) -> u8,
    /// Whether a bottom SCC whose states carry these (p, q, monitor) is
    /// accepting (every state of a BSCC is visited infinitely often).
    accepts: fn(&[(bool, bool, u8)]) -> bool,
}

const DEAD: u8 = 9;

fn keep(_: u8, _: bool, _: bool) -> u8 {
    0
}

fn shapes() -> Vec<Shape> {
    vec![
        Shape {
            text: "F G p",
            start: 0,
            step: keep,
            accepts: |c| c.iter().all(|x| x.0),
        },
        Shape {
            text: "G F p & G F q",
            start: 0,
            step: keep,
            accepts: |c| c.iter().any(|x| x.0) && c.iter().any(|x| x.1),
        },
        Shape {
            text: "G F p",
            start: 0,
            step: keep,
            accepts: |c| c.iter().any(|x| x.0),
        },
        Shape {
            text: "F G p | G F q",
            start: 0,
            step: keep,
            accepts: |c| c.iter().all(|x| x.0) || c.iter().any(|x| x.1),
        },
        Shape {
            text: "G p",
            start: 0,
            step: |m, p, _| if m == DEAD || !p { DEAD } else { 0 },
            accepts: |c| c.iter().all(|x| x.2 != DEAD),
        },
        Shape {
            // Position i needs p_i or q_{i+1}: monitor 1 = "q owed".
            text: "G (p | X q)",
            start: 0,
            step: |m, p, q| match (m, p) {
                (DEAD, _) => DEAD,
                (1, _) if !q => DEAD,
                (_, false) => 1,
                _ => 0,
            },
            accepts: |c| c.iter().all(|x| x.2 != DEAD),
        },
        Shape {
            text: "G (p -> X q)",
            start: 0,
            step: |m, p, q| match (m, p) {
                (DEAD, _) => DEAD,
                (1, _) if !q => DEAD,
                (_, true) => 1,
                _ => 0,
            },
            accepts: |c| c.iter().all(|x| x.2 != DEAD),
        },
        Shape {
            // Monitor 1 = "a p is waiting for its q".
            text: "G (p -> F q)",
            start: 0,
            step: |m, p, q| u8::from((m == 1 || p) && !q),
            accepts: |c| c.iter().any(|x| x.2 == 0),
        },
    ]
}

/// A random POMDP: `n` states, 2 actions, `k` observations, labels `p`, `q`,
/// an initial distribution on one or two states.
fn random_pomdp(rng: &mut StdRng, n: usize, k: usize) -> Pomdp {
    let row = |rng: &mut StdRng, cols: usize, max: usize| -> Vec<(u32, f64)> {
        let m = rng.random_range(1..=max.min(cols));
        let mut c: Vec<u32> = (0..m).map(|_| rng.random_range(0..cols as u32)).collect();
        c.sort_unstable();
        c.dedup();
        let w: Vec<f64> = c.iter().map(|_| rng.random_range(1..4) as f64).collect();
        let t: f64 = w.iter().sum();
        c.into_iter().zip(w).map(|(j, x)| (j, x / t)).collect()
    };
    let mut transitions = Vec::new();
    let mut observation_probs = Vec::new();
    for _ in 0..2 {
        transitions.push(SparseMatrix::from_rows(n, (0..n).map(|_| row(rng, n, 3))));
        observation_probs.push(SparseMatrix::from_rows(k, (0..n).map(|_| row(rng, k, 2))));
    }
    let mut labels = Labels::default();
    for name in ["p", "q"] {
        let v: Vec<u32> = (0..n as u32).filter(|_| rng.random_bool(0.6)).collect();
        labels.state.insert(name.into(), v);
    }
    let initial = if rng.random_bool(0.5) {
        vec![(0, 1.0)]
    } else {
        vec![(0, 0.5), (1, 0.5)]
    };
    Pomdp {
        states: (0..n).map(|i| format!("s{i}")).collect(),
        actions: vec!["a".into(), "b".into()],
        observations: (0..k).map(|i| format!("o{i}")).collect(),
        discount: 1.0,
        transitions,
        observation_probs,
        rewards: vec![vec![0.0; n]; 2],
        initial,
        labels,
        terminal: Vec::new(),
    }
}

/// A controller of the oracle's families: per node an action choice
/// (0 = a, 1 = b, 2 = uniform) and per (node, action, observation) the next
/// node; `node_of_start` the initial node.
struct Small {
    act: Vec<u8>,
    next: Vec<usize>,
    initial: usize,
    n_obs: usize,
}

impl Small {
    fn probs(&self, n: usize) -> [f64; 2] {
        match self.act[n] {
            0 => [1.0, 0.0],
            1 => [0.0, 1.0],
            _ => [0.5, 0.5],
        }
    }

    fn next(&self, n: usize, a: usize, z: usize) -> usize {
        self.next[(n * 2 + a) * self.n_obs + z]
    }
}

/// The exact value of `c` on `m` for `shape`: the chain on (state, node,
/// monitor), its bottom SCCs, a dense solve for reaching accepting ones.
fn value(m: &Pomdp, shape: &Shape, c: &Small) -> f64 {
    let p_of = |s: usize| m.labels.state["p"].contains(&(s as u32));
    let q_of = |s: usize| m.labels.state["q"].contains(&(s as u32));
    let mut index = std::collections::HashMap::new();
    let mut states: Vec<(usize, usize, u8)> = Vec::new();
    let mut rows: Vec<Vec<(usize, f64)>> = Vec::new();
    let mut intern = |t: (usize, usize, u8), states: &mut Vec<_>| -> usize {
        *index.entry(t).or_insert_with(|| {
            states.push(t);
            states.len() - 1
        })
    };
    let mut init = Vec::new();
    for &(s, p) in &m.initial {
        let s = s as usize;
        let mon = (shape.step)(shape.start, p_of(s), q_of(s));
        init.push((intern((s, c.initial, mon), &mut states), p));
    }
    let mut next = 0;
    while next < states.len() {
        let (s, n, mon) = states[next];
        let mut row: Vec<(usize, f64)> = Vec::new();
        for (a, pa) in c.probs(n).into_iter().enumerate() {
            if pa == 0.0 {
                continue;
            }
            for (s2, pt) in m.transitions[a].row(s).iter() {
                let s2 = s2 as usize;
                let mon2 = (shape.step)(mon, p_of(s2), q_of(s2));
                for (z, po) in m.observation_probs[a].row(s2).iter() {
                    let t = intern((s2, c.next(n, a, z as usize), mon2), &mut states);
                    row.push((t, pa * pt * po));
                }
            }
        }
        rows.push(row);
        next += 1;
    }
    let n = states.len();
    // Reachability sets, by a search from every state.
    let reach: Vec<Vec<bool>> = (0..n)
        .map(|x| {
            let mut seen = vec![false; n];
            let mut stack = vec![x];
            seen[x] = true;
            while let Some(y) = stack.pop() {
                for &(t, _) in &rows[y] {
                    if !seen[t] {
                        seen[t] = true;
                        stack.push(t);
                    }
                }
            }
            seen
        })
        .collect();
    // x is in a BSCC iff everything it reaches reaches it back.
    let bottom: Vec<bool> = (0..n)
        .map(|x| (0..n).all(|y| !reach[x][y] || reach[y][x]))
        .collect();
    let mut good = vec![false; n];
    for x in 0..n {
        if bottom[x] {
            let members: Vec<(bool, bool, u8)> = (0..n)
                .filter(|&y| reach[x][y])
                .map(|y| (p_of(states[y].0), q_of(states[y].0), states[y].2))
                .collect();
            good[x] = (shape.accepts)(&members);
        }
    }
    // Transient states that reach a good BSCC: (I − P) x = b.
    let open: Vec<usize> = (0..n)
        .filter(|&x| !bottom[x] && (0..n).any(|y| reach[x][y] && good[y]))
        .collect();
    let pos: std::collections::HashMap<usize, usize> =
        open.iter().enumerate().map(|(i, &x)| (x, i)).collect();
    let k = open.len();
    let mut a = vec![vec![0.0f64; k + 1]; k];
    for (i, &x) in open.iter().enumerate() {
        a[i][i] += 1.0;
        for &(t, p) in &rows[x] {
            if good[t] {
                a[i][k] += p;
            } else if let Some(&j) = pos.get(&t) {
                a[i][j] -= p;
            }
        }
    }
    for col in 0..k {
        let piv = (col..k)
            .max_by(|&i, &j| a[i][col].abs().total_cmp(&a[j][col].abs()))
            .unwrap();
        a.swap(col, piv);
        let d = a[col][col];
        for x in &mut a[col][col..] {
            *x /= d;
        }
        let pivot = a[col].clone();
        for (i, row) in a.iter_mut().enumerate() {
            if i != col && row[col] != 0.0 {
                let f = row[col];
                for (x, &y) in row[col..].iter_mut().zip(&pivot[col..]) {
                    *x -= f * y;
                }
            }
        }
    }
    let v = |x: usize| -> f64 {
        if good[x] {
            1.0
        } else {
            pos.get(&x).map_or(0.0, |&i| a[i][k])
        }
    };
    init.iter().map(|&(x, p)| p * v(x)).sum()
}

/// The best value over the oracle's families: memoryless observation-based
/// (a node per last observation and one for the start) and two-node
/// controllers (next node per node, played action and observation).
fn brute_force(m: &Pomdp, shape: &Shape) -> f64 {
    let k = m.n_observations();
    let mut best = 0.0f64;
    // Memoryless observation-based: nodes 0..k (last observation), k the start.
    let nodes = k + 1;
    let mut next = vec![0usize; nodes * 2 * k];
    for n in 0..nodes {
        for a in 0..2 {
            for z in 0..k {
                next[(n * 2 + a) * k + z] = z;
            }
        }
    }
    let mut act = vec![0u8; nodes];
    loop {
        let c = Small {
            act: act.clone(),
            next: next.clone(),
            initial: k,
            n_obs: k,
        };
        best = best.max(value(m, shape, &c));
        if !bump(&mut act, 3) {
            break;
        }
    }
    // Two nodes.
    for a0 in 0..3u8 {
        for a1 in 0..3u8 {
            let played = |x: u8| -> Vec<usize> {
                match x {
                    0 => vec![0],
                    1 => vec![1],
                    _ => vec![0, 1],
                }
            };
            let mut holes: Vec<usize> = Vec::new();
            for (n, x) in [a0, a1].into_iter().enumerate() {
                for a in played(x) {
                    holes.extend((0..k).map(|z| (n * 2 + a) * k + z));
                }
            }
            let mut digits = vec![0u8; holes.len()];
            loop {
                let mut next = vec![0usize; 2 * 2 * k];
                for (&h, &d) in holes.iter().zip(&digits) {
                    next[h] = d as usize;
                }
                let c = Small {
                    act: vec![a0, a1],
                    next,
                    initial: 0,
                    n_obs: k,
                };
                best = best.max(value(m, shape, &c));
                if !bump(&mut digits, 2) {
                    break;
                }
            }
        }
    }
    best
}

fn bump(d: &mut [u8], radix: u8) -> bool {
    for x in d.iter_mut() {
        *x += 1;
        if *x < radix {
            return true;
        }
        *x = 0;
    }
    false
}

/// Checks `cases` random cases; returns (cases, reached, above the oracle).
fn campaign(seed: u64, cases: usize, max_obs: usize, verbose: bool) -> (usize, usize, usize) {
    let mut rng = StdRng::seed_from_u64(seed);
    let shapes = shapes();
    let config = CheckConfig {
        precision: 1e-6,
        timeout: None,
        max_backups: Some(3_000),
        ..CheckConfig::default()
    };
    let (mut reached, mut above) = (0, 0);
    for case in 0..cases {
        let n = rng.random_range(3..=6);
        let k = rng.random_range(1..=max_obs.min(n));
        let m = random_pomdp(&mut rng, n, k);
        let shape = shapes[case % shapes.len()];
        let best = brute_force(&m, &shape);
        let c = pipeline::check_full(&m, shape.text, &config).expect("checks");
        let r = &c.report;
        assert!(
            best <= r.upper + 1e-9,
            "case {case} {}: a controller achieves {best} above the upper bound {} ({}); model {m:?}",
            shape.text,
            r.upper,
            r.upper_source
        );
        assert!(r.lower <= r.upper + 1e-12, "case {case}: {r:?}");
        if r.lower >= best - 1e-6 {
            reached += 1;
        } else if verbose {
            println!(
                "case {case} {}: lower {} ({}) below the brute force's {best}; upper {} ({})",
                shape.text, r.lower, r.lower_source, r.upper, r.upper_source
            );
        }
        if r.lower > best + 1e-6 {
            above += 1;
        }
    }
    (cases, reached, above)
}

#[test]
fn the_lower_bound_reaches_the_best_small_controller() {
    let (cases, reached, _) = campaign(24, 200, 2, true);
    assert!(
        reached * 1000 >= cases * 995,
        "the lower bound reached the brute force on {reached} of {cases} cases"
    );
}

#[test]
#[ignore = "2,000 cases: run in release with --ignored --nocapture"]
fn two_thousand_cases() {
    let start = std::time::Instant::now();
    let (cases, reached, above) = campaign(2024, 2000, 3, true);
    println!(
        "{reached} of {cases} cases reach the brute force within 1e-6 ({:.2} %); {above} above it; {:.1} s",
        100.0 * reached as f64 / cases as f64,
        start.elapsed().as_secs_f64()
    );
    assert!(reached * 1000 >= cases * 995);
}
