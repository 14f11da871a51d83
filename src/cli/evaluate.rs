//! `pomcheck evaluate`: the certified probability that a given policy
//! satisfies φ, through [`crate::pipeline::evaluate`](fn@crate::pipeline::evaluate).
//!
//! The policy is a `pomcheck-fsc/1` controller (`docs/controller-format.md`),
//! Pomcheck's policy JSON (`check --policy-out`), or a SARSOP `.policy` over
//! the reachability problem `pomcheck product` writes. Human output: the
//! interval and the chain's size; `--json`: an object with `lower`, `upper`,
//! `kind`, `nodes`, `chain_states`, `chain_transitions`, `bsccs`,
//! `accepting_bsccs`, `seconds` (and the Monte Carlo estimate with
//! `--episodes N`).

use serde_json::json;

use super::common::{ModelArgs, PropsArgs};
use super::CliResult;
use crate::pipeline::{self, EvaluateConfig};
use crate::policy::{ControllerRunner, SimulationConfig};

/// Arguments of `pomcheck evaluate`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// The model.
    #[command(flatten)]
    pub model: ModelArgs,
    /// The LTL formula, in Spot's syntax; or give `--props FILE`.
    pub formula: Option<String>,
    /// PRISM/Storm properties instead of a formula (one: `--property NAME`).
    #[command(flatten)]
    pub props: PropsArgs,
    /// The policy file: pomcheck-fsc/1 JSON, Pomcheck policy JSON or SARSOP `.policy`.
    #[arg(long, value_name = "FILE")]
    pub policy: String,
    /// Also estimate the value by this many simulated episodes.
    #[arg(long, default_value_t = 0)]
    pub episodes: usize,
    /// Seed of the simulation.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Steps after which an episode counts as not satisfied.
    #[arg(long, default_value_t = 100_000)]
    pub max_steps: usize,
    /// Belief nodes explored for a greedy α-vector policy (then its fallback).
    #[arg(long, value_name = "N", default_value_t = 10_000)]
    pub max_beliefs: usize,
    /// Print JSON.
    #[arg(long)]
    pub json: bool,
}

/// Runs `pomcheck evaluate`.
pub fn run(args: Args) -> CliResult {
    let mut m = args.model.load()?;
    let mut queries = args
        .props
        .queries(args.formula.as_deref(), &args.model.model, &mut m)?;
    if queries.len() != 1 {
        return Err(format!(
            "{} properties: choose one with --property NAME",
            queries.len()
        )
        .into());
    }
    let query = queries.pop().expect("one");
    let text = std::fs::read_to_string(&args.policy)
        .map_err(|e| format!("cannot read `{}`: {e}", args.policy))?;
    let config = EvaluateConfig {
        max_beliefs: args.max_beliefs,
        ..EvaluateConfig::default()
    };
    let ev = pipeline::evaluate(&m, &query.ltl, &text, &config)?;
    let r = &ev.report;
    let mc = if args.episodes > 0 {
        let runner = ControllerRunner::new(&m, &ev.dra, &ev.controller, &ev.chain)
            .ok_or("the formula's propositions are not labels of the model")?;
        let sim = SimulationConfig {
            max_steps: args.max_steps,
            seed: args.seed,
            record: false,
        };
        Some(runner.monte_carlo(args.episodes, 0, &sim))
    } else {
        None
    };
    if args.json {
        let mut v = json!({
            "lower": r.lower,
            "upper": r.upper,
            "kind": r.kind.name(),
            "nodes": r.nodes,
            "chain_states": r.chain_states,
            "chain_transitions": r.chain_transitions,
            "bsccs": r.bsccs,
            "accepting_bsccs": r.accepting_bsccs,
            "automaton_states": r.automaton_states,
            "converged": r.converged,
            "exact": r.exact.map(|f| f.to_string()),
            "seconds": r.seconds,
            "formula": query.ltl,
        });
        if let Some(mc) = &mc {
            v["monte_carlo"] = json!({
                "estimate": mc.estimate,
                "ci_low": mc.ci_low,
                "ci_high": mc.ci_high,
                "episodes": mc.episodes,
                "successes": mc.successes,
                "truncated": mc.truncated,
                "seed": args.seed,
            });
        }
        println!("{}", serde_json::to_string_pretty(&v)?);
    } else {
        println!(
            "{:.9} ≤ Pr^C(b0 ⊨ φ) ≤ {:.9}   (controller: {} nodes, {})",
            r.lower,
            r.upper,
            r.nodes,
            r.kind.name()
        );
        if let Some(f) = r.exact {
            println!("exactly {f} (the model's probabilities read as the fractions they denote)");
        }
        println!(
            "Markov chain: {} states, {} transitions, {} bottom SCCs ({} accepting); automaton {} states; {:.3} s",
            r.chain_states, r.chain_transitions, r.bsccs, r.accepting_bsccs, r.automaton_states, r.seconds
        );
        if let Some(mc) = &mc {
            println!(
                "Monte Carlo: {:.4} (95% CI [{:.4}, {:.4}]) from {} of {} episodes, seed {}",
                mc.estimate, mc.ci_low, mc.ci_high, mc.successes, mc.episodes, args.seed
            );
        }
    }
    Ok(())
}
