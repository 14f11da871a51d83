//! `pomcheck convert`: load a model (spec or file, with labels and `--const`)
//! and write it as JSON, `.pomdp` or an explicit one-module PRISM program
//! (`.prism`, `.pm`), chosen by the output's extension.

use super::common::ModelArgs;
use super::CliResult;
use crate::model::{cassandra, json};

/// Arguments of `pomcheck convert`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// The model.
    #[command(flatten)]
    pub model: ModelArgs,
    /// The output file: `.json`, `.pomdp` (`.pomdp` has no labels: they go
    /// to `OUT.labels.json` beside it; terminal states are dropped) or
    /// `.prism`/`.pm` (explicit PRISM: one module, states `s`, observations
    /// `o`; it reads back with the same states, choices and labels).
    #[arg(short = 'o', long = "output", value_name = "OUT")]
    pub output: String,
}

/// Runs `pomcheck convert`.
pub fn run(args: Args) -> CliResult {
    let m = args.model.load()?;
    let out = &args.output;
    let text = if out.ends_with(".prism") || out.ends_with(".pm") {
        explicit(&args.model, &m)?
    } else if out.ends_with(".json") {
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
        return Err(format!("`{out}`: output must end in .json, .pomdp, .prism or .pm").into());
    };
    std::fs::write(out, text).map_err(|e| format!("cannot write `{out}`: {e}"))?;
    Ok(())
}

/// The explicit PRISM text of the model: for PRISM and DRN files with the
/// choices each state enables (read again with `--const`), else with every
/// action enabled everywhere.
fn explicit(args: &ModelArgs, m: &crate::model::Pomdp) -> Result<String, super::CliError> {
    let path = &args.model;
    let lower = path.to_ascii_lowercase();
    if [".prism", ".pm", ".drn"].iter().any(|e| lower.ends_with(e)) {
        let text =
            std::fs::read_to_string(path).map_err(|e| format!("cannot read `{path}`: {e}"))?;
        let pm = crate::model::load::load_prism(path, &text, &args.load_config()?)?;
        // The labels of `--label`/`--labels` are on `m`; the choices on `pm`.
        Ok(crate::model::prism::explicit_program(
            m,
            Some(&pm.enabled),
            &pm.rewards,
            path,
        ))
    } else {
        Ok(crate::model::prism::explicit_program(m, None, &[], path))
    }
}
