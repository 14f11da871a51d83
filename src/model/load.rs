//! One entry point for models: a built-in domain spec, a file path, or a model's text.
//!
//! Specs: `gridworld:N` (with optional label cells,
//! `gridworld:5:A=5,5:B=1,5:C=3,3;3,4`), `rocksample:4:2`, `rocksample:5:3`,
//! `rocksample:7:8`, `drone:N` and `drone:N:unrestricted`. Paths are
//! dispatched on their extension ([`Format::of_name`]): `.pomdp` ([`super::cassandra`]),
//! `.json` ([`super::json`]), PRISM `.prism`/`.pm` ([`super::prism`]) and Storm's `.drn`
//! ([`super::drn`]). A text without a file name (pasted on the page) is told apart by its
//! content ([`Format::of_text`]). The command line ([`load_model_with`]) and the page's session
//! ([`load_text`]) both end in [`load_format`], so a file loads to the same model, with the same
//! renormalised rows and the same errors, in both. Loaded models are **not** validated here: the
//! caller runs [`super::validate`](fn@super::validate) (the CLI's `ModelArgs::load` does).
//!
//! `.pomdp` files often round probabilities to six digits (TagAvoid has rows
//! summing to 1.000001); [`load_model_with`] renormalises rows within
//! [`LoadConfig::renormalise_tolerance`] of one (the tolerance of Cassandra's
//! own pomdp-solve, 1e-5) and reports how many it changed, so that strict
//! validation at 1e-9 still holds for hand-written models.

use std::path::Path;

use thiserror::Error;

use super::cassandra::{self, ParseError};
use super::domains::{
    self, AgentMoves, DomainError, DroneConfig, GridworldConfig, RockSampleConfig,
};
use super::drn::DrnError;
use super::json::{self, JsonError};
use super::pomdp::Pomdp;
use super::prism::{PrismError, PrismModel, Scope};
use super::sparse::SparseMatrix;

/// Why a model could not be loaded.
#[derive(Debug, Error)]
pub enum LoadError {
    /// A spec that names no built-in domain.
    #[error("unknown model spec `{spec}`: {reason}")]
    Spec {
        /// The spec.
        spec: String,
        /// Why it is not understood.
        reason: String,
    },
    /// The file could not be read.
    #[error("cannot read `{path}`: {source}")]
    Io {
        /// The path.
        path: String,
        /// The I/O error.
        source: std::io::Error,
    },
    /// An extension with no loader.
    #[error("`{path}`: {reason}")]
    Format {
        /// The path.
        path: String,
        /// Why.
        reason: String,
    },
    /// A `.pomdp` parse error.
    #[error("{path}: {source}")]
    Cassandra {
        /// The path.
        path: String,
        /// The error.
        source: ParseError,
    },
    /// A JSON model error.
    #[error("{path}: {source}")]
    Json {
        /// The path.
        path: String,
        /// The error.
        source: JsonError,
    },
    /// A PRISM program's error (syntax, an undefined constant, a deadlocking synchronisation…).
    #[error("`{path}`: {source}")]
    Prism {
        /// The path.
        path: String,
        /// The error, at its line and column (boxed: it is large).
        source: Box<PrismError>,
    },
    /// A DRN file's error.
    #[error("`{path}`: {source}")]
    Drn {
        /// The path.
        path: String,
        /// The error, at its line and column.
        source: DrnError,
    },
    /// A domain generator refused its parameters.
    #[error("{spec}: {source}")]
    Domain {
        /// The spec.
        spec: String,
        /// The error.
        source: DomainError,
    },
}

impl LoadError {
    /// The 1-based line and column in the model's text, for an error that has one (a front end
    /// puts a caret under it).
    pub fn position(&self) -> Option<(usize, usize)> {
        match self {
            LoadError::Cassandra { source, .. } => Some((source.line, source.column)),
            LoadError::Json {
                source: JsonError::Syntax { line, column, .. },
                ..
            } => Some((*line, *column)),
            LoadError::Prism { source, .. } => Some((source.line, source.column)),
            LoadError::Drn { source, .. } => Some((source.line, source.column)),
            _ => None,
        }
    }

