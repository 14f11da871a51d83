//! The `pomcheck` command-line interface: argument parsing and printing.
//!
//! Each subcommand lives in its own module with its `Args` struct and a `run`
//! function; this module only dispatches. Only `cli` and `wasm` know JSON
//! files and the terminal.

use clap::{Parser, Subcommand};

pub mod bench;
pub mod check;
pub mod common;
pub mod convert;
pub mod evaluate;
pub mod figure;
pub mod info;
pub mod mdp;
pub mod product;
pub mod progress;
pub mod simulate;
pub mod solve;
pub mod table;
pub mod translate;

/// The error a subcommand reports: printed as `error: …`, exit status 1.
pub type CliError = Box<dyn std::error::Error + Send + Sync>;

/// What a subcommand returns.
pub type CliResult = Result<(), CliError>;

/// Quantitative LTL model checking for POMDPs (after Bouton, Tumova and
/// Kochenderfer, AAAI 2020).
#[derive(Debug, Parser)]
#[command(name = "pomcheck", version, about, long_about = None)]
pub struct Cli {
    /// The subcommand to run.
    #[command(subcommand)]
    pub command: Command,
}

/// The subcommands, ordered as the pipeline runs.
#[derive(Debug, Subcommand)]
pub enum Command {
    /// Translate an LTL formula to a deterministic Rabin automaton.
    Translate(translate::Args),
    /// Print a model's sizes, labels and validation verdict.
    Info(info::Args),
    /// Convert a model between formats.
    Convert(convert::Args),
    /// Build the product POMDP and write the reachability problem.
    Product(product::Args),
    /// Sound bounds on the fully observable MDP value of a formula.
    Mdp(mdp::Args),
    /// Solve a discounted reward POMDP.
    Solve(solve::Args),
    /// Model check a formula on a POMDP: certified bounds on Pr^max(b0 ⊨ φ).
    Check(check::Args),
    /// Run the computed policy and estimate its satisfaction probability.
    Simulate(simulate::Args),
    /// The certified probability that a given policy (controller) satisfies φ.
    Evaluate(evaluate::Args),
    /// Reproduce the paper's Table 1.
    Table(table::Args),
    /// Reproduce the data of the paper's figures.
    Figure(figure::Args),
    /// Run every model with a property in a folder.
    Bench(bench::Args),
}

/// Parses the command line, runs the subcommand and returns the exit status.
pub fn main() -> i32 {
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Translate(a) => translate::run(a),
        Command::Info(a) => info::run(a),
        Command::Convert(a) => convert::run(a),
        Command::Product(a) => product::run(a),
        Command::Mdp(a) => mdp::run(a),
        Command::Solve(a) => solve::run(a),
        Command::Check(a) => check::run(a),
        Command::Simulate(a) => simulate::run(a),
        Command::Evaluate(a) => evaluate::run(a),
        Command::Table(a) => table::run(a),
        Command::Figure(a) => figure::run(a),
        Command::Bench(a) => bench::run(a),
    };
    match result {
        Ok(()) => 0,
        Err(e) => {
            eprintln!("error: {e}");
            1
        }
    }
}
