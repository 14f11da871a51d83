//! `pomcheck mdp`.

use super::CliResult;

/// Arguments of `pomcheck mdp`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Positional inputs.
    pub inputs: Vec<String>,
}

/// Runs `pomcheck mdp`.
pub fn run(_args: Args) -> CliResult {
    Err("`pomcheck mdp` is not implemented yet".into())
}
