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
    /// The output file: `.json` or `.pomdp` (`.pomdp` has no labels: they go
    /// to `OUT.labels.json` beside it; terminal states are dropped).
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
            // `.pomdp` has no labels: write them to a sidecar for `--labels`.
            let sidecar = format!("{}.labels.json", out.trim_end_matches(".pomdp"));
            std::fs::write(&sidecar, crate::model::prism::labels_sidecar(&m))
                .map_err(|e| format!("cannot write `{sidecar}`: {e}"))?;
            eprintln!("wrote the labels to `{sidecar}` (read them back with --labels)");
        }
        cassandra::write(&m)
    } else {
        return Err(format!("`{out}`: output must end in .json or .pomdp").into());
    };
    std::fs::write(out, text).map_err(|e| format!("cannot write `{out}`: {e}"))?;
    Ok(())
}
