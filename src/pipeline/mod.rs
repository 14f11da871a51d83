//! The whole pipeline as one call: model + formula → product → solver → bounds and policy.
//!
//! `cli check`, the web worker and the benchmark runner all go through here, so they cannot
//! disagree on what a check is. Two stages:
//!
//! 1. [`prepare`]: parse the formula (Spot syntax, errors rendered with a caret), then
//!    [`crate::product::reduce`](fn@crate::product::reduce): the pure reachability shortcut for `F p` / `p U q` with
//!    propositional `p`, `q` over state labels, else translation to a Rabin automaton, product,
//!    maximal end components and success states. The result is the reachability problem at
//!    discount 1 with sound per-state MDP bounds.
//! 2. [`solve_prepared`] (or [`check`] for both): runs the chosen solver with those state bounds
//!    until `upper − lower ≤ precision` at `b0` or the timeout, and returns a [`CheckReport`]
//!    (plain data) and the lower-bound α-vector policy.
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
use std::time::Duration;

use web_time::Instant;

pub mod certify;
pub mod evaluate;

pub use certify::{certify, Candidate, Certificate, CertifyConfig, SupportStats};
pub use evaluate::{evaluate, EvaluateConfig, EvaluateReport, Evaluated, PolicyKind};

use crate::automaton::Dra;
use crate::ltl::{self, Formula, ParseError};
use crate::model::Pomdp;
use crate::product::reduce::{reduce_with_automaton, ReduceError};
use crate::product::{ProductConfig, ReachabilityProblem};
use crate::solver::{self, AlphaPolicy, SolverConfig, SolverError, SolverKind, StateBounds};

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
    /// Limits of the certified lower bound on φ ([`certify`](fn@certify)).
    pub certify: CertifyConfig,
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
    /// Seconds spent parsing, translating and building the product.
    pub seconds: f64,
}

/// What a check found (plain data; front ends serialise it).
#[derive(Clone, Debug, PartialEq)]
pub struct CheckReport {
    /// A certified lower bound on `Pr^max(b0 ⊨ φ)` (on the discounted value
    /// with [`CheckConfig::discount`]): the value of a named controller.
    pub lower: f64,
    /// A certified upper bound on `Pr^max(b0 ⊨ φ)` (the proxy's).
    pub upper: f64,
    /// The reachability proxy's certified lower bound (a bound on φ only when
    /// `proxy_exact`).
    pub proxy_lower: f64,
    /// Whether reaching success implies φ whatever the agent does next.
    pub proxy_exact: bool,
    /// Which controller achieved `lower`.
    pub lower_source: String,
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
    /// The problem that was solved (with the discount the solver used).
    pub prepared: Prepared,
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
        problem,
        dra,
        model: Arc::new(pomdp.clone()),
        seconds: start.elapsed().as_secs_f64(),
    })
}

/// Checks the settings before any work is done.
fn validate(config: &CheckConfig) -> Result<(), PipelineError> {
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

/// Runs the solver on a prepared problem.
pub fn solve_prepared(
    mut prepared: Prepared,
    config: &CheckConfig,
) -> Result<Checked, PipelineError> {
    validate(config)?;
    if let Some(g) = config.discount {
        prepared.problem.pomdp.discount = g;
    }
    let problem = &prepared.problem;
    let bounds = StateBounds {
        upper: Some(problem.state_upper.clone()),
        lower: Some(problem.state_lower.clone()),
    };
    let solver_config = SolverConfig {
        precision: config.precision,
        timeout: config.timeout,
        seed: config.seed,
        max_grid_points: config.max_grid_points,
        max_backups: config.max_backups,
        ..SolverConfig::default()
    };
    let start = Instant::now();
    let pomdp = Arc::new(problem.pomdp.clone());
    let mut s = solver::create(config.solver, pomdp, bounds, solver_config.clone())?;
    let progress = loop {
        let p = s.step(Duration::from_millis(250));
        if p.stop.is_some() {
            break p;
        }
    };
    let policy = s.policy();
    let solve_seconds = start.elapsed().as_secs_f64();
    let stats = &problem.stats;
    let stop = progress.stop.map_or("running", |r| r.name());
    // The value is a probability (a discounted one when γ < 1), so [0, 1] bounds it: clipping
    // the certified bounds to it only tightens them (it removes rounding margins below 0 and
    // above 1, e.g. a printed "-0.000000").
    let (proxy_lower, upper) = (progress.lower.max(0.0), progress.upper.min(1.0));
    let certificate = if problem.pomdp.discount < 1.0 {
        // Bounds on the discounted success value: the proxy's plan value is
        // the lower bound asked for; φ itself is not what is bounded.
        Certificate {
            lower: proxy_lower,
            source: "proxy plan (discounted)".into(),
            proxy_lower,
            proxy_exact: problem.proxy_exact,
            controller: None,
            used: Vec::new(),
            chain_states: 0,
            seconds: 0.0,
            candidates: Vec::new(),
            supports: None,
        }
    } else {
        let mut certify_config = config.certify.clone();
        if certify_config.planner.is_none() {
            // Plan towards winning supports with the check's own settings,
            // capped so that a check with no timeout still ends.
            // With a work budget the planner gets the same budget and no
            // clock, so the run reproduces.
            let timeout = match config.max_backups {
                Some(_) => config.timeout,
                None => Some(config.timeout.unwrap_or(10.0).min(30.0)),
            };
            certify_config.planner = Some(SolverConfig {
                timeout,
                ..solver_config.clone()
            });
        }
        certify(
            &prepared.model,
            prepared.dra.as_ref(),
            problem,
            &policy,
            proxy_lower,
            &certify_config,
        )
    };
    let lower = certificate.lower;
    debug_assert!(
        certificate.lower <= upper + 1e-9,
        "certified lower {} above upper {upper}",
        certificate.lower
    );
    let report = CheckReport {
        lower,
        upper,
        proxy_lower,
        proxy_exact: certificate.proxy_exact,
        lower_source: certificate.source.clone(),
        chain_states: certificate.chain_states,
        certify_seconds: certificate.seconds,
        gap: upper - lower,
        alpha_vectors: progress.alpha_vectors,
        belief_points: progress.belief_points,
        automaton_states: stats.automaton_states,
        product_states: stats.product_states,
        problem_states: problem.pomdp.n_states(),
        success_states: stats.success_states,
        mec_seconds: stats.mec_seconds,
        prepare_seconds: prepared.seconds,
        solve_seconds,
        total_seconds: prepared.seconds + solve_seconds + certificate.seconds,
        converged: upper - lower <= config.precision,
        stop,
        shortcut: stats.shortcut,
        mdp_upper: problem.mdp_value().1,
        discount: problem.pomdp.discount,
        solver: config.solver.to_string(),
        backups: progress.backups,
    };
    Ok(Checked {
        report,
        certificate,
        policy,
        prepared,
    })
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
