//! Evaluating a given policy: the certified probability that it satisfies φ
//! (the course-assignment use: "give a POMDP a policy and an LTL formula, and
//! check", POMDPModelChecking.jl issue #15).
//!
//! [`evaluate`] reads the policy text in one of three formats, turns it into
//! a finite-state controller on the model, and evaluates it exactly with
//! [`crate::chain`]:
//! - `pomcheck-fsc/1` JSON ([`crate::controller::fsc`]): used as it is;
//! - Pomcheck's policy JSON (α-vectors over the reachability problem of this
//!   model and formula, as `pomcheck check --policy-out` writes it): its
//!   plan links when present ([`crate::controller::from_plan`]), the greedy
//!   belief controller otherwise;
//! - a SARSOP `.policy` XML (α-vectors over the states of the `.pomdp` that
//!   `pomcheck product` writes for this model and formula): the greedy
//!   belief controller ([`crate::controller::greedy`](fn@crate::controller::greedy), with its documented
//!   fallback once `max_beliefs` beliefs are explored).
//!
//! α-vector files must match the reachability problem (vector length,
//! action indices, and the state and action names when the JSON carries
//! them); a mismatch is an error naming the sizes or names, never a panic.
//!
//! **Grading** (many policies, one model and formula: a course's
//! submissions): a [`Grader`] translates the formula once, checks that its
//! propositions are labels of the model once, and builds the reachability
//! problem once, on the first α-vector file; [`Grader::grade`] then turns
//! each file into a [`GradeRow`] — a broken file is a row with its error,
//! never a stop. [`to_csv`] and [`to_json`] write the rows in the one schema
//! `pomcheck evaluate --csv/--json` prints and the page's batch panel
//! exports (`docs/controller-format.md`, "Grading").
//!
//! **The verdict** against a threshold θ ∈ [0, 1]: `pass` when the certified
//! lower bound is ≥ θ, `fail` when the certified upper bound is < θ,
//! `undecided` otherwise (the interval straddles θ: no guess is made). When
//! the exact value is known ([`crate::chain::exact`]: small chains whose
//! probabilities are simple fractions) and lies in the certified interval, it
//! decides instead, against θ read the same way (`0.9` as 9/10): a controller
//! worth exactly 1/2 passes θ = 0.5 — the value of the model as written,
//! where the interval alone could not say.

use std::fmt::Write as _;

use serde::Serialize;
use web_time::Instant;

use super::{prepare, PipelineError, Prepared};
use crate::automaton::translate::translate;
use crate::automaton::Dra;
use crate::chain::exact::rationalize;
use crate::chain::{self, Chain, ChainConfig, ChainError, Fraction};
use crate::controller::{alpha_file, fsc, Controller, ControllerError};
use crate::letters::{LabelKinds, Letters};
use crate::ltl;
use crate::model::Pomdp;
use crate::product::build::check_model;
use crate::product::reduce::ReduceError;
use crate::product::ProductConfig;
use crate::product::ProductError;

/// Settings of an evaluation.
#[derive(Clone, Debug, PartialEq)]
pub struct EvaluateConfig {
    /// Limits and precision of the chain.
    pub chain: ChainConfig,
    /// Limits of the product (for α-vector files, which need it).
    pub product: ProductConfig,
    /// Belief nodes of a greedy α-vector controller (default 10,000).
    pub max_beliefs: usize,
}

impl Default for EvaluateConfig {
    fn default() -> EvaluateConfig {
        EvaluateConfig {
            chain: ChainConfig::default(),
            product: ProductConfig::default(),
            max_beliefs: 10_000,
        }
    }
}

/// Which kind of policy file was read.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PolicyKind {
    /// A `pomcheck-fsc/1` controller.
    Fsc,
    /// α-vectors with plan links (Pomcheck's JSON).
    Plan,
    /// α-vectors acted on greedily (SARSOP XML, or JSON without links).
    Greedy,
}

