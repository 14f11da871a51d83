//! `pomcheck translate`.

use super::CliResult;

/// Arguments of `pomcheck translate`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Positional inputs.
    pub inputs: Vec<String>,
}

/// Runs `pomcheck translate`.
pub fn run(_args: Args) -> CliResult {
    Err("`pomcheck translate` is not implemented yet".into())
}
