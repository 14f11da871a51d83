//! `pomcheck table`.

use super::CliResult;

/// Arguments of `pomcheck table`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Positional inputs.
    pub inputs: Vec<String>,
}

/// Runs `pomcheck table`.
pub fn run(_args: Args) -> CliResult {
    Err("`pomcheck table` is not implemented yet".into())
}
