//! `pomcheck figure precision|mc`: the data behind the paper's Figures 1
//! and 2 (Bouton, Tumova and Kochenderfer, AAAI 2020), as aligned columns.
//!
//! - `precision`: on the 3×3 grid world (`gridworld:3`, layout A (3,3),
//!   B (1,3), C (2,2): the paper does not record its own) with
//!   `!C U A & !C U B`: the gap `upper − lower` at `b0` against time and
//!   against belief points for SARSOP at several target precisions, Lovejoy's
//!   grid at m = 1…8, QMDP and FIB, each within a budget (a row that hit
//!   it says so). As in the paper, "precision" is `UB −` the best SARSOP
//!   lower bound. A second table gives, per resolution, the grid's own
//!   candidates at `b0` (interpolation, backup) beside FIB's, since the
//!   certified Lovejoy bound is their minimum. The product is built once.
//! - `mc`: the running Monte Carlo estimate of the SARSOP policy on the
//!   10×10 grid world with the same formula, every 100 episodes up to
//!   10,000, beside the certified bounds.

use std::sync::Arc;
use std::time::Duration;

use web_time::Instant;

use super::CliResult;
use crate::model::load::load_model;
use crate::pipeline::{self, CheckConfig};
use crate::policy::{monte_carlo, SimulationConfig};
use crate::product::ProductConfig;
use crate::solver::lovejoy::{Lovejoy, RootParts};
use crate::solver::{self, SolverConfig, SolverError, SolverKind, StateBounds};

/// Which figure.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum Which {
    /// Figure 1: precision against time and belief points.
    Precision,
    /// Figure 2: Monte Carlo estimate against episodes.
    Mc,
}

/// Arguments of `pomcheck figure`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// The figure.
    #[arg(value_enum)]
    pub which: Which,
    /// Solver seconds per run (initialisation and, for Lovejoy, the grid
    /// construction included).
    #[arg(long, value_name = "SECONDS", default_value_t = 60.0)]
    pub budget: f64,
    /// Episodes for `mc`.
    #[arg(long, default_value_t = 10_000)]
    pub episodes: usize,
    /// Seed for `mc`.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// The largest Lovejoy resolution for `precision` (runs m = 1…this).
    #[arg(long, value_name = "M", default_value_t = 8)]
    pub max_resolution: u32,
    /// The smallest Lovejoy resolution for `precision`.
    #[arg(long, value_name = "M", default_value_t = 1)]
    pub min_resolution: u32,
    /// Run only the Lovejoy rows of `precision` (no SARSOP reference: the
    /// precision column is then empty).
    #[arg(long)]
    pub lovejoy_only: bool,
    /// The largest Lovejoy grid for `precision`, in points (about 4 KB each
    /// on this model): a larger grid is refused and its row says so.
    #[arg(long, value_name = "POINTS", default_value_t = 1_000_000)]
    pub max_grid_points: usize,
}

const PHI1: &str = "!C U A & !C U B";

/// One row of the precision table.
struct Row {
    name: String,
    target: String,
    lower: f64,
    upper: f64,
    beliefs: usize,
    alphas: usize,
    seconds: f64,
    stop: String,
}

fn print_row(r: &Row, reference: Option<f64>) {
    let precision = reference.map_or("-".into(), |x| format!("{:.3e}", r.upper - x));
    println!(
        "{:<12} {:>7} {:>10.6} {:>10.6} {:>10.3e} {:>10} {:>8} {:>5} {:>9.3}  {}",
        r.name,
        r.target,
        r.lower,
        r.upper,
        r.upper - r.lower,
        precision,
        r.beliefs,
        r.alphas,
        r.seconds,
        r.stop
    );
}

/// What one Lovejoy run found: its row and the grid's own candidates.
struct GridRun {
    row: Row,
    parts: RootParts,
    complete: bool,
}

/// Runs Lovejoy at resolution `m` directly (not through the pipeline) so
/// that the grid's own bound at `b0` can be reported beside the certified
/// one, which is its minimum with FIB.
fn lovejoy_run(prepared: &pipeline::Prepared, m: u32, args: &Args) -> Result<GridRun, SolverError> {
    let problem = &prepared.problem;
    let bounds = StateBounds {
        upper: Some(problem.state_upper.clone()),
        lower: Some(problem.state_lower.clone()),
    };
    let config = SolverConfig {
        precision: 1e-9,
        timeout: Some(args.budget),
        max_grid_points: args.max_grid_points,
        ..SolverConfig::default()
    };
    let start = Instant::now();
    let mut s = Lovejoy::new(Arc::new(problem.pomdp.clone()), bounds, config, m)?;
    let p = solver::run_to_end(&mut s, Duration::from_millis(250));
    let complete = s.complete();
    let mut stop = p.stop.map_or("running", |r| r.name()).to_string();
    if !complete {
        stop.push_str(" (grid construction cut)");
    }
    Ok(GridRun {
        row: Row {
            name: format!("lovejoy:{m}"),
            target: "-".into(),
            lower: p.lower.max(0.0),
            upper: p.upper.min(1.0),
            beliefs: p.belief_points,
            alphas: p.alpha_vectors,
            seconds: start.elapsed().as_secs_f64(),
            stop,
        },
        parts: s.parts(),
        complete,
    })
}

