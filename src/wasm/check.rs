//! A check held between the worker's slices: the automaton, the product (reachability problem)
//! and the solver, stepped by [`Check::step`] so the worker can post progress and see `stop`.

use std::sync::Arc;
use std::time::Duration;

use super::protocol::{ErrorReply, ExportReply, StepReply};
use crate::automaton::{self, Dra};
use crate::model::Pomdp;
use crate::product::{self, ProductConfig, ReachabilityProblem};
use crate::solver::{self, Progress, Solver, SolverConfig, SolverKind, StateBounds};
use serde::Serialize;

/// A prepared or finished check.
pub struct Check {
    /// The formula as given.
    pub formula: String,
    /// The solver's name.
    pub solver_name: String,
    /// The precision asked for.
    pub precision: f64,
    /// The work budget asked for (backups), if any.
    pub max_backups: Option<u64>,
    /// The automaton.
    pub dra: Dra,
    /// The product reachability problem.
    pub problem: Arc<ReachabilityProblem>,
    /// The product POMDP (shared with the solver).
    pub pomdp: Arc<Pomdp>,
    solver: Box<dyn Solver>,
    last: Option<Progress>,
}

/// Product sizes and timings, as the page shows them.
#[derive(Clone, Debug, Serialize)]
pub struct ProductReply {
    /// Automaton states (of the automaton drawn, also when the product
    /// did not need it).
    pub automaton_states: usize,
    /// Whether the pure reachability shortcut built the problem (no
    /// product with the automaton: `stay U goal`, `F goal`).
    pub shortcut: bool,
    /// Explored product states.
    pub product_states: usize,
    /// States of the reachability POMDP (with `done`).
    pub pomdp_states: usize,
    /// Maximal end components.
    pub mecs: usize,
    /// Success states.
    pub success_states: usize,
    /// `Prob0` states.
    pub prob0: usize,
    /// `Prob1` states.
    pub prob1: usize,
    /// Exploration seconds.
    pub product_seconds: f64,
    /// MEC and success seconds.
    pub mec_seconds: f64,
    /// Sound MDP value seconds.
    pub mdp_seconds: f64,
    /// The fully observable MDP's value bounds at b0.
    pub mdp_value: (f64, f64),
    /// Whether the solver's lower bound is one on φ itself (the proxy is exact); otherwise the
    /// bound on φ comes with the certificate (`certify`).
    pub proxy_exact: bool,
}

/// The automaton and product of one formula on the loaded model. A new check of the same formula
/// on the same model (another precision, solver or timeout) reuses them: they do not depend on
/// the solver's settings, and on the large RockSample products they take seconds.
pub struct Product {
    /// The formula as given.
    pub formula: String,
    /// The automaton.
    pub dra: Dra,
    /// The product reachability problem.
    pub problem: Arc<ReachabilityProblem>,
    /// The product POMDP (shared with the solvers).
    pub pomdp: Arc<Pomdp>,
}

impl Product {
    /// The reachability problem of `formula` (parsed: `parsed`) on `model`,
    /// as the command line builds it: the pure reachability shortcut when it
    /// applies ([`product::reduce`]), else the product with `dra`, its
    /// automaton. So the page solves the same problem as `pomcheck check`,
    /// and the same settings give the same numbers; `dra` is kept for the
    /// drawing, the rollouts' automaton states and the certificates.
    pub fn build(
        model: &Pomdp,
        formula: &str,
        parsed: &crate::ltl::Formula,
        dra: Dra,
    ) -> Result<Product, ErrorReply> {
        let config = ProductConfig::default();
        let problem = if parsed.as_reachability().is_some() {
            product::reduce(model, parsed, &config).map_err(|e| ErrorReply::new("product", e))?
        } else {
            product::build(model, &dra, &config).map_err(|e| ErrorReply::new("product", e))?
        };
        Ok(Product {
            formula: formula.to_string(),
            pomdp: Arc::new(problem.pomdp.clone()),
            problem: Arc::new(problem),
            dra,
        })
    }
}

/// The solver's settings as the page sends them, checked before any work is done.
pub struct Settings {
    kind: SolverKind,
    precision: f64,
    timeout_ms: u64,
    max_backups: Option<u64>,
}

impl Settings {
    /// Checks the solver name and the precision.
    pub fn new(solver_name: &str, precision: f64, timeout_ms: u64) -> Result<Settings, ErrorReply> {
        let kind: SolverKind = solver_name
            .parse()
            .map_err(|e| ErrorReply::new("solver", e))?;
        if !(precision.is_finite() && precision >= 0.0) {
            return Err(ErrorReply::new(
                "solver",
                format!("precision {precision} is not a non-negative number"),
            ));
        }
        Ok(Settings {
            kind,
            precision,
            timeout_ms,
            max_backups: None,
        })
    }

    /// The same settings with a budget of backups (see [`SolverConfig::max_backups`]).
    pub fn with_max_backups(self, max_backups: Option<u64>) -> Settings {
        Settings {
            max_backups,
            ..self
        }
    }
}

