//! `pomcheck product`: builds the product of a model and a formula's
//! automaton and writes the reachability POMDP (discount 1) as a `.pomdp`
//! file, so that any external solver can read it, or as JSON.
//!
//! With `-o FILE` the sizes go to stdout; without it the POMDP goes to stdout
//! and the sizes to stderr, so the output can be piped.

use std::io::Write;

use super::common::ModelArgs;
use super::CliResult;
use crate::graph::IntervalConfig;
use crate::ltl;
use crate::model::{cassandra, json};
use crate::product::{reduce, ProductConfig, ReachabilityProblem};

/// The output formats.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum Format {
    /// Cassandra's `.pomdp` text format (labels are dropped).
    Pomdp,
    /// Pomcheck's JSON model format (labels kept).
    Json,
}

/// Options shared by `product` and `mdp`: limits and precision.
#[derive(Clone, Debug, clap::Args)]
pub struct ProductOptions {
    /// Refuse products with more reachable states than this.
    #[arg(long, value_name = "N", default_value_t = ProductConfig::default().max_states)]
    pub max_states: usize,
    /// Stop the MDP interval iteration when upper − lower is at most this.
    #[arg(long, value_name = "EPS", default_value_t = IntervalConfig::default().epsilon)]
    pub epsilon: f64,
}

impl ProductOptions {
    /// The product configuration these options describe.
    pub fn config(&self) -> ProductConfig {
        let mut config = ProductConfig {
            max_states: self.max_states,
            ..ProductConfig::default()
        };
        config.interval.epsilon = self.epsilon;
        config
    }
}

/// Arguments of `pomcheck product`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// The model.
    #[command(flatten)]
    pub model: ModelArgs,
    /// The LTL formula, in Spot's syntax (e.g. `!C U A & !C U B`).
    pub formula: String,
    /// The output format.
    #[arg(long, value_enum, default_value_t = Format::Pomdp)]
    pub format: Format,
    /// Write the reachability POMDP here instead of stdout.
    #[arg(short = 'o', long = "output", value_name = "FILE")]
    pub output: Option<String>,
    /// Limits and precision.
    #[command(flatten)]
    pub options: ProductOptions,
}

/// Parses the formula and reduces the model to its reachability problem.
pub fn load_problem(
    model: &ModelArgs,
    formula: &str,
    options: &ProductOptions,
) -> Result<ReachabilityProblem, super::CliError> {
    let f = ltl::parse(formula).map_err(|e| e.render(formula))?;
    let m = model.load()?;
    Ok(reduce(&m, &f, &options.config()).map_err(|e| format!("{}: {e}", model.model))?)
}

/// The size and timing lines shared by `product` and `mdp`.
pub fn summary_lines(p: &ReachabilityProblem) -> Vec<String> {
    let s = &p.stats;
    let mut lines = Vec::new();
    if s.shortcut {
        lines.push("pure reachability: no automaton product".to_string());
    }
    lines.push(format!("automaton states: {}", s.automaton_states));
    lines.push(format!("product states: {}", s.product_states));
    lines.push(format!("MECs: {}", s.mecs));
    lines.push(format!("success states: {}", s.success_states));
    lines.push(format!("Prob0 states: {}", s.prob0));
    lines.push(format!("Prob1 states: {}", s.prob1));
    lines.push(format!(
        "reachability POMDP: {} states (with done), {} actions, {} observations",
        p.pomdp.n_states(),
        p.pomdp.n_actions(),
        p.pomdp.n_observations()
    ));
    lines.push(format!(
        "seconds: automaton {:.4}, product {:.4}, MEC {:.4}, MDP values {:.4}",
        s.automaton_seconds, s.product_seconds, s.mec_seconds, s.mdp_seconds
    ));
    lines
}

/// Runs `pomcheck product`.
pub fn run(args: Args) -> CliResult {
    let p = load_problem(&args.model, &args.formula, &args.options)?;
    let text = match args.format {
        Format::Pomdp => cassandra::write(&p.pomdp),
        Format::Json => json::write(&p.pomdp),
    };
    let lines = summary_lines(&p);
    match &args.output {
        Some(path) => {
            std::fs::write(path, text).map_err(|e| format!("cannot write `{path}`: {e}"))?;
            for l in &lines {
                println!("{l}");
            }
            println!("wrote {path}");
        }
        None => {
            std::io::stdout().write_all(text.as_bytes())?;
            for l in &lines {
                eprintln!("{l}");
            }
        }
    }
    Ok(())
}