impl PolicyKind {
    /// `fsc`, `plan` or `greedy`.
    pub fn name(self) -> &'static str {
        match self {
            PolicyKind::Fsc => "fsc",
            PolicyKind::Plan => "plan",
            PolicyKind::Greedy => "greedy",
        }
    }
}

/// What an evaluation found (plain data).
#[derive(Clone, Debug, PartialEq)]
pub struct EvaluateReport {
    /// A certified lower bound on the controller's `Pr^C(b0 ⊨ φ)`.
    pub lower: f64,
    /// A certified upper bound on it.
    pub upper: f64,
    /// The policy file's kind.
    pub kind: PolicyKind,
    /// Controller nodes (reachable ones).
    pub nodes: usize,
    /// Chain states.
    pub chain_states: usize,
    /// Chain transitions.
    pub chain_transitions: usize,
    /// Bottom SCCs of the chain.
    pub bsccs: usize,
    /// Accepting bottom SCCs.
    pub accepting_bsccs: usize,
    /// Automaton states.
    pub automaton_states: usize,
    /// Whether the interval iteration reached its precision.
    pub converged: bool,
    /// The exact value as a fraction, for small chains ([`crate::chain::exact`]).
    pub exact: Option<crate::chain::Fraction>,
    /// Seconds, reading and translating included.
    pub seconds: f64,
}

/// A finished evaluation: the report, the controller and its chain.
#[derive(Clone, Debug)]
pub struct Evaluated {
    /// The numbers.
    pub report: EvaluateReport,
    /// The controller evaluated (reachable nodes only).
    pub controller: Controller,
    /// Its chain (for simulation and drawing).
    pub chain: Chain,
    /// The automaton of the formula.
    pub dra: Dra,
}

fn chain_err(e: ChainError) -> PipelineError {
    match e {
        ChainError::Product(p) => PipelineError::Product(ReduceError::Product(p)),
        ChainError::Controller(c) => PipelineError::Policy(c),
        other => PipelineError::Chain(other),
    }
}

fn policy_err(e: ControllerError) -> PipelineError {
    PipelineError::Policy(e)
}

/// Evaluates the policy in `policy_text` on `model` for `formula_text`.
pub fn evaluate(
    model: &Pomdp,
    formula_text: &str,
    policy_text: &str,
    config: &EvaluateConfig,
) -> Result<Evaluated, PipelineError> {
    let start = Instant::now();
    let mut grader = Grader::new(model, formula_text, config)?;
    let mut e = grader.evaluate(model, policy_text)?;
    e.report.seconds = start.elapsed().as_secs_f64();
    Ok(e)
}

/// One formula on one model, prepared once for many policies (see the
/// module doc). The model is passed to each call (the callers hold it); it
/// must be the one the grader was made for.
#[derive(Debug)]
pub struct Grader {
    formula_text: String,
    dra: Dra,
    config: EvaluateConfig,
    /// The reachability problem, built for the first α-vector file (or the
    /// error that building it gave).
    prepared: Option<Result<Prepared, String>>,
    /// `(states, actions, observations)` of the model.
    shape: (usize, usize, usize),
}

impl Grader {
    /// Parses and translates `formula_text` and checks it against `model`:
    /// a formula error, or a proposition that is not a label of the model,
    /// is an error here rather than on every row.
    pub fn new(
        model: &Pomdp,
        formula_text: &str,
        config: &EvaluateConfig,
    ) -> Result<Grader, PipelineError> {
        let formula = ltl::parse(formula_text).map_err(|error| PipelineError::Formula {
            rendered: error.render(formula_text),
            error,
        })?;
        let dra = translate(&formula).map_err(|e| PipelineError::Product(ReduceError::from(e)))?;
        let product = |e| PipelineError::Product(ReduceError::Product(e));
        Letters::new(model, &dra.aps, LabelKinds::Both)
            .map_err(|e| product(ProductError::from(e)))?;
        check_model(model).map_err(product)?;
        Ok(Grader {
            formula_text: formula_text.to_string(),
            dra,
            config: config.clone(),
            prepared: None,
            shape: (model.n_states(), model.n_actions(), model.n_observations()),
        })
    }

