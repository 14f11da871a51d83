//! The whole pipeline: model + formula → product → solver → certified bounds and policy.
//!
//! `cli check`, `bench`, `table`, the figures and the web worker all go through here, so they
//! cannot disagree on what a check is. Two stages:
//!
//! 1. [`prepare`]: parse the formula (Spot syntax, errors rendered with a caret), then
//!    [`crate::product::reduce`](fn@crate::product::reduce): the pure reachability shortcut for `F p` / `p U q` with
//!    propositional `p`, `q` over state labels, else translation to a Rabin automaton, product,
//!    maximal end components and success states. The result is the reachability problem at
//!    discount 1 with sound per-state MDP bounds; it does not depend on the solver's settings,
//!    so callers keep it for the next check of the same formula.
//! 2. A [`Check`] on it ([`check`](mod@check)): the solver stepped until it stops, then the certified
//!    lower bound on φ ([`certify`](fn@certify)), then a [`CheckReport`] (plain data). [`solve_prepared`],
//!    [`check_full`] and [`check`](fn@check) run one to its end.
//!
//! Cost: that of the stages; the solver dominates except on the large RockSample products,
//! where the MEC decomposition is a visible share (the report times each stage).
//!
//! **Discount override.** [`CheckConfig::discount`] replaces the reachability problem's discount 1
//! by `γ < 1`, the setting the paper's reference code actually ran (Bouton et al., AAAI 2020,
//! reference implementation at γ = 0.999). The bounds are then bounds on the *discounted*
//! success value, which is at most the undiscounted one, so the product's state upper bounds stay
//! sound and are still passed. The rejected alternative — always discounting — would give neither
//! bound on `Pr^max(b0 ⊨ φ)`.

use std::sync::Arc;

use web_time::Instant;

pub mod certify;
pub mod check;
pub mod evaluate;

pub use certify::{
    certify, Candidate, CandidateError, Certificate, CertifyConfig, SearchStats, Source,
    SupportStats, UpperSource,
};
pub use check::{Check, CheckProgress, Stage};
pub use evaluate::{evaluate, EvaluateConfig, EvaluateReport, Evaluated, PolicyKind};

use crate::automaton::Dra;
use crate::ltl::{self, Formula, ParseError};
use crate::model::Pomdp;
use crate::product::reduce::{reduce_with_automaton, ReduceError};
use crate::product::{ProductConfig, ReachabilityProblem};
use crate::solver::{AlphaPolicy, SolverConfig, SolverError, SolverKind};

/// Settings of a full check.
#[derive(Clone, Debug, PartialEq)]
pub struct CheckConfig {
    /// Which solver to run (default SARSOP).
    pub solver: SolverKind,
    /// Stop at `upper − lower ≤ precision` at `b0` (default `1e-3`); 0 needs a timeout.
    pub precision: f64,
    /// Seconds for the solver (its initialisation included); `None` for none.
    pub timeout: Option<f64>,
    /// `None`: the reachability problem at discount 1 (the default, and the only setting in
    /// which the bounds are bounds on `Pr^max(b0 ⊨ φ)`); `Some(γ)` with `0 < γ ≤ 1`: solve the
    /// discounted success value instead.
    pub discount: Option<f64>,
    /// Limits of the product construction.
    pub product: ProductConfig,
    /// Seed for the solver's random choices.
    pub seed: u64,
    /// The most grid points Lovejoy's solver may build (see
    /// [`SolverConfig::max_grid_points`]).
    pub max_grid_points: usize,
    /// Stop the solver after this many backups (see [`SolverConfig::max_backups`]).
    pub max_backups: Option<u64>,
    /// Bytes the solver's growing structures may hold (see
    /// [`SolverConfig::memory`]; default [`crate::solver::DEFAULT_MEMORY`]).
    pub memory: Option<u64>,
    /// Limits of the certified lower bound on φ ([`certify`](fn@certify)).
    pub certify: CertifyConfig,
}

impl CheckConfig {
    /// The solver's settings of this check (its timeout is [`Check`]'s to set).
    pub fn solver_config(&self) -> SolverConfig {
        SolverConfig {
            precision: self.precision,
            timeout: self.timeout,
            seed: self.seed,
            max_grid_points: self.max_grid_points,
            max_backups: self.max_backups,
            memory: self.memory,
            ..SolverConfig::default()
        }
    }
}