    /// The message without the path (`line 3, column 7: …` for a text error), for a front end
    /// that names the file its own way.
    pub fn detail(&self) -> String {
        match self {
            LoadError::Cassandra { source, .. } => source.to_string(),
            LoadError::Json { source, .. } => source.to_string(),
            LoadError::Prism { source, .. } => source.to_string(),
            LoadError::Drn { source, .. } => source.to_string(),
            LoadError::Format { reason, .. } => reason.clone(),
            other => other.to_string(),
        }
    }
}

/// A model file's format.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Format {
    /// Cassandra's `.pomdp`.
    Pomdp,
    /// Pomcheck's JSON model.
    Json,
    /// A PRISM program (`.prism`, `.pm`).
    Prism,
    /// Storm's explicit DRN.
    Drn,
}

impl Format {
    /// `pomdp`, `json`, `prism` or `drn`.
    pub fn name(self) -> &'static str {
        match self {
            Format::Pomdp => "pomdp",
            Format::Json => "json",
            Format::Prism => "prism",
            Format::Drn => "drn",
        }
    }

    /// The format a file name's extension says, if any.
    pub fn of_name(name: &str) -> Option<Format> {
        let ext = Path::new(name)
            .extension()
            .and_then(|e| e.to_str())
            .unwrap_or("")
            .to_ascii_lowercase();
        match ext.as_str() {
            "pomdp" => Some(Format::Pomdp),
            "json" => Some(Format::Json),
            "prism" | "pm" => Some(Format::Prism),
            "drn" => Some(Format::Drn),
            _ => None,
        }
    }

    /// The format of a text without a file name (pasted): JSON starts with `{`, DRN's first
    /// directive is `@type:`, a PRISM program's first word (after `//` comments) is a model type
    /// or `module`/`const`/`formula`/…; anything else is read as `.pomdp`.
    pub fn of_text(text: &str) -> Format {
        let first = text
            .lines()
            .map(str::trim)
            .find(|l| !l.is_empty() && !l.starts_with("//") && !l.starts_with('#'))
            .unwrap_or("");
        let word = first
            .split(|c: char| !c.is_ascii_alphanumeric() && c != '@' && c != '{')
            .next()
            .unwrap_or("");
        if first.starts_with('{') {
            Format::Json
        } else if first.starts_with('@') {
            Format::Drn
        } else if matches!(
            word,
            "pomdp"
                | "mdp"
                | "dtmc"
                | "ctmc"
                | "smg"
                | "module"
                | "const"
                | "formula"
                | "label"
                | "observables"
                | "global"
        ) {
            Format::Prism
        } else {
            Format::Pomdp
        }
    }

    /// By the name's extension, else by the text.
    pub fn of(name: &str, text: &str) -> Format {
        Format::of_name(name).unwrap_or_else(|| Format::of_text(text))
    }
}

/// A parsed built-in spec.
#[derive(Clone, Debug, PartialEq)]
pub enum Spec {
    /// `gridworld:…`.
    Gridworld(GridworldConfig),
    /// `rocksample:n:k`.
    RockSample(RockSampleConfig),
    /// `drone:n[:unrestricted]`.
    Drone(DroneConfig),
}

/// A built-in spec, as the web page's model picker lists it.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct BuiltinSpec {
    /// The spec (`rocksample:5:3`).
    pub spec: String,
    /// A one-line description.
    pub description: String,
    /// `|S|`.
    pub states: usize,
    /// `|A|`.
    pub actions: usize,
    /// `|O|`.
    pub observations: usize,
}

/// The paper's built-in domains with their sizes (the paper's Table 1).
pub fn builtin_specs() -> Vec<BuiltinSpec> {
    let rows: [(&str, &str, usize, usize, usize); 8] = [
        (
            "gridworld:3",
            "3×3 grid world of Figure 1 (A (3,3), B (1,3), C (2,2))",
            10,
            4,
            10,
        ),
        (
            "gridworld:10",
            "10×10 grid world of Table 1 (A, B, C regions)",
            101,
            4,
            101,
        ),
        ("rocksample:4:2", "RockSample [4,4] with 2 rocks", 65, 7, 3),
        ("rocksample:5:3", "RockSample [5,5] with 3 rocks", 201, 8, 3),
        (
            "rocksample:7:8",
            "RockSample [7,7] with 8 rocks",
            12545,
            13,
            3,
        ),
        (
            "drone:5",
            "drone surveillance 5×5, restricted agent",
            626,
            5,
            10,
        ),
        (
            "drone:5:unrestricted",
            "drone surveillance 5×5, unrestricted agent (U)",
            626,
            5,
            10,
        ),
        (
            "drone:7:unrestricted",
            "drone surveillance 7×7, unrestricted agent (U)",
            2402,
            5,
            10,
        ),
    ];
    rows.iter()
        .map(
            |&(spec, description, states, actions, observations)| BuiltinSpec {
                spec: spec.into(),
                description: description.into(),
                states,
                actions,
                observations,
            },
        )
        .collect()
}

