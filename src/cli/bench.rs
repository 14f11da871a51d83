//! `pomcheck bench DIR`: run every model of a benchmark folder that has a
//! property next to it, one row each.
//!
//! A model is a `.prism`, `.pm`, `.drn` or `.pomdp` file (a `.pomdp` reads
//! `NAME.labels.json` beside it when present); its properties come from
//! `NAME.props`, else from `sketch.props` in its folder (the layout of the
//! published POMDP benchmark sets). `--const N=4,R=1` gives PRISM programs
//! their undefined constants (each model takes the names it declares). Each
//! property of the file gives a row: model, |S|, |A|, |O|, product states,
//! lower and upper bound, gap, seconds, converged, or the error that stopped
//! it (a property Pomcheck does not compute, such as a reward property, is
//! a row with its reason). For `Pmin=? [φ]` the bounds are on `Pmin`, made
//! from those on `Pmax(¬φ)` ([`crate::props::flip_bounds`]) and the row says
//! `negated`. A failing model is a row with its error, never an aborted run.
//! `--json` prints the rows as an array of objects with the keys `model`,
//! `states`, `actions`, `observations`, `product_states`, `lower`, `upper`,
//! `gap`, `seconds`, `converged`, `negated`, `error`.
//!
//! `--jobs N` checks N models at once, one thread each (a model's
//! properties stay on its thread, in order); the rows come out in the same
//! order, and with a work budget (`--max-backups`) they are the same rows as
//! with one job — each check is the same deterministic [`pipeline::Check`],
//! only its wall time changes. On a terminal a bar shows the models done and
//! the time left (`--quiet` hides it).

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Mutex;

use serde::Serialize;

use super::progress::Live;
use super::CliResult;
use crate::model::load::load_model;
use crate::model::prism::PrismModel;
use crate::model::{drn, labels, prism, validate, Pomdp};
use crate::pipeline::{self, CheckConfig};
use crate::props;

/// Arguments of `pomcheck bench`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// The folder to scan (recursively) for models with properties.
    pub dir: String,
    /// Time limit per property, in seconds.
    #[arg(long, default_value_t = 60.0)]
    pub timeout: f64,
    /// Stop when the gap between the bounds is at most this.
    #[arg(long, default_value_t = 1e-3)]
    pub precision: f64,
    /// Stop each check's solver after N backups: a budget of work, so the
    /// rows are the same on every machine and with any `--jobs`.
    #[arg(long, value_name = "N")]
    pub max_backups: Option<u64>,
    /// Check this many models at once (one thread each; default 1).
    #[arg(long, value_name = "N", default_value_t = 1)]
    pub jobs: usize,
    /// Print the rows as a JSON array instead of a table.
    #[arg(long)]
    pub json: bool,
    /// Show no progress bar on stderr (it is shown only on a terminal anyway).
    #[arg(long, short = 'q')]
    pub quiet: bool,
    /// Values for the PRISM programs' undefined constants, NAME=VALUE,…
    /// (each model takes the names it declares); repeatable.
    #[arg(long = "const", value_name = "NAME=VALUE,…")]
    pub constants: Vec<String>,
}

/// One row of the report.
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct Row {
    /// The model's path relative to DIR, with `#name` (or `#k`) when its
    /// property file has several properties.
    pub model: String,
    /// `|S|`, when the model was read.
    pub states: Option<usize>,
    /// `|A|`.
    pub actions: Option<usize>,
    /// `|O|`.
    pub observations: Option<usize>,
    /// Reachable product states, when the product was built.
    pub product_states: Option<usize>,
    /// The certified lower bound on `Pr^max`.
    pub lower: Option<f64>,
    /// The certified upper bound.
    pub upper: Option<f64>,
    /// `upper - lower`.
    pub gap: Option<f64>,
    /// Wall-clock seconds for this row.
    pub seconds: f64,
    /// Whether the gap reached the precision before the time limit.
    pub converged: bool,
    /// A `Pmin` property: the bounds are on `Pmin = 1 − Pmax(¬φ)`.
    pub negated: bool,
    /// Why the row has no bounds.
    pub error: Option<String>,
}

/// What checking one property produced.
#[derive(Clone, Debug, PartialEq)]
pub struct Outcome {
    /// Reachable product states.
    pub product_states: usize,
    /// Lower bound.
    pub lower: f64,
    /// Upper bound.
    pub upper: f64,
    /// Whether the precision was reached.
    pub converged: bool,
}