    /// The formula's automaton.
    pub fn automaton(&self) -> &Dra {
        &self.dra
    }

    /// The reachability problem α-vector files are read against.
    fn prepared(&mut self, model: &Pomdp) -> Result<&Prepared, PipelineError> {
        if self.prepared.is_none() {
            let p =
                prepare(model, &self.formula_text, &self.config.product).map_err(|e| e.to_string());
            self.prepared = Some(p);
        }
        match self.prepared.as_ref().expect("set above") {
            Ok(p) => Ok(p),
            Err(e) => Err(policy_err(ControllerError::Mismatch(format!(
                "α-vectors are read against the reachability problem of this model and formula, \
                 which could not be built: {e}"
            )))),
        }
    }

    /// The controller a policy file describes, and its kind.
    fn controller(
        &mut self,
        model: &Pomdp,
        policy_text: &str,
    ) -> Result<(Controller, PolicyKind), PipelineError> {
        if fsc::is_fsc(policy_text) {
            return Ok((
                fsc::parse(policy_text, model).map_err(policy_err)?,
                PolicyKind::Fsc,
            ));
        }
        let xml = policy_text.trim_start().starts_with('<');
        let policy = if xml {
            alpha_file::parse_xml(policy_text)
        } else {
            alpha_file::parse_json(policy_text)
        }
        .map_err(policy_err)?;
        let max_beliefs = self.config.max_beliefs;
        let problem = &self.prepared(model)?.problem;
        if !xml {
            alpha_file::check_names(policy_text, &problem.pomdp.states, &problem.pomdp.actions)
                .map_err(policy_err)?;
        }
        alpha_file::check_shape(
            &policy,
            problem.pomdp.n_states(),
            problem.pomdp.n_actions(),
            problem.pomdp.n_observations(),
        )
        .map_err(policy_err)?;
        let c = super::certify::plan_controller(problem, &policy, model, max_beliefs)
            .ok_or_else(|| policy_err(ControllerError::Empty))?;
        let kind = if policy.has_plans() {
            PolicyKind::Plan
        } else {
            PolicyKind::Greedy
        };
        Ok((c, kind))
    }

    /// Evaluates one policy file (see [`evaluate`]).
    pub fn evaluate(
        &mut self,
        model: &Pomdp,
        policy_text: &str,
    ) -> Result<Evaluated, PipelineError> {
        debug_assert_eq!(
            self.shape,
            (model.n_states(), model.n_actions(), model.n_observations()),
            "a grader is for one model"
        );
        let start = Instant::now();
        let (controller, kind) = self.controller(model, policy_text)?;
        let keep = controller.reachable_nodes();
        let controller = controller.restrict(&keep);
        let (e, chain) = chain::evaluate(model, &self.dra, &controller, &self.config.chain)
            .map_err(chain_err)?;
        let report = EvaluateReport {
            lower: e.lower,
            upper: e.upper,
            kind,
            nodes: controller.nodes.len(),
            chain_states: e.states,
            chain_transitions: e.transitions,
            bsccs: e.bsccs,
            accepting_bsccs: e.accepting_bsccs,
            automaton_states: self.dra.n_states,
            converged: e.converged,
            exact: e.exact,
            seconds: start.elapsed().as_secs_f64(),
        };
        Ok(Evaluated {
            report,
            controller,
            chain,
            dra: self.dra.clone(),
        })
    }

