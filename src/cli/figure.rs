//! `pomcheck figure`.

use super::CliResult;

/// Arguments of `pomcheck figure`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Positional inputs.
    pub inputs: Vec<String>,
}

/// Runs `pomcheck figure`.
pub fn run(_args: Args) -> CliResult {
    Err("`pomcheck figure` is not implemented yet".into())
}
