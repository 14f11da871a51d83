//! `pomcheck table`: the paper's Table 1 (Bouton, Tumova and Kochenderfer,
//! AAAI 2020), recomputed row by row through [`crate::pipeline::check()`].
//!
//! Each row runs at the paper's precision (1e-2 for the grid world and the
//! drone, 1e-3 for RockSample) with `--budget` seconds for the solver; a row
//! that does not close its gap in that time is marked `budget`. Our columns
//! (discount 1 unless `--discount`) stand beside the paper's LB and ε, which
//! were computed at discount 0.999 and so are expected to be lower than a
//! discount-1 value. Peak memory per row is the process's `VmHWM` from
//! `/proc/self/status`, reset before each row through `/proc/self/clear_refs`
//! (Linux only; `-` elsewhere).

use super::{CliError, CliResult};
use crate::model::load::load_model;
use crate::pipeline::{self, CheckConfig, CheckReport};

/// Arguments of `pomcheck table`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Seconds the solver may spend on each row.
    #[arg(long, value_name = "SECONDS", default_value_t = 60.0)]
    pub budget: f64,
    /// Solve every row at this discount (the paper's setting is 0.999).
    #[arg(long, value_name = "GAMMA")]
    pub discount: Option<f64>,
    /// Only the rows whose domain name contains this text.
    #[arg(long, value_name = "TEXT")]
    pub only: Option<String>,
}

/// One row of Table 1.
#[derive(Clone, Debug, PartialEq)]
pub struct Row {
    /// The domain as the paper names it.
    pub domain: &'static str,
    /// The built-in model spec.
    pub spec: &'static str,
    /// The formula.
    pub formula: &'static str,
    /// The paper's precision for the row.
    pub precision: f64,
    /// The paper's lower bound.
    pub paper_lb: f64,
    /// The paper's ε.
    pub paper_eps: f64,
    /// The paper's time in seconds.
    pub paper_seconds: f64,
}

/// The rows of Table 1, in the paper's order.
pub fn rows() -> Vec<Row> {
    let r = |domain, spec, formula, precision, paper_lb, paper_eps, paper_seconds| Row {
        domain,
        spec,
        formula,
        precision,
        paper_lb,
        paper_eps,
        paper_seconds,
    };
    let (phi1, phi2, phi3) = ("G !bad", "F good & F exit", "F good & F exit & G !bad");
    vec![
        r(
            "grid [10,10] φ1",
            "gridworld:10",
            "!C U A & !C U B",
            1e-2,
            0.904,
            9.9e-3,
            207.2,
        ),
        r(
            "grid [10,10] φ2",
            "gridworld:10",
            "G !C",
            1e-2,
            0.0099,
            0.0,
            0.4,
        ),
        r("drone [5,5]", "drone:5", "!det U b", 1e-2, 0.96, 9e-3, 95.5),
        r(
            "drone [5,5] (U)",
            "drone:5:unrestricted",
            "!det U b",
            1e-2,
            0.94,
            8e-3,
            78.3,
        ),
        r(
            "drone [7,7] (U)",
            "drone:7:unrestricted",
            "!det U b",
            1e-2,
            0.94,
            1.9e-2,
            12587.5,
        ),
        r(
            "rock [4,4] φ1",
            "rocksample:4:2",
            phi1,
            1e-3,
            1.0,
            0.0,
            0.02,
        ),
        r(
            "rock [4,4] φ2",
            "rocksample:4:2",
            phi2,
            1e-3,
            0.749,
            9.2e-5,
            0.3,
        ),
        r(
            "rock [4,4] φ3",
            "rocksample:4:2",
            phi3,
            1e-3,
            0.744,
            2e-4,
            0.4,
        ),
        r(
            "rock [5,5] φ1",
            "rocksample:5:3",
            phi1,
            1e-3,
            1.0,
            0.0,
            0.11,
        ),
        r(
            "rock [5,5] φ2",
            "rocksample:5:3",
            phi2,
            1e-3,
            0.879,
            2.8e-4,
            0.5,
        ),
        r(
            "rock [5,5] φ3",
            "rocksample:5:3",
            phi3,
            1e-3,
            0.865,
            9e-4,
            0.8,
        ),
        r(
            "rock [7,7] φ1",
            "rocksample:7:8",
            phi1,
            1e-3,
            1.0,
            0.0,
            13.4,
        ),
        r(
            "rock [7,7] φ2",
            "rocksample:7:8",
            phi2,
            1e-3,
            0.990,
            9e-4,
            77.5,
        ),
        r(
            "rock [7,7] φ3",
            "rocksample:7:8",
            phi3,
            1e-3,
            0.979,
            9e-4,
            87.2,
        ),
    ]
}

