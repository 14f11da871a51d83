//! `pomcheck bench`.

use super::CliResult;

/// Arguments of `pomcheck bench`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Positional inputs.
    pub inputs: Vec<String>,
}

/// Runs `pomcheck bench`.
pub fn run(_args: Args) -> CliResult {
    Err("`pomcheck bench` is not implemented yet".into())
}