/// Whether `s` looks like a built-in spec rather than a path.
pub fn is_spec(s: &str) -> bool {
    ["gridworld:", "rocksample:", "drone:"]
        .iter()
        .any(|p| s.starts_with(p))
        || s == "gridworld"
}

fn spec_err(spec: &str, reason: impl Into<String>) -> LoadError {
    LoadError::Spec {
        spec: spec.into(),
        reason: reason.into(),
    }
}

fn int(spec: &str, s: &str) -> Result<u32, LoadError> {
    s.parse::<u32>()
        .map_err(|_| spec_err(spec, format!("`{s}` is not a positive integer")))
}

/// Parses a built-in spec.
pub fn parse_spec(spec: &str) -> Result<Spec, LoadError> {
    let parts: Vec<&str> = spec.split(':').collect();
    match parts[0] {
        "gridworld" => {
            let n = match parts.get(1) {
                Some(n) => int(spec, n)?,
                None => 10,
            };
            let mut config = GridworldConfig::with_size(n);
            if parts.len() > 2 {
                config.regions.clear();
                for part in &parts[2..] {
                    let (name, cells) = part
                        .split_once('=')
                        .ok_or_else(|| spec_err(spec, format!("`{part}` is not NAME=x,y;x,y")))?;
                    let mut v = Vec::new();
                    for cell in cells.split(';') {
                        let (x, y) = cell
                            .split_once(',')
                            .ok_or_else(|| spec_err(spec, format!("`{cell}` is not x,y")))?;
                        v.push((int(spec, x)?, int(spec, y)?));
                    }
                    config.regions.push((name.to_string(), v));
                }
            }
            Ok(Spec::Gridworld(config))
        }
        "rocksample" => {
            if parts.len() != 3 {
                return Err(spec_err(spec, "expected rocksample:N:K"));
            }
            let (n, k) = (int(spec, parts[1])?, int(spec, parts[2])?);
            RockSampleConfig::standard(n, k)
                .map(Spec::RockSample)
                .ok_or_else(|| spec_err(spec, "rock positions are known for 4:2, 5:3 and 7:8 only"))
        }
        "drone" => {
            let n = int(spec, parts.get(1).copied().unwrap_or(""))?;
            let agent = match parts.get(2).copied() {
                None | Some("restricted") => AgentMoves::Restricted,
                Some("unrestricted") | Some("U") => AgentMoves::Unrestricted,
                Some(other) => {
                    return Err(spec_err(
                        spec,
                        format!("`{other}` is neither `restricted` nor `unrestricted`"),
                    ))
                }
            };
            if parts.len() > 3 {
                return Err(spec_err(spec, "expected drone:N[:unrestricted]"));
            }
            Ok(Spec::Drone(DroneConfig { size: n, agent }))
        }
        _ => Err(spec_err(
            spec,
            "expected gridworld:…, rocksample:…, drone:… or a path",
        )),
    }
}

/// Generates a built-in spec.
pub fn generate(spec: &str) -> Result<Pomdp, LoadError> {
    let domain = |source| LoadError::Domain {
        spec: spec.into(),
        source,
    };
    match parse_spec(spec)? {
        Spec::Gridworld(c) => domains::gridworld(&c).map_err(domain),
        Spec::RockSample(c) => domains::rocksample(&c).map_err(domain),
        Spec::Drone(c) => domains::drone(&c).map_err(domain),
    }
}