    /// One row of the grades: `file` is the name to show, `policy_text` its
    /// content, `threshold` (already checked with [`check_threshold`]) the
    /// bar to pass.
    pub fn grade(
        &mut self,
        model: &Pomdp,
        file: &str,
        policy_text: &str,
        threshold: Option<f64>,
    ) -> GradeRow {
        match self.evaluate(model, policy_text) {
            Ok(e) => GradeRow::of(file, &e.report, threshold),
            Err(e) => GradeRow::failed(file, e.to_string()),
        }
    }
}

/// The verdict of one row.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Verdict {
    /// The value is at least the threshold.
    Pass,
    /// The value is below the threshold.
    Fail,
    /// The certified interval straddles the threshold.
    Undecided,
    /// The file could not be evaluated.
    Error,
}

impl Verdict {
    /// `pass`, `fail`, `undecided` or `error`.
    pub fn name(self) -> &'static str {
        match self {
            Verdict::Pass => "pass",
            Verdict::Fail => "fail",
            Verdict::Undecided => "undecided",
            Verdict::Error => "error",
        }
    }
}

/// Checks a threshold: a number in [0, 1].
pub fn check_threshold(threshold: f64) -> Result<f64, PipelineError> {
    if (0.0..=1.0).contains(&threshold) {
        Ok(threshold)
    } else {
        Err(PipelineError::Config(format!(
            "threshold {threshold} is not in [0, 1] (it bounds a probability)"
        )))
    }
}

/// `a ≥ b` for fractions, `None` on overflow.
fn at_least(a: Fraction, b: Fraction) -> Option<bool> {
    Some(a.num.checked_mul(b.den)? >= b.num.checked_mul(a.den)?)
}

/// The verdict of a certified interval (and exact value, when known)
/// against `threshold` (see the module doc).
pub fn verdict(lower: f64, upper: f64, exact: Option<Fraction>, threshold: f64) -> Verdict {
    if let (Some(f), Some(t)) = (exact, rationalize(threshold)) {
        let inside = lower - 1e-9 <= f.to_f64() && f.to_f64() <= upper + 1e-9;
        if let (true, Some(pass)) = (inside, at_least(f, t)) {
            return if pass { Verdict::Pass } else { Verdict::Fail };
        }
    }
    if lower >= threshold {
        Verdict::Pass
    } else if upper < threshold {
        Verdict::Fail
    } else {
        Verdict::Undecided
    }
}

/// One graded policy file: the columns of `evaluate --csv/--json` and of
/// the page's batch panel (see the module doc). Fields the evaluation did
/// not reach are `None`.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct GradeRow {
    /// The file's name as given (a directory's files: the directory joined
    /// with their path inside it, `/`-separated).
    pub file: String,
    /// `pass`, `fail`, `undecided` or `error`; `None` without a threshold
    /// (and no error).
    pub verdict: Option<Verdict>,
    /// The certified lower bound on the controller's `Pr^C(b0 ⊨ φ)`.
    pub lower: Option<f64>,
    /// The certified upper bound.
    pub upper: Option<f64>,
    /// The exact value as a fraction (`1/2`), when known.
    pub exact: Option<String>,
    /// `fsc`, `plan` or `greedy`.
    pub kind: Option<&'static str>,
    /// Reachable controller nodes.
    pub nodes: Option<usize>,
    /// States of the controller's Markov chain.
    pub chain_states: Option<usize>,
    /// Its transitions.
    pub chain_transitions: Option<usize>,
    /// Why the file could not be evaluated.
    pub error: Option<String>,
}

impl GradeRow {
    /// The row of an evaluation.
    pub fn of(file: &str, r: &EvaluateReport, threshold: Option<f64>) -> GradeRow {
        GradeRow {
            file: file.to_string(),
            verdict: threshold.map(|t| verdict(r.lower, r.upper, r.exact, t)),
            lower: Some(r.lower),
            upper: Some(r.upper),
            exact: r.exact.map(|f| f.to_string()),
            kind: Some(r.kind.name()),
            nodes: Some(r.nodes),
            chain_states: Some(r.chain_states),
            chain_transitions: Some(r.chain_transitions),
            error: None,
        }
    }

