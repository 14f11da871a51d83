//! `pomcheck info`: a model's sizes, labels, discount, non-zeros and
//! validation verdict, as text or JSON.

use std::collections::BTreeMap;

use serde::Serialize;

use super::common::ModelArgs;
use super::CliResult;
use crate::model::labels;
use crate::model::load::load_model_with;
use crate::model::{validate, Pomdp};

/// Arguments of `pomcheck info`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// The model.
    #[command(flatten)]
    pub model: ModelArgs,
    /// Print JSON instead of text.
    #[arg(long)]
    pub json: bool,
}

/// What `info --json` prints.
#[derive(Serialize)]
struct Info {
    model: String,
    states: usize,
    actions: usize,
    observations: usize,
    discount: f64,
    /// Label → number of states (or state–action pairs) where it holds.
    labels: BTreeMap<String, usize>,
    transitions_nonzero: usize,
    observations_nonzero: usize,
    initial_support: usize,
    terminal: usize,
    valid: bool,
    error: Option<String>,
    warnings: Vec<String>,
    /// For PRISM and DRN files: the sizes as Storm counts them.
    #[serde(skip_serializing_if = "Option::is_none")]
    storm: Option<crate::model::prism::ChoiceCounts>,
    /// What the reader noticed (PRISM and DRN files).
    #[serde(skip_serializing_if = "Vec::is_empty")]
    notes: Vec<String>,
}

fn summary(name: &str, m: &Pomdp) -> Info {
    let verdict = validate(m);
    let mut labels = BTreeMap::new();
    for (k, v) in &m.labels.state {
        labels.insert(k.clone(), v.len());
    }
    for (k, v) in &m.labels.state_action {
        *labels.entry(k.clone()).or_default() += v.len();
    }
    Info {
        model: name.to_string(),
        states: m.n_states(),
        actions: m.n_actions(),
        observations: m.n_observations(),
        discount: m.discount,
        labels,
        transitions_nonzero: m.transitions_nonzero(),
        observations_nonzero: m.observation_probs.iter().map(|o| o.nnz()).sum(),
        initial_support: m.initial.len(),
        terminal: m.terminal.len(),
        valid: verdict.is_ok(),
        error: verdict.as_ref().err().map(ToString::to_string),
        warnings: verdict
            .map(|w| w.iter().map(ToString::to_string).collect())
            .unwrap_or_default(),
        storm: None,
        notes: Vec::new(),
    }
}

/// Runs `pomcheck info`.
pub fn run(args: Args) -> CliResult {
    // Load without refusing invalid models: the verdict is part of the report.
    let loaded = load_model_with(&args.model.model, &args.model.load_config()?)?;
    let mut m = loaded.pomdp;
    for spec in args.model.label_specs()? {
        labels::apply(&mut m, &spec)?;
    }
    let mut info = summary(&args.model.model, &m);
    info.storm = loaded.counts;
    info.notes = loaded.warnings.clone();
    if args.json {
        println!("{}", serde_json::to_string_pretty(&info)?);
        return Ok(());
    }
    println!("model         {}", info.model);
    println!(
        "sizes         {} states, {} actions, {} observations",
        info.states, info.actions, info.observations
    );
    if let Some(c) = &info.storm {
        println!(
            "as Storm      {} states, {} choices, {} transitions, {} observations (without the {} sink; a row per enabled choice)",
            c.states,
            c.choices,
            c.transitions,
            c.observations,
            crate::model::prism::DISABLED_LABEL
        );
    }
    println!("discount      {}", info.discount);
    println!(
        "non-zeros     {} transitions, {} observations",
        info.transitions_nonzero, info.observations_nonzero
    );
    println!(
        "initial       {} states in the support; {} terminal states",
        info.initial_support, info.terminal
    );
    if info.labels.is_empty() {
        println!("labels        none");
    }
    for (k, n) in &info.labels {
        let kind = if m.labels.state_action.contains_key(k) {
            "state–action pairs"
        } else {
            "states"
        };
        println!("label         {k}: {n} {kind}");
    }
    if loaded.renormalised_rows > 0 {
        println!(
            "renormalised  {} rows summing within 1e-5 of 1",
            loaded.renormalised_rows
        );
    }
    match &info.error {
        None => println!("valid         yes"),
        Some(e) => println!("valid         no: {e}"),
    }
    for w in &info.warnings {
        println!("warning       {w}");
    }
    for n in &info.notes {
        println!("note          {n}");
    }
    if info.valid {
        Ok(())
    } else {
        Err("the model is invalid".into())
    }
}