impl Check {
    /// Creates the solver on `product`.
    pub fn new(product: &Product, settings: &Settings) -> Result<Check, ErrorReply> {
        let problem = &product.problem;
        let bounds = StateBounds {
            upper: Some(problem.state_upper.clone()),
            lower: Some(problem.state_lower.clone()),
        };
        let config = SolverConfig {
            precision: settings.precision,
            timeout: Some(settings.timeout_ms as f64 / 1000.0),
            max_backups: settings.max_backups,
            ..SolverConfig::default()
        };
        let solver = solver::create(settings.kind, product.pomdp.clone(), bounds, config)
            .map_err(|e| ErrorReply::new("solver", e))?;
        Ok(Check {
            formula: product.formula.clone(),
            solver_name: settings.kind.to_string(),
            precision: settings.precision,
            max_backups: settings.max_backups,
            dra: product.dra.clone(),
            problem: problem.clone(),
            pomdp: product.pomdp.clone(),
            solver,
            last: None,
        })
    }

    /// The product's sizes and timings.
    pub fn product_reply(&self) -> ProductReply {
        let s = &self.problem.stats;
        ProductReply {
            automaton_states: self.dra.n_states,
            shortcut: s.shortcut,
            product_states: s.product_states,
            pomdp_states: self.problem.pomdp.n_states(),
            mecs: s.mecs,
            success_states: s.success_states,
            prob0: s.prob0,
            prob1: s.prob1,
            product_seconds: s.product_seconds,
            mec_seconds: s.mec_seconds,
            mdp_seconds: s.mdp_seconds,
            mdp_value: self.problem.mdp_value(),
            proxy_exact: self.problem.proxy_exact,
        }
    }

    /// Runs the solver for about `budget_ms`.
    pub fn step(&mut self, budget_ms: f64) -> StepReply {
        let budget = Duration::from_secs_f64(budget_ms.clamp(1.0, 10_000.0) / 1000.0);
        let p = if self.last.as_ref().is_some_and(|p| p.stop.is_some()) {
            self.solver.progress()
        } else {
            self.solver.step(budget)
        };
        let reply = step_reply(&p);
        self.last = Some(p);
        reply
    }

    /// The policy of the lower bound.
    pub fn policy(&self) -> solver::AlphaPolicy {
        self.solver.policy()
    }

    /// The last progress, or the solver's current one.
    pub fn progress(&self) -> Progress {
        self.last.clone().unwrap_or_else(|| self.solver.progress())
    }

    /// A file for download.
    pub fn export(&self, what: &str, model_name: &str) -> Result<ExportReply, ErrorReply> {
        let file = |filename: &str, mime: &str, text: String| ExportReply {
            filename: filename.to_string(),
            mime: mime.to_string(),
            text,
        };
        Ok(match what {
            "hoa" => file("automaton.hoa", "text/plain", automaton::hoa::to_hoa(&self.dra)),
            "dot" => file("automaton.dot", "text/vnd.graphviz", automaton::dot::to_dot(&self.dra)),
            "product" => file("product.pomdp", "text/plain", crate::model::cassandra::write(&self.problem.pomdp)),
            "policy_xml" => file("product.policy", "application/xml", solver::policy_xml::write(&self.policy())),
            "policy_json" => {
                let policy = self.policy();
                let vectors: Vec<_> = policy
                    .vectors
                    .iter()
                    .map(|v| PolicyVectorJson { action: v.action, action_name: self.pomdp.actions.get(v.action as usize).cloned().unwrap_or_default(), values: &v.values })
                    .collect();
                let json = PolicyJson { states: &self.pomdp.states, vectors };
                file("policy.json", "application/json", serde_json::to_string(&json).unwrap_or_default())
            }
            "result_json" => {
                let p = self.progress();
                let json = ResultJson {
                    model: model_name,
                    formula: &self.formula,
                    solver: &self.solver_name,
                    precision: self.precision,
                    progress: step_reply(&p),
                    product: self.product_reply(),
                };
                file("result.json", "application/json", serde_json::to_string_pretty(&json).unwrap_or_default())
            }
            other => return Err(ErrorReply::new("export", format!("unknown export `{other}` (expected hoa, dot, product, policy_json, policy_xml or result_json)"))),
        })
    }
}

#[derive(Serialize)]
struct PolicyVectorJson<'a> {
    action: u32,
    action_name: String,
    values: &'a [f64],
}

#[derive(Serialize)]
struct PolicyJson<'a> {
    states: &'a [String],
    vectors: Vec<PolicyVectorJson<'a>>,
}

#[derive(Serialize)]
struct ResultJson<'a> {
    model: &'a str,
    formula: &'a str,
    solver: &'a str,
    precision: f64,
    progress: StepReply,
    product: ProductReply,
}

/// The protocol's view of a progress.
pub fn step_reply(p: &Progress) -> StepReply {
    StepReply {
        lower: p.lower,
        upper: p.upper,
        alpha_vectors: p.alpha_vectors,
        belief_points: p.belief_points,
        elapsed: p.elapsed,
        backups: p.backups,
        done: p.stop.is_some(),
        reason: p.stop.map_or(String::new(), |r| r.name().to_string()),
    }
}