    /// The row of a file that could not be read or evaluated.
    pub fn failed(file: &str, error: impl Into<String>) -> GradeRow {
        GradeRow {
            file: file.to_string(),
            verdict: Some(Verdict::Error),
            lower: None,
            upper: None,
            exact: None,
            kind: None,
            nodes: None,
            chain_states: None,
            chain_transitions: None,
            error: Some(error.into()),
        }
    }
}

/// The rows' verdicts counted.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize)]
pub struct GradeSummary {
    /// Rows.
    pub total: usize,
    /// Rows that passed.
    pub pass: usize,
    /// Rows that failed.
    pub fail: usize,
    /// Rows whose interval straddles the threshold.
    pub undecided: usize,
    /// Rows that could not be evaluated.
    pub error: usize,
}

impl GradeSummary {
    /// Counts `rows`.
    pub fn of(rows: &[GradeRow]) -> GradeSummary {
        let mut s = GradeSummary {
            total: rows.len(),
            ..GradeSummary::default()
        };
        for r in rows {
            match r.verdict {
                Some(Verdict::Pass) => s.pass += 1,
                Some(Verdict::Fail) => s.fail += 1,
                Some(Verdict::Undecided) => s.undecided += 1,
                Some(Verdict::Error) => s.error += 1,
                None => {}
            }
        }
        s
    }
}

/// The value of the `format` field of the JSON grades.
pub const GRADES_FORMAT: &str = "pomcheck-grades/1";

/// The columns of the CSV grades, in order.
pub const CSV_COLUMNS: [&str; 10] = [
    "file",
    "verdict",
    "lower",
    "upper",
    "exact",
    "kind",
    "nodes",
    "chain_states",
    "chain_transitions",
    "error",
];

/// One CSV field, quoted when it holds a comma, a quote or a line break
/// (RFC 4180).
fn csv_field(text: &str) -> String {
    if text.contains([',', '"', '\n', '\r']) {
        format!("\"{}\"", text.replace('"', "\"\""))
    } else {
        text.to_string()
    }
}

/// The rows as CSV: a header line, then one line per row; empty fields for
/// `None`; numbers as the shortest text that reads back to the same double.
pub fn to_csv(rows: &[GradeRow]) -> String {
    let mut out = CSV_COLUMNS.join(",");
    out.push('\n');
    let opt = |x: Option<String>| x.unwrap_or_default();
    for r in rows {
        let fields = [
            csv_field(&r.file),
            opt(r.verdict.map(|v| v.name().to_string())),
            opt(r.lower.map(|x| x.to_string())),
            opt(r.upper.map(|x| x.to_string())),
            opt(r.exact.clone()),
            opt(r.kind.map(str::to_string)),
            opt(r.nodes.map(|x| x.to_string())),
            opt(r.chain_states.map(|x| x.to_string())),
            opt(r.chain_transitions.map(|x| x.to_string())),
            csv_field(r.error.as_deref().unwrap_or("")),
        ];
        let _ = writeln!(out, "{}", fields.join(","));
    }
    out
}

/// The grades as one JSON document:
/// `{"format": "pomcheck-grades/1", "model", "formula", "threshold",
/// "summary": {total, pass, fail, undecided, error}, "rows": [...]}`, each
/// row with the CSV's columns as keys (`null` where the CSV is empty).
pub fn to_json(model: &str, formula: &str, threshold: Option<f64>, rows: &[GradeRow]) -> String {
    /// The document, its keys in this order.
    #[derive(Serialize)]
    struct Grades<'a> {
        format: &'a str,
        model: &'a str,
        formula: &'a str,
        threshold: Option<f64>,
        summary: GradeSummary,
        rows: &'a [GradeRow],
    }
    let doc = Grades {
        format: GRADES_FORMAT,
        model,
        formula,
        threshold,
        summary: GradeSummary::of(rows),
        rows,
    };
    serde_json::to_string_pretty(&doc).expect("grades serialise")
}

