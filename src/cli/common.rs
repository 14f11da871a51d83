//! Options shared by several subcommands (model loading, labels).
//!
//! [`ModelArgs`] is flattened into every subcommand that reads a model:
//! a positional spec or path, `--labels FILE` and repeatable
//! `--label NAME=state,…`. [`ModelArgs::load`] loads, applies the labels,
//! validates and prints warnings to stderr.

use crate::model::labels::{self, LabelSpec};
use crate::model::load::{load_model_with, LoadConfig};
use crate::model::{validate, Pomdp};

use super::CliError;

/// Where the model comes from, and extra labels for it.
#[derive(Clone, Debug, clap::Args)]
pub struct ModelArgs {
    /// A built-in spec (gridworld:10, rocksample:5:3, drone:5:unrestricted…)
    /// or a model file (.pomdp, .json).
    pub model: String,
    /// A JSON label sidecar:
    /// {"state": {"goal": ["s3", 4]}, "state_action": {"p": [["s1", "act"]]}}.
    #[arg(long = "labels", value_name = "FILE")]
    pub labels: Option<String>,
    /// A state label NAME=state,state,… (names or indices); repeatable.
    #[arg(long = "label", value_name = "NAME=STATES")]
    pub label: Vec<String>,
}

impl ModelArgs {
    /// The label specs of `--labels` and `--label`, in that order.
    pub fn label_specs(&self) -> Result<Vec<LabelSpec>, CliError> {
        let mut specs = Vec::new();
        if let Some(path) = &self.labels {
            let text = std::fs::read_to_string(path)
                .map_err(|e| format!("cannot read labels file `{path}`: {e}"))?;
            specs.push(labels::parse_sidecar(&text).map_err(|e| format!("{path}: {e}"))?);
        }
        for flag in &self.label {
            specs.push(labels::parse_flag(flag)?);
        }
        Ok(specs)
    }

    /// Loads the model, applies the labels, validates it and prints the
    /// warnings to stderr.
    pub fn load(&self) -> Result<Pomdp, CliError> {
        let loaded = load_model_with(&self.model, &LoadConfig::default())?;
        if loaded.renormalised_rows > 0 {
            eprintln!(
                "warning: {}: rescaled {} rows summing within 1e-5 of 1 to sum to 1",
                self.model, loaded.renormalised_rows
            );
        }
        let mut m = loaded.pomdp;
        for spec in self.label_specs()? {
            labels::apply(&mut m, &spec)?;
        }
        let warnings = validate(&m).map_err(|e| format!("{}: invalid model: {e}", self.model))?;
        for w in warnings {
            eprintln!("warning: {}: {w}", self.model);
        }
        Ok(m)
    }
}

/// `--props FILE` and `--property NAME`: PRISM/Storm properties
/// (`Pmax=? [ φ ]`) wherever a formula is accepted.
#[derive(Clone, Debug, Default, clap::Args)]
pub struct PropsArgs {
    /// A PRISM/Storm properties file: `Pmax=? [ φ ]`, one a line, `//`
    /// comments, optional `"name":` prefixes.
    #[arg(long = "props", value_name = "FILE")]
    pub props: Option<String>,
    /// Which property of `--props` (its name or 1-based index); all if
    /// absent.
    #[arg(long = "property", value_name = "NAME", requires = "props")]
    pub property: Option<String>,
}

pub use crate::props::Query;

impl PropsArgs {
    /// The formulas to check: `formula` (Spot syntax) when given, else the
    /// properties of `--props`, through [`crate::props::queries`](fn@crate::props::queries) (the code
    /// the web page and `bench` run too): it adds the labels the properties
    /// need to `pomdp` and conjoins `G !"__disabled"` when the model has the
    /// sink for disabled actions. `model` is the model's spec or path:
    /// PRISM and DRN files are read again for their variables.
    pub fn queries(
        &self,
        formula: Option<&str>,
        model: &str,
        pomdp: &mut Pomdp,
    ) -> Result<Vec<Query>, CliError> {
        use crate::props::{self, Variables};
        match (formula, &self.props) {
            (Some(_), Some(_)) => Err("give either a formula or --props, not both".into()),
            (None, None) => Err("no formula: give one, or --props FILE".into()),
            (Some(f), None) => Ok(vec![props::formula_query(f, pomdp)]),
            (None, Some(file)) => {
                let text = std::fs::read_to_string(file)
                    .map_err(|e| format!("cannot read `{file}`: {e}"))?;
                let lower = model.to_ascii_lowercase();
                let prism = if lower.ends_with(".prism") || lower.ends_with(".pm") {
                    let t = std::fs::read_to_string(model)?;
                    Some(crate::model::prism::parse(&t).map_err(|e| format!("{model}: {e}"))?)
                } else if lower.ends_with(".drn") {
                    let t = std::fs::read_to_string(model)?;
                    Some(crate::model::drn::parse(&t).map_err(|e| format!("{model}: {e}"))?)
                } else {
                    None
                };
                let vars = prism.as_ref().map(Variables::of_prism).unwrap_or_default();
                props::queries(&text, pomdp, vars, self.property.as_deref())
                    .map_err(|e| format!("{file}: {e}").into())
            }
        }
    }
}
