//! `pomcheck info`.

use super::CliResult;

/// Arguments of `pomcheck info`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Positional inputs.
    pub inputs: Vec<String>,
}

/// Runs `pomcheck info`.
pub fn run(_args: Args) -> CliResult {
    Err("`pomcheck info` is not implemented yet".into())
}