#[cfg(test)]
mod tests {
    use super::*;

    fn half() -> Option<Fraction> {
        rationalize(0.5)
    }

    #[test]
    fn verdicts_follow_the_certified_interval_and_the_exact_value() {
        assert_eq!(verdict(0.9, 0.95, None, 0.9), Verdict::Pass);
        assert_eq!(
            verdict(0.7, 0.8, None, 0.8),
            Verdict::Undecided,
            "upper = θ"
        );
        assert_eq!(verdict(0.7, 0.8, None, 0.80001), Verdict::Fail);
        assert_eq!(verdict(0.2, 0.9, None, 0.5), Verdict::Undecided);
        assert_eq!(
            verdict(0.0, 0.0, None, 0.0),
            Verdict::Pass,
            "θ = 0 always passes"
        );
        // Exactly 1/2 against θ = 1/2, where the interval straddles it.
        let (lo, hi) = (0.4999999999999989, 0.5000000000000012);
        assert_eq!(verdict(lo, hi, None, 0.5), Verdict::Undecided);
        assert_eq!(verdict(lo, hi, half(), 0.5), Verdict::Pass);
        assert_eq!(verdict(lo, hi, half(), 0.5000001), Verdict::Fail);
        // A threshold that is no simple fraction falls back on the interval.
        assert_eq!(
            verdict(lo, hi, half(), 0.5 + f64::EPSILON / 2.0),
            Verdict::Undecided
        );
        // An exact value outside the interval is not trusted.
        assert_eq!(verdict(0.6, 0.7, half(), 0.65), Verdict::Undecided);
    }

    #[test]
    fn thresholds_outside_the_unit_interval_are_refused() {
        for bad in [-0.1, 1.0000001, f64::NAN, f64::INFINITY] {
            let e = check_threshold(bad).unwrap_err().to_string();
            assert!(e.contains("[0, 1]"), "{e}");
        }
        assert_eq!(check_threshold(1.0).unwrap(), 1.0);
        assert_eq!(check_threshold(0.0).unwrap(), 0.0);
    }

    #[test]
    fn csv_quotes_what_needs_quoting_and_json_has_the_same_columns() {
        let mut ok = GradeRow::failed("a,b.json", "line 1: \"x\"\nthere");
        ok.verdict = Some(Verdict::Error);
        let good = GradeRow {
            file: "c.json".into(),
            verdict: Some(Verdict::Pass),
            lower: Some(0.1),
            upper: Some(1.0),
            exact: Some("1/10".into()),
            kind: Some("fsc"),
            nodes: Some(3),
            chain_states: Some(9),
            chain_transitions: Some(12),
            error: None,
        };
        let csv = to_csv(&[ok.clone(), good.clone()]);
        assert_eq!(
            csv,
            "file,verdict,lower,upper,exact,kind,nodes,chain_states,chain_transitions,error\n\
             \"a,b.json\",error,,,,,,,,\"line 1: \"\"x\"\"\nthere\"\n\
             c.json,pass,0.1,1,1/10,fsc,3,9,12,\n"
        );
        let doc: serde_json::Value =
            serde_json::from_str(&to_json("m", "F g", Some(0.5), &[ok, good])).unwrap();
        let keys: Vec<&str> = doc["rows"][1]
            .as_object()
            .unwrap()
            .keys()
            .map(String::as_str)
            .collect();
        let mut columns = CSV_COLUMNS.to_vec();
        columns.sort_unstable();
        let mut keys = keys;
        keys.sort_unstable();
        assert_eq!(keys, columns);
        assert_eq!(doc["summary"]["error"], 1);
        assert_eq!(doc["summary"]["pass"], 1);
        assert_eq!(doc["rows"][0]["lower"], serde_json::Value::Null);
    }
}
