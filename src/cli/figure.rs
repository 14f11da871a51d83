//! `pomcheck figure precision|mc`: the data behind the paper's Figures 1
//! and 2 (Bouton, Tumova and Kochenderfer, AAAI 2020), as aligned columns.
//!
//! - `precision`: on the 3×3 grid world (`gridworld:3`, layout A (3,3),
//!   B (1,3), C (2,2): the paper does not record its own) with
//!   `!C U A & !C U B`: the gap `upper − lower` at `b0` against time and
//!   against belief points for SARSOP at several target precisions, Lovejoy's
//!   grid at m = 1…8, QMDP and FIB. The formula's product is built once.
//! - `mc`: the running Monte Carlo estimate of the SARSOP policy on the
//!   10×10 grid world with the same formula, every 100 episodes up to
//!   10,000, beside the certified bounds.

use super::CliResult;
use crate::model::load::load_model;
use crate::pipeline::{self, CheckConfig};
use crate::policy::{monte_carlo, SimulationConfig};
use crate::product::ProductConfig;
use crate::solver::SolverKind;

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
    /// Solver seconds per run.
    #[arg(long, value_name = "SECONDS", default_value_t = 60.0)]
    pub budget: f64,
    /// Episodes for `mc`.
    #[arg(long, default_value_t = 10_000)]
    pub episodes: usize,
    /// Seed for `mc`.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
}

const PHI1: &str = "!C U A & !C U B";

fn precision(args: &Args) -> CliResult {
    let m = load_model("gridworld:3")?;
    let prepared = pipeline::prepare(&m, PHI1, &ProductConfig::default())?;
    println!(
        "Figure 1 data: gridworld:3, {PHI1}, budget {} s per run",
        args.budget
    );
    println!(
        "{:<12} {:>9} {:>10} {:>10} {:>10} {:>8} {:>8} {:>9}",
        "method", "target", "LB", "UB", "gap", "beliefs", "|Γ|", "time s"
    );
    let mut runs: Vec<(String, SolverKind, f64)> = Vec::new();
    for target in [1e-1, 5e-2, 2e-2, 1e-2, 5e-3, 1e-3, 1e-4] {
        runs.push(("sarsop".into(), SolverKind::Sarsop, target));
    }
    for m in 1..=8 {
        runs.push((
            format!("lovejoy:{m}"),
            SolverKind::Lovejoy { resolution: m },
            1e-9,
        ));
    }
    runs.push(("qmdp".into(), SolverKind::Qmdp, 1e-9));
    runs.push(("fib".into(), SolverKind::Fib, 1e-9));
    for (name, kind, target) in runs {
        let config = CheckConfig {
            solver: kind,
            precision: target,
            timeout: Some(args.budget),
            ..CheckConfig::default()
        };
        match pipeline::solve_prepared(prepared.clone(), &config) {
            Ok(c) => {
                let r = c.report;
                let t = if kind == SolverKind::Sarsop {
                    format!("{target:.0e}")
                } else {
                    "-".into()
                };
                println!(
                    "{:<12} {:>9} {:>10.6} {:>10.6} {:>10.3e} {:>8} {:>8} {:>9.3}",
                    name,
                    t,
                    r.lower,
                    r.upper,
                    r.gap,
                    r.belief_points,
                    r.alpha_vectors,
                    r.solve_seconds
                );
            }
            Err(e) => println!("{name:<12} error: {e}"),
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