/// Why a check gave no bounds, and how far it got.
#[derive(Clone, Debug, PartialEq)]
pub struct CheckFailure {
    /// Reachable product states, if the product was built.
    pub product_states: Option<usize>,
    /// What went wrong.
    pub message: String,
}

impl From<String> for CheckFailure {
    fn from(message: String) -> CheckFailure {
        CheckFailure {
            product_states: None,
            message,
        }
    }
}

/// Limits of one check.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CheckLimits {
    /// Seconds.
    pub timeout: f64,
    /// Target gap.
    pub precision: f64,
    /// Backups (a work budget), if any.
    pub max_backups: Option<u64>,
}

/// Checks `ltl` on `pomdp` through [`crate::pipeline`] (the same code as
/// `pomcheck check`): SARSOP to the row's precision or timeout.
fn check(pomdp: &Pomdp, ltl: &str, limits: CheckLimits) -> Result<Outcome, CheckFailure> {
    let config = CheckConfig {
        precision: limits.precision,
        timeout: Some(limits.timeout),
        max_backups: limits.max_backups,
        ..CheckConfig::default()
    };
    let prepared = pipeline::prepare(pomdp, ltl, &config.product)
        .map_err(|e| CheckFailure::from(e.to_string()))?;
    let product_states = prepared.problem.stats.product_states;
    let report = pipeline::solve_prepared(prepared, &config)
        .map_err(|e| CheckFailure {
            product_states: Some(product_states),
            message: e.to_string(),
        })?
        .report;
    Ok(Outcome {
        product_states,
        lower: report.lower,
        upper: report.upper,
        converged: report.converged,
    })
}

/// Runs `pomcheck bench`.
pub fn run(args: Args) -> CliResult {
    let dir = Path::new(&args.dir);
    if !dir.is_dir() {
        return Err(format!("`{}` is not a folder", args.dir).into());
    }
    let limits = CheckLimits {
        timeout: args.timeout,
        precision: args.precision,
        max_backups: args.max_backups,
    };
    if args.jobs == 0 {
        return Err("--jobs must be at least 1".into());
    }
    let mut constants: Vec<(String, String)> = Vec::new();
    for flag in &args.constants {
        constants.extend(
            crate::model::prism::parse_constants(flag)
                .map_err(|e| format!("--const {flag}: {e}"))?,
        );
    }
    let models = discover(dir);
    let live = Live::bar(models.len() as u64, args.quiet);
    let done_rows = AtomicUsize::new(0);
    let on_model = |rows: &[Row]| {
        let n = done_rows.fetch_add(rows.len(), Ordering::Relaxed) + rows.len();
        live.message(format!("{n} rows"));
        live.inc();
    };
    let rows = run_models_with(
        dir, &models, limits, &constants, &check, args.jobs, &on_model,
    );
    live.finish();
    if args.json {
        println!("{}", serde_json::to_string_pretty(&rows)?);
    } else {
        print!("{}", table(&rows));
    }
    Ok(())
}

/// The models of `dir` that have properties, sorted by path, with their
/// property file.
pub fn discover(dir: &Path) -> Vec<(PathBuf, PathBuf)> {
    let mut files = Vec::new();
    walk(dir, &mut files);
    files.sort();
    let mut out = Vec::new();
    for f in files {
        let ext = f.extension().and_then(|e| e.to_str()).unwrap_or("");
        if !matches!(ext, "prism" | "pm" | "drn" | "pomdp") {
            continue;
        }
        let own = f.with_extension("props");
        let sketch = f.with_file_name("sketch.props");
        if own.is_file() {
            out.push((f, own));
        } else if sketch.is_file() {
            out.push((f, sketch));
        }
    }
    out
}

fn walk(dir: &Path, out: &mut Vec<PathBuf>) {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return;
    };
    for e in entries.flatten() {
        let p = e.path();
        if p.is_dir() {
            walk(&p, out);
        } else {
            out.push(p);
        }
    }
}

/// What checks one property: the pipeline in `bench`, a stand-in in tests.
pub type CheckFn = dyn Fn(&Pomdp, &str, CheckLimits) -> Result<Outcome, CheckFailure> + Sync;

/// Every row of `dir`, checking with `check` on one thread.
pub fn run_dir(dir: &Path, limits: CheckLimits, check: &CheckFn) -> Vec<Row> {
    run_dir_with(dir, limits, &[], check)
}

