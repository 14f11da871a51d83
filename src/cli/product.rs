//! `pomcheck product`.

use super::CliResult;

/// Arguments of `pomcheck product`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Positional inputs.
    pub inputs: Vec<String>,
}

/// Runs `pomcheck product`.
pub fn run(_args: Args) -> CliResult {
    Err("`pomcheck product` is not implemented yet".into())
}
