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
    /// or a model file (.pomdp, .json, .prism/.pm, .drn).
    pub model: String,
    /// A JSON label sidecar:
    /// {"state": {"goal": ["s3", 4]}, "state_action": {"p": [["s1", "act"]]}}.
    #[arg(long = "labels", value_name = "FILE")]
    pub labels: Option<String>,
    /// A state label NAME=state,state,… (names or indices); repeatable.
    #[arg(long = "label", value_name = "NAME=STATES")]
    pub label: Vec<String>,
    /// Values of a PRISM program's undefined constants, NAME=VALUE,… (PRISM's
    /// -const, Storm's --constants); repeatable.
    #[arg(long = "const", value_name = "NAME=VALUE,…")]
    pub constants: Vec<String>,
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

    /// The `--const` values as `(name, value)` pairs.
    pub fn constants(&self) -> Result<Vec<(String, String)>, CliError> {
        let mut out: Vec<(String, String)> = Vec::new();
        for flag in &self.constants {
            for (name, value) in crate::model::prism::parse_constants(flag)
                .map_err(|e| format!("--const {flag}: {e}"))?
            {
                if out.iter().any(|(n, _)| *n == name) {
                    return Err(format!("--const: `{name}` is given twice").into());
                }
                out.push((name, value));
            }
        }
        Ok(out)
    }

    /// The loader configuration these options ask for.
    pub fn load_config(&self) -> Result<LoadConfig, CliError> {
        Ok(LoadConfig {
            constants: self.constants()?,
            ..LoadConfig::default()
        })
    }

    /// Loads the model, applies the labels, validates it and prints the
    /// warnings to stderr.
    pub fn load(&self) -> Result<Pomdp, CliError> {
        let loaded = load_model_with(&self.model, &self.load_config()?)?;
        for w in &loaded.warnings {
            eprintln!("warning: {}: {w}", self.model);
        }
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
/// (`Pmax=? [ φ ]`, `Pmin=? [ φ ]`) wherever a formula is accepted.
#[derive(Clone, Debug, Default, clap::Args)]
pub struct PropsArgs {
    /// A PRISM/Storm properties file: `Pmax=? [ φ ]` or `Pmin=? [ φ ]`,
    /// optional `"name":` prefixes, `const`/`formula`/`label` lines, `//`
    /// comments.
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
    /// properties of `--props`, through [`crate::props::queries_with`] (the
    /// code the web page and `bench` run too): it adds the labels the
    /// properties need to `pomdp` and conjoins `G !"__disabled"` when the
    /// model has the sink for disabled actions. A `Pmin` property comes back
    /// with [`Query::negated`] set (its formula is `¬φ`); properties Pomcheck
    /// does not compute (rewards, bounds) are skipped with a warning on
    /// stderr. PRISM and DRN files are read again (with `--const`) for their
    /// variables.
    pub fn queries(
        &self,
        formula: Option<&str>,
        model: &ModelArgs,
        pomdp: &mut Pomdp,
    ) -> Result<Vec<Query>, CliError> {
        use crate::props::{self, QueryOptions, Variables};
        match (formula, &self.props) {
            (Some(_), Some(_)) => Err("give either a formula or --props, not both".into()),
            (None, None) => Err("no formula: give one, or --props FILE".into()),
            (Some(f), None) => Ok(vec![props::formula_query(f, pomdp)]),
            (None, Some(file)) => {
                let text = std::fs::read_to_string(file)
                    .map_err(|e| format!("cannot read `{file}`: {e}"))?;
                let path = &model.model;
                let lower = path.to_ascii_lowercase();
                let config = model.load_config()?;
                let prism = if [".prism", ".pm", ".drn"].iter().any(|e| lower.ends_with(e)) {
                    let t = std::fs::read_to_string(path)
                        .map_err(|e| format!("cannot read `{path}`: {e}"))?;
                    Some(crate::model::load::load_prism(path, &t, &config)?)
                } else {
                    None
                };
                let vars = prism.as_ref().map(Variables::of_prism).unwrap_or_default();
                let scope = prism.as_ref().map(|m| &m.scope);
                let options = QueryOptions {
                    property: self.property.as_deref(),
                    constants: &config.constants,
                };
                let set = props::queries_with(&text, pomdp, vars, scope, &options)
                    .map_err(|e| format!("{file}: {e}"))?;
                for r in &set.refused {
                    eprintln!("warning: {file}: property {} skipped: {}", r.name, r.error);
                }
                Ok(set.queries)
            }
        }
    }
}
