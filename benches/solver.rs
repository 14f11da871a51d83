//! Benchmark: SARSOP on the classic models against the original SARSOP's
//! figures (`/work/shared/reference/sarsop.md`, measured on this machine).
//!
//! Run: `cargo bench --bench solver [-- MODEL_SUBSTRING…]`, with
//! `POMCHECK_BENCH_CPU=S` the CPU-second budget of rows the original ran to
//! its 60 s timeout (default 60). Times are CPU seconds of this process
//! (`/proc/self/stat`), like the original's own clock, so a loaded machine
//! does not distort them; bound initialisation is included, parsing is not.
//!
//! Columns: our CPU time to the original's precision (converged rows) or to
//! bounds at least as tight as the original's final ones (`t≤orig`, timeout
//! rows; `-` if never within the budget), our bounds at the end, and whether
//! our interval is consistent with the original's (it contains the
//! original's lower bound, or lies above it: a tighter certified lower bound;
//! and its lower bound is below the original's upper bound).

use std::sync::Arc;
use std::time::Duration;

use pomcheck::model::load::load_model;
use pomcheck::solver::{self, SolverConfig, SolverKind, StateBounds, StopReason};

struct Row {
    model: &'static str,
    precision: f64,
    converged: bool,
    cpu: f64,
    lb: f64,
    ub: f64,
}

const ORIGINAL: &[Row] = &[
    Row {
        model: "Tiger",
        precision: 1e-3,
        converged: true,
        cpu: 0.01,
        lb: 19.3711,
        ub: 19.3721,
    },
    Row {
        model: "RockSample_4_4",
        precision: 1e-1,
        converged: true,
        cpu: 0.17,
        lb: 17.9245,
        ub: 18.0189,
    },
    Row {
        model: "RockSample_4_4",
        precision: 1e-3,
        converged: true,
        cpu: 0.23,
        lb: 17.9245,
        ub: 17.9245,
    },
    Row {
        model: "RockSample_5_5",
        precision: 1e-3,
        converged: false,
        cpu: 61.7,
        lb: 19.2369,
        ub: 20.4208,
    },
    Row {
        model: "Hallway",
        precision: 1e-3,
        converged: false,
        cpu: 60.1,
        lb: 0.993562,
        ub: 1.2064,
    },
    Row {
        model: "Hallway2",
        precision: 1e-3,
        converged: false,
        cpu: 60.5,
        lb: 0.354404,
        ub: 0.904452,
    },
    Row {
        model: "TagAvoid",
        precision: 1e-3,
        converged: false,
        cpu: 60.5,
        lb: -6.20107,
        ub: -1.92486,
    },
    Row {
        model: "RockSample_7_8",
        precision: 1e-3,
        converged: false,
        cpu: 64.5,
        lb: 20.352,
        ub: 25.4382,
    },
];

/// User + system CPU seconds of this process.
fn cpu_seconds() -> f64 {
    let stat = std::fs::read_to_string("/proc/self/stat").unwrap_or_default();
    let after = stat.rsplit(')').next().unwrap_or("");
    let f: Vec<&str> = after.split_whitespace().collect();
    let ticks = |i: usize| f.get(i).and_then(|x| x.parse::<f64>().ok()).unwrap_or(0.0);
    // Fields 14 and 15 (utime, stime), counted from 1 before the name.
    (ticks(11) + ticks(12)) / 100.0
}

fn bench_dir() -> String {
    let local = concat!(env!("CARGO_MANIFEST_DIR"), "/../shared/benchmarks");
    if std::path::Path::new(local).exists() {
        local.to_string()
    } else {
        "/work/shared/benchmarks".to_string()
    }
}

fn main() {
    let filters: Vec<String> = std::env::args()
        .skip(1)
        .filter(|a| !a.starts_with('-'))
        .collect();
    let budget: f64 = std::env::var("POMCHECK_BENCH_CPU")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(60.0);
    println!(
        "command: POMCHECK_BENCH_CPU={budget} cargo bench --bench solver {}",
        filters.join(" ")
    );
    println!(
        "| model | P | our CPU s | t≤orig s | LB | UB | #α | beliefs | backups | orig CPU s | orig LB | orig UB | consistent |"
    );
    println!("|---|---|---|---|---|---|---|---|---|---|---|---|---|");
    for row in ORIGINAL {
        if !filters.is_empty() && !filters.iter().any(|f| row.model.contains(f.as_str())) {
            continue;
        }
        let path = format!("{}/{}.pomdp", bench_dir(), row.model);
        let pomdp = match load_model(&path) {
            Ok(p) => Arc::new(p),
            Err(e) => {
                println!("| {} | skipped: {e} |", row.model);
                continue;
            }
        };
        let config = SolverConfig {
            precision: row.precision,
            timeout: None,
            ..SolverConfig::default()
        };
        let start = cpu_seconds();
        let mut s = solver::create(SolverKind::Sarsop, pomdp, StateBounds::default(), config)
            .expect("solver builds");
        let mut matched: Option<f64> = None;
        let p = loop {
            let p = s.step(Duration::from_millis(50));
            let used = cpu_seconds() - start;
            if matched.is_none()
                && p.lower >= row.lb - 5e-5 * row.lb.abs().max(1.0)
                && p.upper <= row.ub
            {
                matched = Some(used);
            }
            if p.stop.is_some() || (!row.converged && used >= budget) || used >= budget.max(600.0) {
                break p;
            }
        };
        let used = cpu_seconds() - start;
        let consistent = p.lower <= row.ub
            && (p.lower <= row.lb + 5e-5 * row.lb.abs().max(1.0) || !row.converged)
            && p.upper >= row.lb - 1e-4;
        println!(
            "| {} | {:.0e} | {:.2} | {} | {:.6} | {:.6} | {} | {} | {} | {} | {} | {} | {} |",
            row.model,
            row.precision,
            used,
            matched.map_or("-".to_string(), |t| format!("{t:.2}")),
            p.lower,
            p.upper,
            p.alpha_vectors,
            p.belief_points,
            p.backups,
            row.cpu,
            row.lb,
            row.ub,
            if consistent { "yes" } else { "NO" },
        );
        if row.converged && p.stop != Some(StopReason::Converged) {
            println!("|   | did not converge: {:?} |", p.stop);
        }
    }
}
