//! `pomcheck mdp`: the sound interval of the fully observable MDP value of a
//! formula at the initial belief, `Σ_s b0(s) · V_MDP(s)`, an upper bound on
//! the POMDP value `Pr^max(b0 ⊨ φ)`.
//!
//! The bounds are printed in full precision (shortest round-trip form), so
//! the printed numbers are the proven bounds themselves, not roundings.

use serde::Serialize;

use super::common::ModelArgs;
use super::product::{load_problem, summary_lines, ProductOptions};
use super::CliResult;

/// Arguments of `pomcheck mdp`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// The model.
    #[command(flatten)]
    pub model: ModelArgs,
    /// The LTL formula, in Spot's syntax.
    pub formula: String,
    /// Print JSON instead of text.
    #[arg(long)]
    pub json: bool,
    /// Limits and precision.
    #[command(flatten)]
    pub options: ProductOptions,
}

/// What `mdp --json` prints.
#[derive(Serialize)]
struct Report {
    lower: f64,
    upper: f64,
    shortcut: bool,
    automaton_states: usize,
    product_states: usize,
    mecs: usize,
    success_states: usize,
    prob0: usize,
    prob1: usize,
    iterations: usize,
    converged: bool,
    automaton_seconds: f64,
    product_seconds: f64,
    mec_seconds: f64,
    mdp_seconds: f64,
}

/// Runs `pomcheck mdp`.
pub fn run(args: Args) -> CliResult {
    let p = load_problem(&args.model, &args.formula, &args.options)?;
    let (lower, upper) = p.mdp_value();
    let s = &p.stats;
    if args.json {
        let report = Report {
            lower,
            upper,
            shortcut: s.shortcut,
            automaton_states: s.automaton_states,
            product_states: s.product_states,
            mecs: s.mecs,
            success_states: s.success_states,
            prob0: s.prob0,
            prob1: s.prob1,
            iterations: s.mdp_iterations,
            converged: s.mdp_converged,
            automaton_seconds: s.automaton_seconds,
            product_seconds: s.product_seconds,
            mec_seconds: s.mec_seconds,
            mdp_seconds: s.mdp_seconds,
        };
        println!("{}", serde_json::to_string_pretty(&report)?);
        return Ok(());
    }
    println!("MDP value: [{lower}, {upper}]");
    println!(
        "interval iteration: {} sweeps, {}",
        s.mdp_iterations,
        if s.mdp_converged {
            "converged"
        } else {
            "not converged (bounds sound but wider)"
        }
    );
    for l in summary_lines(&p) {
        println!("{l}");
    }
    Ok(())
}
