//! Benchmark: size and speed of the LTL → deterministic Rabin translation on
//! the paper's formulas and the 55 specification patterns of Dwyer, Avrunin
//! and Corbett (`../shared/reference/dac-patterns.ltl`). Prints a table
//! (states, edges, pairs, route, Büchi states, milliseconds: the median of
//! 5 runs), the summary against the targets, and the largest patterns.
//!
//! Run with `cargo bench --bench translate`.

use pomcheck::automaton::{translate_with_stats, view::AutomatonView, Config, Dra, Stats};
use pomcheck::ltl::{parse, random, Formula};
use rand::rngs::StdRng;
use rand::SeedableRng;
use std::path::PathBuf;
use web_time::Instant;

fn patterns_file() -> PathBuf {
    let local =
        PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../shared/reference/dac-patterns.ltl");
    if local.exists() {
        local
    } else {
        PathBuf::from("/work/shared/reference/dac-patterns.ltl")
    }
}

struct Row {
    name: String,
    formula: Formula,
    dra: Dra,
    stats: Stats,
    edges: usize,
    ms: f64,
}

fn measure(name: &str, text: &str) -> Row {
    let formula = parse(text).unwrap_or_else(|e| panic!("{}", e.render(text)));
    let config = Config::default();
    let mut times = Vec::new();
    let mut out = None;
    for _ in 0..5 {
        let t = Instant::now();
        let r = translate_with_stats(&formula, &config).expect("translates");
        times.push(t.elapsed().as_secs_f64() * 1e3);
        out = Some(r);
    }
    times.sort_by(|a, b| a.total_cmp(b));
    let (dra, stats) = out.expect("five runs");
    let edges = AutomatonView::of(&dra).edges.len();
    Row {
        name: name.to_string(),
        formula,
        dra,
        stats,
        edges,
        ms: times[2],
    }
}

fn print_table(rows: &[Row]) {
    println!(
        "{:<6} {:>6} {:>6} {:>5} {:<11} {:>6} {:>9}  formula",
        "name", "states", "edges", "pairs", "route", "buchi", "ms"
    );
    for r in rows {
        println!(
            "{:<6} {:>6} {:>6} {:>5} {:<11} {:>6} {:>9.3}  {}",
            r.name,
            r.dra.n_states,
            r.edges,
            r.dra.pairs.len(),
            r.stats.route,
            r.stats.buchi_states,
            r.ms,
            r.formula
        );
    }
}

fn main() {
    println!("command: cargo bench --bench translate");
    println!();
    println!("paper's formulas");
    let paper: Vec<Row> = [
        "G !C",
        "!C U A & !C U B",
        "F good & F exit & G !bad",
        "!det U b",
        "G !bad",
        "F good & F exit",
        "G F a",
        "F G a",
        "G(a -> F b)",
    ]
    .iter()
    .enumerate()
    .map(|(i, f)| measure(&format!("p{}", i + 1), f))
    .collect();
    print_table(&paper);

    let text = std::fs::read_to_string(patterns_file()).expect("dac-patterns.ltl");
    let dac: Vec<Row> = text
        .lines()
        .filter(|l| !l.trim().is_empty())
        .enumerate()
        .map(|(i, l)| measure(&format!("dac{}", i + 1), l))
        .collect();
    println!();
    println!("specification patterns (Dwyer, Avrunin, Corbett)");
    print_table(&dac);

    let mut sizes: Vec<usize> = dac.iter().map(|r| r.dra.n_states).collect();
    sizes.sort_unstable();
    let median = if sizes.len() % 2 == 1 {
        sizes[sizes.len() / 2] as f64
    } else {
        (sizes[sizes.len() / 2 - 1] + sizes[sizes.len() / 2]) as f64 / 2.0
    };
    let slowest = dac.iter().chain(&paper).map(|r| r.ms).fold(0.0, f64::max);
    let total: f64 = dac.iter().map(|r| r.ms).sum();
    println!();
    println!(
        "patterns: {} formulas, states median {median}, max {} (target: median < 6, max <= 30)",
        dac.len(),
        sizes.last().copied().unwrap_or(0)
    );
    for route in ["progression", "buchi", "co-buchi", "safra", "safra-neg"] {
        println!(
            "  route {route}: {} patterns",
            dac.iter().filter(|r| r.stats.route == route).count()
        );
    }
    println!("slowest translation: {slowest:.3} ms (target < 100 ms); all patterns: {total:.1} ms");

    // Random formulas of size up to 15 over 3 propositions (as in the
    // property test).
    let mut rng = StdRng::seed_from_u64(15);
    let config = random::Config {
        aps: vec!["a".into(), "b".into(), "c".into()],
        max_size: 15,
    };
    let mut times: Vec<(f64, Formula, usize)> = (0..2000)
        .map(|_| {
            let f = random::formula(&mut rng, &config);
            let t = Instant::now();
            let d = translate_with_stats(&f, &Config::default())
                .expect("translates")
                .0;
            (t.elapsed().as_secs_f64() * 1e3, f, d.n_states)
        })
        .collect();
    times.sort_by(|a, b| a.0.total_cmp(&b.0));
    let worst = times.last().expect("2000 formulas");
    let mut states: Vec<usize> = times.iter().map(|t| t.2).collect();
    states.sort_unstable();
    println!(
        "2000 random formulas of size <= 15: median {:.3} ms, p99 {:.3} ms, max {:.3} ms ({} states: {}); states median {}, max {}",
        times[1000].0,
        times[1980].0,
        worst.0,
        worst.2,
        worst.1,
        states[1000],
        states[1999]
    );

    println!();
    println!("largest patterns and what makes them large");
    let mut by_size: Vec<&Row> = dac.iter().collect();
    by_size.sort_by_key(|r| std::cmp::Reverse(r.dra.n_states));
    for r in by_size.iter().take(5) {
        println!(
            "{:<6} {:>3} states, {} propositions, route {}, {} Büchi states: {}",
            r.name,
            r.dra.n_states,
            r.dra.aps.len(),
            r.stats.route,
            r.stats.buchi_states,
            r.formula
        );
    }
}