/// [`run_dir`] with values for the programs' undefined constants.
pub fn run_dir_with(
    dir: &Path,
    limits: CheckLimits,
    constants: &[(String, String)],
    check: &CheckFn,
) -> Vec<Row> {
    run_models_with(dir, &discover(dir), limits, constants, check, 1, &|_| {})
}

/// The rows of `models` (from [`discover`] on `dir`), `jobs` models at a time; `on_model` sees
/// each model's rows when they are done (in any order); the result is in the order of `models`.
pub fn run_models(
    dir: &Path,
    models: &[(PathBuf, PathBuf)],
    limits: CheckLimits,
    check: &CheckFn,
    jobs: usize,
    on_model: &(dyn Fn(&[Row]) + Sync),
) -> Vec<Row> {
    run_models_with(dir, models, limits, &[], check, jobs, on_model)
}

/// [`run_models`] with values for the programs' undefined constants.
pub fn run_models_with(
    dir: &Path,
    models: &[(PathBuf, PathBuf)],
    limits: CheckLimits,
    constants: &[(String, String)],
    check: &CheckFn,
    jobs: usize,
    on_model: &(dyn Fn(&[Row]) + Sync),
) -> Vec<Row> {
    let slots: Vec<Mutex<Vec<Row>>> = models.iter().map(|_| Mutex::new(Vec::new())).collect();
    let next = AtomicUsize::new(0);
    let work = || loop {
        let k = next.fetch_add(1, Ordering::Relaxed);
        let Some((model, props_file)) = models.get(k) else {
            break;
        };
        let rows = model_rows(dir, model, props_file, limits, constants, check);
        on_model(&rows);
        if let Ok(mut slot) = slots[k].lock() {
            *slot = rows;
        }
    };
    std::thread::scope(|scope| {
        for _ in 1..jobs.min(models.len()).max(1) {
            scope.spawn(work);
        }
        work();
    });
    slots
        .into_iter()
        .flat_map(|m| m.into_inner().unwrap_or_default())
        .collect()
}

/// The rows of one model: one per property of its property file, or one with the error that
/// stopped it.
fn model_rows(
    dir: &Path,
    model: &Path,
    props_file: &Path,
    limits: CheckLimits,
    constants: &[(String, String)],
    check: &CheckFn,
) -> Vec<Row> {
    let mut rows = Vec::new();
    let rel = model
        .strip_prefix(dir)
        .unwrap_or(model)
        .display()
        .to_string();
    let start = web_time::Instant::now();
    let fail = |name: String, e: String, base: &Row| Row {
        model: name,
        error: Some(e),
        seconds: start.elapsed().as_secs_f64(),
        ..base.clone()
    };
    let m = match read_model(model, constants) {
        Ok(m) => m,
        Err(e) => {
            rows.push(fail(rel, e, &Row::default()));
            return rows;
        }
    };
    let base = Row {
        states: Some(m.pomdp.n_states()),
        actions: Some(m.pomdp.n_actions()),
        observations: Some(m.pomdp.n_observations()),
        ..Row::default()
    };
    let shown = props_file.display().to_string();
    let text = match std::fs::read_to_string(props_file) {
        Ok(t) => t,
        Err(e) => {
            rows.push(fail(rel, format!("cannot read `{shown}`: {e}"), &base));
            return rows;
        }
    };
    let names = match props::property_names(&text) {
        Ok(n) if !n.is_empty() => n,
        Ok(_) => {
            rows.push(fail(rel, format!("`{shown}` has no property"), &base));
            return rows;
        }
        Err(e) => {
            rows.push(fail(rel, format!("{shown}: {e}"), &base));
            return rows;
        }
    };
    let several = names.len() > 1;
    for (k, (pname, _)) in names.iter().enumerate() {
        let name = if several {
            format!("{rel}#{pname}")
        } else {
            rel.clone()
        };
        let start = web_time::Instant::now();
        // One property at a time (by index), so that one that fails is its
        // own row; constants the model does not declare may be the property
        // file's.
        let index = (k + 1).to_string();
        let options = props::QueryOptions {
            property: Some(&index),
            constants,
        };
        let mut pomdp = m.pomdp.clone();
        let query = props::queries_with(
            &text,
            &mut pomdp,
            props::Variables::of_prism(&m),
            Some(&m.scope),
            &options,
        )
        .map_err(|e| format!("{shown}: {e}"))
        .and_then(|set| {
            set.queries
                .into_iter()
                .next()
                .ok_or_else(|| format!("{shown}: no property {index}"))
        });
        let negated = query.as_ref().is_ok_and(|q| q.negated);
        let result = query
            .map_err(CheckFailure::from)
            .and_then(|q| check(&pomdp, &q.ltl, limits));
        let seconds = start.elapsed().as_secs_f64();
        rows.push(match result {
            Ok(o) => {
                let (lower, upper) = if negated {
                    props::flip_bounds(o.lower, o.upper)
                } else {
                    (o.lower, o.upper)
                };
                Row {
                    model: name,
                    product_states: Some(o.product_states),
                    lower: Some(lower),
                    upper: Some(upper),
                    gap: Some(upper - lower),
                    seconds,
                    converged: o.converged,
                    negated,
                    ..base.clone()
                }
            }
            Err(e) => Row {
                model: name,
                seconds,
                product_states: e.product_states,
                negated,
                error: Some(e.message),
                ..base.clone()
            },
        });
    }
    rows
}

