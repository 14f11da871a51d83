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
//! action indices); a mismatch is an error naming the sizes, never a panic.

use web_time::Instant;

use super::{prepare, PipelineError};
use crate::automaton::translate::translate;
use crate::automaton::Dra;
use crate::chain::{self, Chain, ChainConfig, ChainError};
use crate::controller::{alpha_file, fsc, Controller, ControllerError};
use crate::ltl;
use crate::model::Pomdp;
use crate::product::reduce::ReduceError;
use crate::product::ProductConfig;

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
    let trimmed = policy_text.trim_start();
    let (controller, kind, built) = if fsc::is_fsc(policy_text) {
        (
            fsc::parse(policy_text, model).map_err(policy_err)?,
            PolicyKind::Fsc,
            None,
        )
    } else {
        let policy = if trimmed.starts_with('<') {
            alpha_file::parse_xml(policy_text)
        } else {
            alpha_file::parse_json(policy_text)
        }
        .map_err(policy_err)?;
        let prepared = prepare(model, formula_text, &config.product)?;
        let problem = &prepared.problem;
        alpha_file::check_shape(
            &policy,
            problem.pomdp.n_states(),
            problem.pomdp.n_actions(),
            problem.pomdp.n_observations(),
        )
        .map_err(policy_err)?;
        let c = super::certify::plan_controller(problem, &policy, model, config.max_beliefs)
            .ok_or_else(|| policy_err(ControllerError::Empty))?;
        let kind = if policy.has_plans() {
            PolicyKind::Plan
        } else {
            PolicyKind::Greedy
        };
        (c, kind, prepared.dra)
    };
    // The automaton `prepare` built, or (for a controller file, or the
    // reachability shortcut, which builds none) a translation of its own.
    let dra = match built {
        Some(dra) => dra,
        None => {
            let formula = ltl::parse(formula_text).map_err(|error| PipelineError::Formula {
                rendered: error.render(formula_text),
                error,
            })?;
            translate(&formula).map_err(|e| PipelineError::Product(ReduceError::from(e)))?
        }
    };
    let keep = controller.reachable_nodes();
    let controller = controller.restrict(&keep);
    let (e, chain) = chain::evaluate(model, &dra, &controller, &config.chain).map_err(chain_err)?;
    let report = EvaluateReport {
        lower: e.lower,
        upper: e.upper,
        kind,
        nodes: controller.nodes.len(),
        chain_states: e.states,
        chain_transitions: e.transitions,
        bsccs: e.bsccs,
        accepting_bsccs: e.accepting_bsccs,
        automaton_states: dra.n_states,
        converged: e.converged,
        exact: e.exact,
        seconds: start.elapsed().as_secs_f64(),
    };
    Ok(Evaluated {
        report,
        controller,
        chain,
        dra,
    })
}
