//! `pomcheck simulate`.

use super::CliResult;

/// Arguments of `pomcheck simulate`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Positional inputs.
    pub inputs: Vec<String>,
}

/// Runs `pomcheck simulate`.
pub fn run(_args: Args) -> CliResult {
    Err("`pomcheck simulate` is not implemented yet".into())
}