/// Reads a model of any supported kind as a [`PrismModel`] (no variables
/// for `.pomdp`), validated; PRISM programs take the constants they declare.
fn read_model(path: &Path, constants: &[(String, String)]) -> Result<PrismModel, String> {
    let shown = path.display().to_string();
    let ext = path.extension().and_then(|e| e.to_str()).unwrap_or("");
    let m = if ext == "pomdp" {
        let mut pomdp = load_model(&shown).map_err(|e| e.to_string())?;
        let sidecar = path.with_extension("labels.json");
        if sidecar.is_file() {
            let text = std::fs::read_to_string(&sidecar)
                .map_err(|e| format!("{}: {e}", sidecar.display()))?;
            let spec =
                labels::parse_sidecar(&text).map_err(|e| format!("{}: {e}", sidecar.display()))?;
            labels::apply(&mut pomdp, &spec).map_err(|e| format!("{}: {e}", sidecar.display()))?;
        }
        let n = pomdp.n_states();
        PrismModel {
            pomdp,
            valuations: vec![Vec::new(); n],
            ..PrismModel::default()
        }
    } else {
        let text =
            std::fs::read_to_string(path).map_err(|e| format!("cannot read `{shown}`: {e}"))?;
        if ext == "drn" {
            drn::parse(&text).map_err(|e| format!("{shown}: {e}"))?
        } else {
            let config = prism::PrismConfig {
                constants: constants.to_vec(),
                ..prism::PrismConfig::default()
            };
            prism::parse_with(&text, &config).map_err(|e| format!("{shown}: {e}"))?
        }
    };
    validate(&m.pomdp).map_err(|e| format!("{shown}: invalid model: {e}"))?;
    Ok(m)
}

fn opt<T: std::fmt::Display>(x: Option<T>) -> String {
    x.map(|v| v.to_string()).unwrap_or_else(|| "-".into())
}

fn bound(x: Option<f64>) -> String {
    x.map(|v| format!("{v:.6}")).unwrap_or_else(|| "-".into())
}

/// The rows as an aligned text table, errors on their own indented line.
pub fn table(rows: &[Row]) -> String {
    let header = [
        "model",
        "|S|",
        "|A|",
        "|O|",
        "product",
        "LB",
        "UB",
        "gap",
        "s",
        "converged",
    ];
    let cells: Vec<[String; 10]> = rows
        .iter()
        .map(|r| {
            [
                if r.negated {
                    format!("{} (Pmin)", r.model)
                } else {
                    r.model.clone()
                },
                opt(r.states),
                opt(r.actions),
                opt(r.observations),
                opt(r.product_states),
                bound(r.lower),
                bound(r.upper),
                bound(r.gap),
                format!("{:.2}", r.seconds),
                if r.error.is_some() {
                    "error".into()
                } else {
                    r.converged.to_string()
                },
            ]
        })
        .collect();
    let mut width = header.map(str::len);
    for c in &cells {
        for (w, s) in width.iter_mut().zip(c) {
            *w = (*w).max(s.chars().count());
        }
    }
    let line = |c: &[String]| -> String {
        let mut s = String::new();
        for (k, (cell, w)) in c.iter().zip(width).enumerate() {
            if k == 0 {
                s.push_str(&format!("{cell:<w$}"));
            } else {
                s.push_str(&format!("  {cell:>w$}"));
            }
        }
        s.trim_end().to_string() + "\n"
    };
    let mut out = line(&header.map(String::from));
    for (c, r) in cells.iter().zip(rows) {
        out.push_str(&line(c));
        if let Some(e) = &r.error {
            out.push_str(&format!("    error: {e}\n"));
        }
    }
    out
}