/// Loader options.
#[derive(Clone, Debug)]
pub struct LoadConfig {
    /// `.pomdp` rows whose sum is within this of one are rescaled to sum to
    /// one; `0` disables.
    pub renormalise_tolerance: f64,
    /// Values of a PRISM program's undefined constants, `(name, value)`
    /// (passed to [`super::prism::PrismConfig::constants`]; see
    /// [`super::prism::parse_constants`] for the `N=5,R=3` form).
    pub constants: Vec<(String, String)>,
}

impl Default for LoadConfig {
    /// Tolerance 1e-5, no constants.
    fn default() -> LoadConfig {
        LoadConfig {
            renormalise_tolerance: 1e-5,
            constants: Vec::new(),
        }
    }
}

/// A loaded model and what the loader changed.
#[derive(Clone, Debug, Default)]
pub struct Loaded {
    /// The model.
    pub pomdp: Pomdp,
    /// Rows rescaled to sum to one (see [`LoadConfig`]).
    pub renormalised_rows: usize,
    /// For PRISM and DRN files, the sizes as Storm counts them.
    pub counts: Option<super::prism::ChoiceCounts>,
    /// What the reader noticed that is not an error.
    pub warnings: Vec<String>,
    /// For PRISM and DRN files, what the program adds to its POMDP (for property files).
    pub program: Option<Program>,
}

impl From<Pomdp> for Loaded {
    /// A model that needed no change and carries nothing else (a generated one).
    fn from(pomdp: Pomdp) -> Loaded {
        Loaded {
            pomdp,
            ..Loaded::default()
        }
    }
}

/// What a PRISM or DRN file adds to its POMDP: the variables, their values per state, the
/// deadlocks and (PRISM) the constants and formulas a property file may use.
#[derive(Clone, Debug, Default)]
pub struct Program {
    /// The variables' names.
    pub variables: Vec<String>,
    /// Per state, the variables' values.
    pub valuations: Vec<Vec<i64>>,
    /// States that enable no command (each got a self-loop and the label `deadlock`).
    pub deadlocks: Vec<u32>,
    /// The program's constants (with the values given) and formulas.
    pub scope: Scope,
}

/// The POMDP of a PRISM or DRN file and what the rest of it is kept for.
fn from_program(m: PrismModel) -> Loaded {
    Loaded {
        pomdp: m.pomdp,
        renormalised_rows: 0,
        counts: m.counts,
        warnings: m.warnings,
        program: Some(Program {
            variables: m.variables,
            valuations: m.valuations,
            deadlocks: m.deadlocks,
            scope: m.scope,
        }),
    }
}

/// Loads a built-in spec or a file, with the default [`LoadConfig`].
pub fn load_model(spec_or_path: &str) -> Result<Pomdp, LoadError> {
    load_model_with(spec_or_path, &LoadConfig::default()).map(|l| l.pomdp)
}

/// Loads a built-in spec or a file (its format by its extension).
pub fn load_model_with(spec_or_path: &str, config: &LoadConfig) -> Result<Loaded, LoadError> {
    if is_spec(spec_or_path) {
        return Ok(Loaded::from(generate(spec_or_path)?));
    }
    let path = spec_or_path;
    let Some(format) = Format::of_name(path) else {
        return Err(LoadError::Format {
            path: path.into(),
            reason: "unknown model file extension (expected .pomdp, .json, .prism, .pm or .drn, or a spec such as rocksample:5:3)".into(),
        });
    };
    let text = std::fs::read_to_string(path).map_err(|source| LoadError::Io {
        path: path.into(),
        source,
    })?;
    load_format(path, format, &text, config)
}

/// Loads a model's text: its format by `name`'s extension, else by the text itself (a pasted
/// model has no name); see [`Format::of`].
pub fn load_text(name: &str, text: &str, config: &LoadConfig) -> Result<Loaded, LoadError> {
    load_format(name, Format::of(name, text), text, config)
}

