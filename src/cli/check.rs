//! `pomcheck check`.

use super::CliResult;

/// Arguments of `pomcheck check`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Positional inputs.
    pub inputs: Vec<String>,
}

/// Runs `pomcheck check`.
pub fn run(_args: Args) -> CliResult {
    Err("`pomcheck check` is not implemented yet".into())
}
