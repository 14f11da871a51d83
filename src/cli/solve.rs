//! `pomcheck solve`.

use super::CliResult;

/// Arguments of `pomcheck solve`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Positional inputs.
    pub inputs: Vec<String>,
}

/// Runs `pomcheck solve`.
pub fn run(_args: Args) -> CliResult {
    Err("`pomcheck solve` is not implemented yet".into())
}
