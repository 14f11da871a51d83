//! `pomcheck convert`: load a model (spec or file, with labels) and write it
//! as JSON or `.pomdp`, chosen by the output's extension.

use super::common::ModelArgs;
use super::CliResult;
use crate::model::{cassandra, json};

/// Arguments of `pomcheck convert`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// The model.
    #[command(flatten)]
    pub model: ModelArgs,
    /// The output file: `.json` or `.pomdp` (labels and terminal states are
    /// not part of the `.pomdp` format and are dropped there).
    #[arg(short = 'o', long = "output", value_name = "OUT")]
    pub output: String,
}

/// Runs `pomcheck convert`.
pub fn run(args: Args) -> CliResult {
    let m = args.model.load()?;
    let out = &args.output;
    let text = if out.ends_with(".json") {
        json::write(&m)
    } else if out.ends_with(".pomdp") {
        if !m.labels.names().is_empty() {
            eprintln!(
                "warning: `.pomdp` has no labels; they are dropped (`-o FILE.json` keeps them)"
            );
        }
        cassandra::write(&m)
    } else {
        return Err(format!("`{out}`: output must end in .json or .pomdp").into());
    };
    std::fs::write(out, text).map_err(|e| format!("cannot write `{out}`: {e}"))?;
    Ok(())
}
