//! `pomcheck solve`: bounds on the optimal value of a discounted reward
//! POMDP (the classic benchmarks), like the original SARSOP's `pomdpsol`.
//!
//! Loads the model (`ModelArgs`), runs the chosen solver until the precision,
//! the timeout or a stall, and prints the certified interval at `b0` as text
//! or JSON; `--policy-out` writes the lower-bound α-vectors in the original
//! `.policy` XML. Reachability problems (discount 1) need sound state upper
//! bounds, which only `pomcheck check` builds: here they are an error.

use std::sync::Arc;

use serde::Serialize;
use web_time::Instant;

use super::common::ModelArgs;
use super::CliResult;
use crate::solver::{self, policy_xml, SolverConfig, SolverKind, StateBounds};

/// Arguments of `pomcheck solve`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// The model.
    #[command(flatten)]
    pub model: ModelArgs,
    /// Stop when upper − lower ≤ EPS at the initial belief (0: run to the
    /// timeout).
    #[arg(long, value_name = "EPS", default_value_t = 1e-3)]
    pub precision: f64,
    /// Stop after this many seconds (initialisation included).
    #[arg(long, value_name = "S")]
    pub timeout: Option<f64>,
    /// The solver: sarsop, qmdp, fib, pbvi, lovejoy:M.
    #[arg(long, value_name = "S", default_value = "sarsop")]
    pub solver: String,
    /// Write the lower-bound policy as the original SARSOP's `.policy` XML.
    #[arg(long, value_name = "FILE")]
    pub policy_out: Option<String>,
    /// Print JSON instead of text.
    #[arg(long)]
    pub json: bool,
}

/// What `solve --json` prints.
#[derive(Serialize)]
struct Report {
    model: String,
    solver: String,
    states: usize,
    actions: usize,
    observations: usize,
    discount: f64,
    precision: f64,
    lower: f64,
    upper: f64,
    gap: f64,
    alpha_vectors: usize,
    belief_points: usize,
    backups: u64,
    load_seconds: f64,
    solve_seconds: f64,
    stop: String,
    converged: bool,
}

/// Runs `pomcheck solve`.
pub fn run(args: Args) -> CliResult {
    let kind: SolverKind = args.solver.parse()?;
    let t0 = Instant::now();
    let pomdp = args.model.load()?;
    let load_seconds = t0.elapsed().as_secs_f64();
    let config = SolverConfig {
        precision: args.precision,
        timeout: args.timeout,
        ..SolverConfig::default()
    };
    let pomdp = Arc::new(pomdp);
    let solution = solver::solve(kind, pomdp.clone(), StateBounds::default(), config)
        .map_err(|e| format!("{}: {e}", args.model.model))?;
    let p = &solution.progress;
    if let Some(path) = &args.policy_out {
        let xml = policy_xml::write_with_model(&solution.policy, &args.model.model);
        std::fs::write(path, xml).map_err(|e| format!("cannot write policy `{path}`: {e}"))?;
    }
    let stop = p.stop.map_or("running", |s| s.name()).to_string();
    let report = Report {
        model: args.model.model.clone(),
        solver: kind.to_string(),
        states: pomdp.n_states(),
        actions: pomdp.n_actions(),
        observations: pomdp.n_observations(),
        discount: pomdp.discount,
        precision: args.precision,
        lower: p.lower,
        upper: p.upper,
        gap: p.gap(),
        alpha_vectors: p.alpha_vectors,
        belief_points: p.belief_points,
        backups: p.backups,
        load_seconds,
        solve_seconds: p.elapsed,
        converged: p.stop == Some(solver::StopReason::Converged),
        stop,
    };
    if args.json {
        println!("{}", serde_json::to_string_pretty(&report)?);
    } else {
        println!(
            "{}: |S| = {}, |A| = {}, |O| = {}, discount {}",
            report.model, report.states, report.actions, report.observations, report.discount
        );
        println!(
            "{}: value in [{}, {}] (gap {:.3e}, target {:.1e}), {}",
            report.solver, report.lower, report.upper, report.gap, report.precision, report.stop
        );
        println!(
            "{} α-vectors, {} beliefs, {} backups, load {:.2} s, solve {:.2} s",
            report.alpha_vectors,
            report.belief_points,
            report.backups,
            report.load_seconds,
            report.solve_seconds
        );
    }
    Ok(())
}