/// Loads `text` as a model of `format`; `name` is what errors call it. `.pomdp` rows close to
/// summing to one are rescaled (see [`LoadConfig`]).
pub fn load_format(
    name: &str,
    format: Format,
    text: &str,
    config: &LoadConfig,
) -> Result<Loaded, LoadError> {
    match format {
        Format::Pomdp => {
            let mut pomdp = cassandra::parse(text).map_err(|source| LoadError::Cassandra {
                path: name.into(),
                source,
            })?;
            let renormalised_rows = renormalise(&mut pomdp, config.renormalise_tolerance);
            Ok(Loaded {
                pomdp,
                renormalised_rows,
                ..Loaded::default()
            })
        }
        Format::Json => Ok(Loaded {
            pomdp: json::parse(text).map_err(|source| LoadError::Json {
                path: name.into(),
                source,
            })?,
            ..Loaded::default()
        }),
        Format::Prism | Format::Drn => Ok(from_program(load_prism_as(name, format, text, config)?)),
    }
}

/// Reads a PRISM (`.prism`, `.pm`) or DRN (`.drn`, by the extension of
/// `path`) text with the constants of `config`, keeping what `props` needs.
pub fn load_prism(path: &str, text: &str, config: &LoadConfig) -> Result<PrismModel, LoadError> {
    let format = match Format::of_name(path) {
        Some(Format::Drn) => Format::Drn,
        _ => Format::Prism,
    };
    load_prism_as(path, format, text, config)
}

fn load_prism_as(
    path: &str,
    format: Format,
    text: &str,
    config: &LoadConfig,
) -> Result<PrismModel, LoadError> {
    if format == Format::Drn {
        return super::drn::parse(text).map_err(|source| LoadError::Drn {
            path: path.into(),
            source,
        });
    }
    let prism = super::prism::PrismConfig {
        constants: config.constants.clone(),
        ..super::prism::PrismConfig::default()
    };
    super::prism::parse_with(text, &prism).map_err(|source| LoadError::Prism {
        path: path.into(),
        source: Box::new(source),
    })
}

/// Rescales transition and observation rows (and the initial belief) whose
/// sum is off one by at most `tolerance` but more than 1e-12; returns how
/// many rows changed.
pub fn renormalise(m: &mut Pomdp, tolerance: f64) -> usize {
    let mut changed = 0;
    let mut fix = |mat: &mut SparseMatrix| {
        let off = |s: f64| (s - 1.0).abs() > 1e-12 && (s - 1.0).abs() <= tolerance;
        if !mat.rows().any(|r| off(r.sum())) {
            return;
        }
        let mut out = SparseMatrix::with_cols(mat.n_cols());
        let mut buf = Vec::new();
        for r in mat.rows() {
            let s = r.sum();
            buf.clear();
            if off(s) {
                changed += 1;
                buf.extend(r.iter().map(|(c, v)| (c, v / s)));
            } else {
                buf.extend(r.iter());
            }
            out.push_row(&mut buf);
        }
        *mat = out;
    };
    for t in m.transitions.iter_mut() {
        fix(t);
    }
    for o in m.observation_probs.iter_mut() {
        fix(o);
    }
    let s: f64 = m.initial.iter().map(|e| e.1).sum();
    if (s - 1.0).abs() > 1e-12 && (s - 1.0).abs() <= tolerance {
        changed += 1;
        for e in m.initial.iter_mut() {
            e.1 /= s;
        }
    }
    changed
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn renormalise_rescales_only_rows_within_the_tolerance() {
        let mut m = generate("gridworld:3").unwrap();
        m.transitions[0] = SparseMatrix::from_rows(
            10,
            (0..10).map(|s| {
                if s == 0 {
                    vec![(0, 1.000001)]
                } else {
                    vec![(s, 0.5)]
                }
            }),
        );
        assert_eq!(renormalise(&mut m, 1e-5), 1);
        assert_eq!(m.transitions[0].row(0).vals, &[1.0]);
        assert_eq!(m.transitions[0].row(1).vals, &[0.5]);
    }

    #[test]
    fn specs_parse_and_paths_are_not_specs() {
        assert!(is_spec("rocksample:5:3") && !is_spec("models/x.json"));
        assert!(matches!(
            parse_spec("drone:7:unrestricted"),
            Ok(Spec::Drone(DroneConfig {
                size: 7,
                agent: AgentMoves::Unrestricted
            }))
        ));
        assert!(
            matches!(parse_spec("gridworld"), Ok(Spec::Gridworld(c)) if c == GridworldConfig::paper())
        );
    }
}