impl Default for CheckConfig {
    fn default() -> CheckConfig {
        CheckConfig {
            solver: SolverKind::Sarsop,
            precision: 1e-3,
            timeout: None,
            discount: None,
            product: ProductConfig::default(),
            seed: 0,
            max_grid_points: SolverConfig::default().max_grid_points,
            max_backups: None,
            memory: SolverConfig::default().memory,
            certify: CertifyConfig::default(),
        }
    }
}

/// Why a check failed; each variant names its stage.
#[derive(Debug, thiserror::Error)]
pub enum PipelineError {
    /// The formula does not parse; the message shows the formula and a caret.
    #[error("formula: {rendered}")]
    Formula {
        /// The parse error.
        error: ParseError,
        /// The error rendered under the formula text.
        rendered: String,
    },
    /// The model and the formula do not fit together, or the product is too large.
    #[error("product: {0}")]
    Product(#[from] ReduceError),
    /// The solver refused the problem or the settings.
    #[error("solver: {0}")]
    Solver(#[from] SolverError),
    /// The policy file does not parse or does not fit the model.
    #[error("policy: {0}")]
    Policy(#[from] crate::controller::ControllerError),
    /// The controller's chain could not be built (too large).
    #[error("evaluation: {0}")]
    Chain(crate::chain::ChainError),
    /// A setting of [`CheckConfig`] is invalid.
    #[error("config: {0}")]
    Config(String),
}

/// The reachability problem of a formula on a model, ready to solve.
#[derive(Clone, Debug)]
pub struct Prepared {
    /// The parsed formula.
    pub formula: Formula,
    /// The reachability problem (discount 1, product states then `done`).
    pub problem: ReachabilityProblem,
    /// The automaton of the formula (`None` when the reachability shortcut
    /// applied).
    pub dra: Option<Dra>,
    /// The model the problem was built from (controllers act on it).
    pub model: Arc<Pomdp>,
    /// `problem.pomdp`, shared with the solvers (made once, so checks of the same prepared
    /// problem with other settings copy nothing).
    pub pomdp: Arc<Pomdp>,
    /// Seconds spent parsing, translating and building the product.
    pub seconds: f64,
}

impl Prepared {
    /// Whether the proxy's lower bound is a lower bound on φ itself (the reachability
    /// shortcut, or a product whose success states are closed and accepting), so no
    /// certificate needs to evaluate controllers.
    pub fn proxy_exact(&self) -> bool {
        self.problem.proxy_exact || self.dra.is_none()
    }
}

/// What a check found (plain data; front ends serialise it).
#[derive(Clone, Debug, PartialEq)]
pub struct CheckReport {
    /// A certified lower bound on `Pr^max(b0 ⊨ φ)` (on the discounted value
    /// with [`CheckConfig::discount`]): the value of a named controller.
    pub lower: f64,
    /// A certified upper bound on `Pr^max(b0 ⊨ φ)`: the smaller of the
    /// proxy's and φ's own ([`Certificate::upper_source`]).
    pub upper: f64,
    /// The reachability proxy's certified lower bound (a bound on φ only when
    /// `proxy_exact`).
    pub proxy_lower: f64,
    /// Whether reaching success implies φ whatever the agent does next.
    pub proxy_exact: bool,
    /// Which controller achieved `lower`.
    pub lower_source: String,
    /// Which bound `upper` is (`proxy`, `safety fixpoint`, `backups on φ`).
    pub upper_source: String,
    /// States of that controller's Markov chain (0 when none was built).
    pub chain_states: usize,
    /// Seconds spent certifying the lower bound (supports and chains).
    pub certify_seconds: f64,
    /// `upper − lower`.
    pub gap: f64,
    /// α-vectors of the lower-bound policy.
    pub alpha_vectors: usize,
    /// Belief points the bounds rest on.
    pub belief_points: usize,
    /// States of the Rabin automaton (0 when the shortcut applied).
    pub automaton_states: usize,
    /// Explored product states (`done` not counted).
    pub product_states: usize,
    /// States of the reachability POMDP the solver saw (`done` counted).
    pub problem_states: usize,
    /// Success states among the explored product states.
    pub success_states: usize,
    /// Seconds for MECs, success states, `Prob0`/`Prob1` (the paper's "MEC" column).
    pub mec_seconds: f64,
    /// Seconds for preparation (parse, translate, product, MEC, MDP bounds).
    pub prepare_seconds: f64,
    /// Seconds in the solver (initialisation included).
    pub solve_seconds: f64,
    /// `prepare_seconds + solve_seconds`.
    pub total_seconds: f64,
    /// Whether the gap closed to the precision.
    pub converged: bool,
    /// Why the solver stopped (`converged`, `timeout`, `stalled`, `stopped`).
    pub stop: &'static str,
    /// Whether the pure reachability shortcut applied.
    pub shortcut: bool,
    /// The sound fully observable MDP upper bound at `b0`.
    pub mdp_upper: f64,
    /// The discount the solver used (1 unless overridden).
    pub discount: f64,
    /// The solver's name.
    pub solver: String,
    /// Backups the solver performed.
    pub backups: u64,
}

/// A finished check: the report, the policy and the problem it acts on.
#[derive(Clone, Debug)]
pub struct Checked {
    /// The numbers.
    pub report: CheckReport,
    /// The certified lower bound, with the controller behind it.
    pub certificate: Certificate,
    /// The lower-bound policy, over the states of `prepared.problem.pomdp`.
    pub policy: AlphaPolicy,
    /// The problem that was solved (at discount 1; the discount the solver used is in the
    /// report).
    pub prepared: Arc<Prepared>,
}

/// Parses `formula_text` and reduces `pomdp` to its reachability problem.
pub fn prepare(
    pomdp: &Pomdp,
    formula_text: &str,
    config: &ProductConfig,
) -> Result<Prepared, PipelineError> {
    let start = Instant::now();
    let formula = ltl::parse(formula_text).map_err(|error| PipelineError::Formula {
        rendered: error.render(formula_text),
        error,
    })?;
    let (problem, dra) = reduce_with_automaton(pomdp, &formula, config)?;
    Ok(Prepared {
        formula,
        pomdp: Arc::new(problem.pomdp.clone()),
        problem,
        dra,
        model: Arc::new(pomdp.clone()),
        seconds: start.elapsed().as_secs_f64(),
    })
}

/// Checks the settings before any work is done.
pub(crate) fn validate(config: &CheckConfig) -> Result<(), PipelineError> {
    if config.precision.is_nan() || config.precision < 0.0 {
        return Err(SolverError::BadPrecision {
            precision: config.precision,
        }
        .into());
    }
    if let Some(t) = config.timeout {
        if t.is_nan() || t < 0.0 || t.is_infinite() {
            return Err(SolverError::BadTimeout { timeout: t }.into());
        }
    }
    if config.precision == 0.0 && config.timeout.is_none() && config.max_backups.is_none() {
        return Err(SolverError::ZeroPrecisionNeedsTimeout.into());
    }
    if let Some(g) = config.discount {
        if g.is_nan() || g <= 0.0 || g > 1.0 {
            return Err(PipelineError::Config(format!(
                "discount {g} is not in (0, 1]"
            )));
        }
    }
    Ok(())
}

/// Runs a [`Check`] on a prepared problem to its end.
pub fn solve_prepared(prepared: Prepared, config: &CheckConfig) -> Result<Checked, PipelineError> {
    Ok(Check::new(Arc::new(prepared), config)?.finish())
}

/// Prepares and solves: the report, the policy and the problem.
pub fn check_full(
    pomdp: &Pomdp,
    formula_text: &str,
    config: &CheckConfig,
) -> Result<Checked, PipelineError> {
    validate(config)?;
    let prepared = prepare(pomdp, formula_text, &config.product)?;
    solve_prepared(prepared, config)
}

/// Bounds on `Pr^max(b0 ⊨ φ)` for `formula_text` on `pomdp`.
pub fn check(
    pomdp: &Pomdp,
    formula_text: &str,
    config: &CheckConfig,
) -> Result<CheckReport, PipelineError> {
    check_full(pomdp, formula_text, config).map(|c| c.report)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::load::load_model;

    #[test]
    fn a_bad_formula_names_its_column() {
        let m = load_model("gridworld:3").unwrap();
        let e = prepare(&m, "A U", &ProductConfig::default()).unwrap_err();
        let text = e.to_string();
        assert!(text.starts_with("formula: column"), "{text}");
        assert!(text.contains('^'), "{text}");
    }

    #[test]
    fn settings_are_checked_first() {
        let m = load_model("gridworld:3").unwrap();
        let bad = |c: CheckConfig| check(&m, "F A", &c).unwrap_err().to_string();
        let zero = CheckConfig {
            precision: 0.0,
            ..CheckConfig::default()
        };
        assert!(bad(zero).contains("precision 0 needs a timeout"));
        let discount = CheckConfig {
            discount: Some(1.5),
            ..CheckConfig::default()
        };
        assert!(bad(discount).contains("discount 1.5"));
    }
}
