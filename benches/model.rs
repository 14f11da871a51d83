//! Benchmark: parsing and exploring a PRISM program (drone `N=8,R=2`, about
//! 13,000 states, from `../shared/benchmarks/prism-src`), parse time of every
//! classic `.pomdp` file, JSON parse time of the shipped models, and
//! generation time of every built-in domain.
//!
//! Run with `cargo bench --bench model`. Prints a table (median and minimum
//! over repeated runs, in milliseconds) and the command that made it. The
//! PRISM row runs first and also reports the process's peak resident memory
//! (`getrusage`) before and after: the growth is what one parse + explore of
//! the program needs at its peak (the first sample) on top of the start-up.

use std::path::PathBuf;

use pomcheck::model::load::{builtin_specs, load_model};
use pomcheck::model::{cassandra, json};
use web_time::Instant;

fn benchmarks_dir() -> PathBuf {
    let local = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../shared/benchmarks");
    if local.is_dir() {
        local
    } else {
        PathBuf::from("/work/shared/benchmarks")
    }
}

/// Median and minimum wall time in ms of `f` over enough runs to take ~1 s
/// (at least 3, at most 50).
fn time<T>(mut f: impl FnMut() -> T) -> (f64, f64, usize) {
    let mut samples = Vec::new();
    let start = Instant::now();
    while samples.len() < 3 || (samples.len() < 50 && start.elapsed().as_secs_f64() < 1.0) {
        let t = Instant::now();
        std::hint::black_box(f());
        samples.push(t.elapsed().as_secs_f64() * 1e3);
    }
    samples.sort_by(f64::total_cmp);
    (samples[samples.len() / 2], samples[0], samples.len())
}

/// The process's peak resident set size in KiB (0 where unknown).
fn peak_rss_kib() -> u64 {
    #[cfg(unix)]
    {
        // Linux's high-water mark of the resident set (no `unsafe` libc call).
        if let Ok(s) = std::fs::read_to_string("/proc/self/status") {
            for line in s.lines() {
                if let Some(v) = line.strip_prefix("VmHWM:") {
                    return v.trim().trim_end_matches("kB").trim().parse().unwrap_or(0);
                }
            }
        }
    }
    0
}

/// Parse + explore of drone `N=8,R=2`: time, and peak memory growth.
fn prism_row() {
    let path = benchmarks_dir().join("prism-src/drone/drone.prism");
    let Ok(text) = std::fs::read_to_string(&path) else {
        println!(
            "| parse+explore PRISM | {} missing | | | | |",
            path.display()
        );
        return;
    };
    let config = pomcheck::model::prism::PrismConfig {
        constants: pomcheck::model::prism::parse_constants("N=8,R=2").expect("constants"),
        ..pomcheck::model::prism::PrismConfig::default()
    };
    let before = peak_rss_kib();
    let m = pomcheck::model::prism::parse_with(&text, &config).expect("drone parses");
    let after = peak_rss_kib();
    let c = m.counts.expect("counts");
    drop(m);
    let (med, min, n) =
        time(|| pomcheck::model::prism::parse_with(&text, &config).expect("parses"));
    println!(
        "| parse+explore PRISM | drone.prism N=8,R=2 (Storm: {} states, {} choices, {} transitions, {} observations) | {}/6/{} | {med:.2} | {min:.2} | {n} |",
        c.states,
        c.choices,
        c.transitions,
        c.observations,
        c.states + 1,
        c.observations + 1
    );
    println!(
        "| peak memory | drone.prism N=8,R=2, first parse | peak RSS {:.1} MiB before, {:.1} MiB after (+{:.1} MiB) | | | |",
        before as f64 / 1024.0,
        after as f64 / 1024.0,
        after.saturating_sub(before) as f64 / 1024.0
    );
}

fn main() {
    println!("command: cargo bench --bench model");
    println!();
    println!("| task | input | size (S/A/O) | median ms | min ms | runs |");
    println!("|---|---|---|---|---|---|");
    prism_row();
    let mut files: Vec<PathBuf> = std::fs::read_dir(benchmarks_dir())
        .map(|d| d.filter_map(|e| e.ok().map(|e| e.path())).collect())
        .unwrap_or_default();
    files.retain(|p| p.extension().is_some_and(|e| e == "pomdp"));
    files.sort();
    for path in files {
        let text = std::fs::read_to_string(&path).expect("readable benchmark");
        let m = cassandra::parse(&text).expect("benchmark parses");
        let (med, min, n) = time(|| cassandra::parse(&text).expect("parses"));
        println!(
            "| parse .pomdp | {} ({:.1} MB) | {}/{}/{} | {med:.2} | {min:.2} | {n} |",
            path.file_name().unwrap().to_string_lossy(),
            text.len() as f64 / 1e6,
            m.n_states(),
            m.n_actions(),
            m.n_observations()
        );
    }
    for spec in builtin_specs() {
        let (med, min, n) = time(|| load_model(&spec.spec).expect("generates"));
        println!(
            "| generate | {} | {}/{}/{} | {med:.2} | {min:.2} | {n} |",
            spec.spec, spec.states, spec.actions, spec.observations
        );
    }
    for spec in ["rocksample:5:3", "rocksample:7:8"] {
        let m = load_model(spec).expect("generates");
        let text = json::write(&m);
        let (med, min, n) = time(|| json::parse(&text).expect("parses"));
        println!(
            "| parse JSON | {spec} ({:.1} MB) | {}/{}/{} | {med:.2} | {min:.2} | {n} |",
            text.len() as f64 / 1e6,
            m.n_states(),
            m.n_actions(),
            m.n_observations()
        );
        let (med, min, n) = time(|| json::write(&m));
        println!(
            "| write JSON | {spec} | {}/{}/{} | {med:.2} | {min:.2} | {n} |",
            m.n_states(),
            m.n_actions(),
            m.n_observations()
        );
    }
}