fn pipeline_row(
    prepared: &pipeline::Prepared,
    name: &str,
    kind: SolverKind,
    target: f64,
    budget: f64,
) -> Result<Row, String> {
    let config = CheckConfig {
        solver: kind,
        precision: target,
        timeout: Some(budget),
        ..CheckConfig::default()
    };
    let c = pipeline::solve_prepared(prepared.clone(), &config).map_err(|e| e.to_string())?;
    let r = c.report;
    Ok(Row {
        name: name.into(),
        target: if kind == SolverKind::Sarsop {
            format!("{target:.0e}")
        } else {
            "-".into()
        },
        lower: r.lower,
        upper: r.upper,
        beliefs: r.belief_points,
        alphas: r.alpha_vectors,
        seconds: r.solve_seconds,
        stop: r.stop.into(),
    })
}

fn precision(args: &Args) -> CliResult {
    let m = load_model("gridworld:3")?;
    let prepared = pipeline::prepare(&m, PHI1, &ProductConfig::default())?;
    println!(
        "Figure 1 data: gridworld:3, {PHI1}, {} problem states, budget {} s per run",
        prepared.problem.pomdp.n_states(),
        args.budget
    );
    // SARSOP first: its best certified lower bound is the reference that
    // the paper's "precision" is measured from (upper − reference).
    let mut rows: Vec<Result<Row, String>> = Vec::new();
    let targets: &[f64] = if args.lovejoy_only {
        &[]
    } else {
        &[1e-1, 5e-2, 2e-2, 1e-2, 5e-3, 1e-3, 1e-4]
    };
    for &target in targets {
        rows.push(pipeline_row(
            &prepared,
            "sarsop",
            SolverKind::Sarsop,
            target,
            args.budget,
        ));
    }
    let mut grids = Vec::new();
    for r in args.min_resolution.max(1)..=args.max_resolution {
        let start = Instant::now();
        match lovejoy_run(&prepared, r, args) {
            Ok(g) => {
                grids.push((r, Ok((g.parts.clone(), g.complete))));
                rows.push(Ok(g.row));
            }
            Err(e) => {
                let e = format!("{e}, after {:.1} s", start.elapsed().as_secs_f64());
                rows.push(Err(format!("lovejoy:{r:<4} {e}")));
                grids.push((r, Err(e)));
            }
        }
    }
    if !args.lovejoy_only {
        for (name, kind) in [("qmdp", SolverKind::Qmdp), ("fib", SolverKind::Fib)] {
            rows.push(pipeline_row(&prepared, name, kind, 1e-9, args.budget));
        }
    }
    let reference = rows
        .iter()
        .flatten()
        .filter(|r| r.name == "sarsop")
        .map(|r| r.lower)
        .reduce(f64::max);
    match reference {
        Some(x) => println!("precision = UB − {x:.6} (the best SARSOP lower bound below)"),
        None => println!("precision: no SARSOP run, no reference"),
    }
    println!(
        "{:<12} {:>7} {:>10} {:>10} {:>10} {:>10} {:>8} {:>5} {:>9}  stop",
        "method", "target", "LB", "UB", "gap", "precision", "beliefs", "|Γ|", "time s"
    );
    for r in &rows {
        match r {
            Ok(r) => print_row(r, reference),
            Err(e) => println!("{e}"),
        }
    }
    println!();
    println!("Lovejoy's grid at b0 (UB above = min(interpolation, backup, fib)):");
    println!(
        "{:>3} {:>13} {:>13} {:>10} {:>10} {:>10} {:>9} {:>7} {:>9} {:>8}",
        "m",
        "interpolation",
        "backup",
        "fib",
        "interp−fib",
        "backup−fib",
        "improved",
        "sweeps",
        "complete",
        "build s"
    );
    for (r, g) in &grids {
        match g {
            Ok((p, complete)) => println!(
                "{:>3} {:>13.6} {:>13.6} {:>10.6} {:>10.2e} {:>10.2e} {:>9} {:>7} {:>9} {:>8.2}",
                r,
                p.interpolation,
                p.backup,
                p.fib,
                p.interpolation - p.fib,
                p.backup - p.fib,
                p.improved,
                p.sweeps,
                complete,
                p.build_seconds
            ),
            Err(e) => println!("{r:>3} {e}"),
        }
    }
    Ok(())
}

fn mc(args: &Args) -> CliResult {
    let m = load_model("gridworld:10")?;
    let config = CheckConfig {
        precision: 1e-2,
        timeout: Some(args.budget),
        ..CheckConfig::default()
    };
    let c = pipeline::check_full(&m, PHI1, &config)?;
    let r = &c.report;
    let sim = SimulationConfig {
        max_steps: 100_000,
        seed: args.seed,
        record: false,
    };
    let mcr = monte_carlo(&c.prepared.problem, &c.policy, args.episodes, 100, &sim);
    println!(
        "Figure 2 data: gridworld:10, {PHI1}, bounds [{:.6}, {:.6}] ({}), seed {}, max {} steps",
        r.lower,
        r.upper,
        if r.converged { "converged" } else { "budget" },
        args.seed,
        sim.max_steps
    );
    println!("{:>9} {:>9}", "episodes", "estimate");
    for (n, e) in &mcr.curve {
        println!("{n:>9} {e:>9.5}");
    }
    println!(
        "final {:.5}, 95% Wilson CI [{:.5}, {:.5}], {} truncated",
        mcr.estimate, mcr.ci_low, mcr.ci_high, mcr.truncated
    );
    Ok(())
}

/// Runs `pomcheck figure`.
pub fn run(args: Args) -> CliResult {
    match args.which {
        Which::Precision => precision(&args),
        Which::Mc => mc(&args),
    }
}