/// Resets the process's peak resident set size (Linux `clear_refs` 5).
fn reset_peak_memory() {
    let _ = std::fs::write("/proc/self/clear_refs", "5");
}

/// The process's peak resident set size in MiB (`VmHWM`), if known.
pub fn peak_memory_mib() -> Option<f64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = status.lines().find(|l| l.starts_with("VmHWM:"))?;
    let kib: f64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kib / 1024.0)
}

/// Runs one row with `budget` solver seconds.
pub fn run_row(
    row: &Row,
    budget: f64,
    discount: Option<f64>,
) -> Result<(String, CheckReport), CliError> {
    let m = load_model(row.spec)?;
    let sizes = format!("{}/{}/{}", m.n_states(), m.n_actions(), m.n_observations());
    let config = CheckConfig {
        precision: row.precision,
        timeout: Some(budget),
        discount,
        ..CheckConfig::default()
    };
    let report = pipeline::check(&m, row.formula, &config)?;
    Ok((sizes, report))
}

/// Runs `pomcheck table`.
pub fn run(args: Args) -> CliResult {
    if args.budget.is_nan() || args.budget < 0.0 {
        return Err(format!(
            "budget {} is not a non-negative number of seconds",
            args.budget
        )
        .into());
    }
    let setting = match args.discount {
        Some(g) => format!("discount {g} (discounted success value, the paper's setting)"),
        None => "discount 1 (Pr^max)".to_string(),
    };
    println!(
        "Table 1, {setting}, solver budget {} s per row",
        args.budget
    );
    println!(
        "{:<17} {:>13} {:>9} {:>9} {:>9} {:>7} {:>7} {:>8} {:>8} {:>8} | {:>7} {:>7} {:>8}",
        "domain",
        "|S|/|A|/|O|",
        "LB",
        "UB",
        "ε",
        "|Γ|",
        "beliefs",
        "MEC s",
        "time s",
        "peak MiB",
        "ppr LB",
        "ppr ε",
        "ppr s"
    );
    for row in rows() {
        if let Some(only) = &args.only {
            if !row.domain.contains(only.as_str()) && !row.spec.contains(only.as_str()) {
                continue;
            }
        }
        reset_peak_memory();
        match run_row(&row, args.budget, args.discount) {
            Ok((sizes, r)) => {
                let mark = match (r.converged, r.stop) {
                    (true, _) => String::new(),
                    (false, "timeout") => " budget".to_string(),
                    (false, why) => format!(" {why}"),
                };
                let peak = peak_memory_mib().map_or("-".to_string(), |m| format!("{m:.0}"));
                println!(
                    "{:<17} {:>13} {:>9.4} {:>9.4} {:>9.1e} {:>7} {:>7} {:>8.2} {:>8.2} {:>8} | {:>7} {:>7.1e} {:>8}{mark}",
                    row.domain,
                    sizes,
                    r.lower,
                    r.upper,
                    r.gap,
                    r.alpha_vectors,
                    r.belief_points,
                    r.mec_seconds,
                    r.total_seconds,
                    peak,
                    row.paper_lb,
                    row.paper_eps,
                    row.paper_seconds
                );
            }
            Err(e) => println!("{:<17} error: {e}", row.domain),
        }
    }
    println!("`budget`: the gap did not close to the row's precision within the budget; `stalled`: the solver stopped before the budget without closing it; the bounds are certified either way.");
    Ok(())
}
