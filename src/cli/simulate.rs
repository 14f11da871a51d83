//! `pomcheck simulate`: solves like `check`, then runs the controller behind
//! the certified lower bound and estimates its satisfaction probability by
//! Monte Carlo, with a 95% Wilson interval.
//!
//! When the lower bound is the solver's plan on an exact proxy, episodes run
//! on the reachability problem ([`crate::policy::monte_carlo`]: reaching
//! success is satisfying φ). Otherwise the controller that achieved the lower
//! bound runs on the model itself ([`crate::policy::ControllerRunner`]), each
//! run judged by the bottom SCC of the controller's chain it enters. Episodes
//! still running at `--max-steps` count as not satisfied, so the estimate is
//! a lower estimate of the controller's value.

use serde_json::json;

use super::check::{run_check, SolveOptions};
use super::common::ModelArgs;
use super::common::PropsArgs;
use super::CliResult;
use crate::chain::{self, ChainConfig};
use crate::policy::{monte_carlo, ControllerRunner, SimulationConfig};

/// Arguments of `pomcheck simulate`.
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
    /// Solver options.
    #[command(flatten)]
    pub solve: SolveOptions,
    /// Episodes to run.
    #[arg(long, default_value_t = 1000)]
    pub episodes: usize,
    /// Seed of the simulation.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Steps after which an episode counts as not satisfied.
    #[arg(long, default_value_t = 100_000)]
    pub max_steps: usize,
    /// Print JSON.
    #[arg(long)]
    pub json: bool,
}

/// Runs `pomcheck simulate`.
pub fn run(args: Args) -> CliResult {
    let checked = run_check(
        &args.model,
        args.formula.as_deref(),
        &args.props,
        &args.solve,
    )?;
    let config = SimulationConfig {
        max_steps: args.max_steps,
        seed: args.seed,
        record: false,
    };
    let cert = &checked.certificate;
    let on_model = cert.chain_states > 0;
    let mc = match (&cert.controller, &checked.prepared.dra) {
        (Some(c), Some(dra)) if on_model => {
            let model = &checked.prepared.model;
            let chain = chain::build(model, dra, c, &ChainConfig::default())?;
            let runner = ControllerRunner::new(model, dra, c, &chain)
                .ok_or("the formula's propositions are not labels of the model")?;
            runner.monte_carlo(args.episodes, 0, &config)
        }
        _ => monte_carlo(
            &checked.prepared.problem,
            &checked.policy,
            args.episodes,
            0,
            &config,
        ),
    };
    let r = &checked.report;
    if args.json {
        let v = json!({
            "estimate": mc.estimate,
            "ci_low": mc.ci_low,
            "ci_high": mc.ci_high,
            "episodes": mc.episodes,
            "successes": mc.successes,
            "truncated": mc.truncated,
            "max_steps": args.max_steps,
            "seed": args.seed,
            "lower": r.lower,
            "upper": r.upper,
            "controller": r.lower_source,
        });
        println!("{}", serde_json::to_string_pretty(&v)?);
    } else {
        println!(
            "controller `{}`: estimate {:.4} (95% CI [{:.4}, {:.4}]) from {} of {} episodes, seed {}",
            r.lower_source, mc.estimate, mc.ci_low, mc.ci_high, mc.successes, mc.episodes, args.seed
        );
        println!(
            "{} episodes cut off at {} steps and counted as not satisfied",
            mc.truncated, args.max_steps
        );
        println!("bounds {:.6} ≤ Pr^max(b0 ⊨ φ) ≤ {:.6}", r.lower, r.upper);
    }
    Ok(())
}
