//! One entry point for models: a built-in domain spec or a file path.
//!
//! Specs: `gridworld:N` (with optional label cells,
//! `gridworld:5:A=5,5:B=1,5:C=3,3;3,4`), `rocksample:4:2`, `rocksample:5:3`,
//! `rocksample:7:8`, `drone:N` and `drone:N:unrestricted`. Paths are
//! dispatched on their extension: `.pomdp` ([`super::cassandra`]) and
//! `.json` ([`super::json`]). Loaded models are **not** validated here: the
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
use super::json::{self, JsonError};
use super::pomdp::Pomdp;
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
    /// A domain generator refused its parameters.
    #[error("{spec}: {source}")]
    Domain {
        /// The spec.
        spec: String,
        /// The error.
        source: DomainError,
    },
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
}

/// Loads a built-in spec or a file, with the default [`LoadConfig`].
pub fn load_model(spec_or_path: &str) -> Result<Pomdp, LoadError> {
    load_model_with(spec_or_path, &LoadConfig::default()).map(|l| l.pomdp)
}

/// Loads a built-in spec or a file.
pub fn load_model_with(spec_or_path: &str, config: &LoadConfig) -> Result<Loaded, LoadError> {
    if is_spec(spec_or_path) {
        return Ok(Loaded {
            pomdp: generate(spec_or_path)?,
            ..Loaded::default()
        });
    }
    let path = spec_or_path;
    let ext = Path::new(path)
        .extension()
        .and_then(|e| e.to_str())
        .unwrap_or("")
        .to_ascii_lowercase();
    let read = || {
        std::fs::read_to_string(path).map_err(|source| LoadError::Io {
            path: path.into(),
            source,
        })
    };
    match ext.as_str() {
        "pomdp" => {
            let mut pomdp = cassandra::parse(&read()?).map_err(|source| LoadError::Cassandra {
                path: path.into(),
                source,
            })?;
            let renormalised_rows = renormalise(&mut pomdp, config.renormalise_tolerance);
            Ok(Loaded {
                pomdp,
                renormalised_rows,
                ..Loaded::default()
            })
        }
        "json" => Ok(Loaded {
            pomdp: json::parse(&read()?).map_err(|source| LoadError::Json {
                path: path.into(),
                source,
            })?,
            ..Loaded::default()
        }),
        // PRISM (`.prism`, `.pm`) and Storm's DRN (`.drn`): the errors keep
        // their line and column in the message.
        "prism" | "pm" | "drn" => {
            let text = read()?;
            let model = load_prism(path, &text, config)?;
            Ok(Loaded {
                pomdp: model.pomdp,
                renormalised_rows: 0,
                counts: model.counts,
                warnings: model.warnings,
            })
        }
        _ => Err(LoadError::Format {
            path: path.into(),
            reason: "unknown model file extension (expected .pomdp or .json, or a spec such as rocksample:5:3)".into(),
        }),
    }
}

/// Reads a PRISM (`.prism`, `.pm`) or DRN (`.drn`, by the extension of
/// `path`) text with the constants of `config`, keeping what `props` needs.
pub fn load_prism(
    path: &str,
    text: &str,
    config: &LoadConfig,
) -> Result<super::prism::PrismModel, LoadError> {
    let drn = path.to_ascii_lowercase().ends_with(".drn");
    let parsed = if drn {
        super::drn::parse(text).map_err(|e| e.to_string())
    } else {
        let prism = super::prism::PrismConfig {
            constants: config.constants.clone(),
            ..super::prism::PrismConfig::default()
        };
        super::prism::parse_with(text, &prism).map_err(|e| e.to_string())
    };
    parsed.map_err(|reason| LoadError::Format {
        path: path.into(),
        reason,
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
