//! `pomcheck convert`.

use super::CliResult;

/// Arguments of `pomcheck convert`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Positional inputs.
    pub inputs: Vec<String>,
}

/// Runs `pomcheck convert`.
pub fn run(_args: Args) -> CliResult {
    Err("`pomcheck convert` is not implemented yet".into())
}
