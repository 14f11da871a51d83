//! The certified lower bound on `Pr^max(b0 ⊨ φ)` itself: the best of several
//! finite-state controllers, each evaluated exactly.
//!
//! The solver's lower bound is the value of a plan on the *reachability
//! problem* (the proxy). It bounds `Pr^max(φ)` only when reaching success
//! implies φ whatever happens next ([`ReachabilityProblem::proxy_exact`]:
//! guarantee formulas, the paper's three domains); otherwise the agent may
//! be unable to stay in an accepting end component it cannot see, and the
//! proxy overstates φ ("guess": proxy 1, truth ½). So [`certify`]:
//!
//! - when the proxy is exact, takes the proxy's lower bound (the plan's
//!   value; reaching success is satisfying φ) — no chain is built, so
//!   Table 1 stays as cheap as it was. On PRISM models, whose formulas carry
//!   `G !"__disabled"`, the proxy is exact among the enabled actions when
//!   the agent sees which are disabled ([`ReachabilityProblem::avoid_disabled`]);
//!   the named controller is then the plan with disabled actions replaced
//!   (`proxy plan, disabled actions replaced`: [`controller::avoid_disabled`]
//!   says why it is worth at least the plan's value);
//! - otherwise evaluates, with [`crate::chain`], the controllers
//!   1. `plan`: the solver's plan from `b0` (α-vector links; a greedy
//!      policy's explored belief controller when there are none),
//!   2. `plan+supports`: the same plan, switching to the almost-sure winning
//!      support strategy ([`crate::support`]) once the belief support is
//!      winning for some Rabin pair,
//!   3. `uniform`: the memoryless uniform random strategy,
//!   4. `always <a>` for each action (when there are at most 16),
//!   5. `support plan`: when some belief support is winning but the initial
//!      one is not, SARSOP's plan on the problem "reach a winning support"
//!      ([`crate::support::plan`]), switching to the support strategy there,
//!
//!   cheapest first; `plan` only when `plan+supports` could not be evaluated
//!   (it is never worse), and `support plan` (a solver run) only when the
//!   others fall short of the proxy's own lower bound; nothing after the
//!   memoryless ones once one of them meets the MDP's upper bound at `b0`
//!   (no controller can do better),
//!
//!   and reports the best certified value and which controller achieved it.
//!   A controller whose chain exceeds the limits is skipped with its error
//!   recorded; with none evaluated the certified lower bound is 0.
//!
//! The upper bound stays the proxy's certified upper bound (sound for every
//! formula, `ltl-semantics.md` §1). Cost: the support exploration plus one
//! chain per candidate; memoryless chains have at most `|S × Q|` states.

use web_time::Instant;

use crate::automaton::Dra;
use crate::chain::{self, ChainConfig};
use crate::controller::{self, Controller};
use crate::model::Pomdp;
use crate::product::ReachabilityProblem;
use crate::solver::{self, AlphaPolicy, SolverConfig, SolverKind, StateBounds};
use crate::support::{self, SupportConfig};

/// Limits of the certification.
#[derive(Clone, Debug, PartialEq)]
pub struct CertifyConfig {
    /// Limits and precision of each chain.
    pub chain: ChainConfig,
    /// Caps of the support exploration.
    pub supports: SupportConfig,
    /// Belief nodes of a greedy policy's controller (default 10,000).
    pub max_greedy_beliefs: usize,
    /// Evaluate the controllers even when the proxy is exact (for reports
    /// and benchmarks; default off).
    pub always_evaluate: bool,
    /// The solver settings for planning towards winning supports
    /// ([`crate::support::plan`]); `None` skips that candidate. Set by
    /// [`super::solve_prepared`] from the check's own settings.
    pub planner: Option<SolverConfig>,
    /// The most states of the support-augmented problem (default 200,000).
    pub max_planning_states: usize,
}

impl Default for CertifyConfig {
    fn default() -> CertifyConfig {
        CertifyConfig {
            chain: ChainConfig::default(),
            supports: SupportConfig::default(),
            max_greedy_beliefs: 10_000,
            always_evaluate: false,
            planner: None,
            max_planning_states: 200_000,
        }
    }
}

/// One evaluated controller.
#[derive(Clone, Debug, PartialEq)]
pub struct Candidate {
    /// Its name (`plan`, `plan+supports`, `uniform`, `always a`).
    pub name: String,
    /// The certified interval of its satisfaction probability, when
    /// evaluated.
    pub value: Option<(f64, f64)>,
    /// Its chain's states (0 when not built).
    pub chain_states: usize,
    /// Its nodes.
    pub nodes: usize,
    /// Seconds to build and evaluate it.
    pub seconds: f64,
    /// Why it could not be evaluated.
    pub error: Option<String>,
}

/// What the support analysis found.
#[derive(Clone, Debug, PartialEq)]
pub struct SupportStats {
    /// Reachable supports built.
    pub supports: usize,
    /// Winning supports per Rabin pair.
    pub winning: Vec<usize>,
    /// Whether the initial support is almost-surely winning.
    pub initial_wins: bool,
    /// Whether a cap was hit (supports beyond it count as not winning).
    pub truncated: bool,
    /// Seconds.
    pub seconds: f64,
}

/// The certified lower bound on `Pr^max(b0 ⊨ φ)` and where it comes from.
#[derive(Clone, Debug, PartialEq)]
pub struct Certificate {
    /// A certified lower bound on `Pr^max(b0 ⊨ φ)`.
    pub lower: f64,
    /// The controller that achieved it (`proxy plan` when the proxy is
    /// exact, `none` when nothing was certified).
    pub source: String,
    /// The reachability problem's own lower bound.
    pub proxy_lower: f64,
    /// Whether the proxy's lower bound is a lower bound on φ.
    pub proxy_exact: bool,
    /// The controller behind `lower`, restricted to the nodes its chain
    /// visits (the plan's controller when the proxy is exact).
    pub controller: Option<Controller>,
    /// The `(node, action, observation)` moves of `controller` with positive
    /// probability (empty when no chain was built).
    pub used: Vec<(u32, u32, u32)>,
    /// States of the winning candidate's chain (0 when none was built).
    pub chain_states: usize,
    /// Seconds spent on supports and chains.
    pub seconds: f64,
    /// Every controller evaluated.
    pub candidates: Vec<Candidate>,
    /// The support analysis, when it ran.
    pub supports: Option<SupportStats>,
}

impl Certificate {
    /// The certificate of a discounted check: the bounds are on the discounted success value,
    /// the proxy's plan value is the lower bound asked for, and φ itself is not what is bounded.
    pub fn discounted(proxy_lower: f64, proxy_exact: bool) -> Certificate {
        Certificate {
            lower: proxy_lower,
            source: "proxy plan (discounted)".into(),
            proxy_lower,
            proxy_exact,
            controller: None,
            used: Vec::new(),
            chain_states: 0,
            seconds: 0.0,
            candidates: Vec::new(),
            supports: None,
        }
    }
}

/// The plan's controller: α-vector links from the best vector at `b0`, or
/// the greedy policy's explored beliefs.
pub fn plan_controller(
    problem: &ReachabilityProblem,
    policy: &AlphaPolicy,
    model: &Pomdp,
    max_greedy_beliefs: usize,
) -> Option<Controller> {
    if policy.vectors.is_empty() {
        return None;
    }
    let (n_a, n_o) = (model.n_actions(), model.n_observations());
    if policy.has_plans() {
        let start = policy.best(&problem.pomdp.initial)?;
        controller::from_plan(policy, start, n_a, n_o)
    } else {
        Some(controller::greedy(
            &problem.pomdp,
            policy,
            n_o,
            max_greedy_beliefs,
        ))
    }
}

/// The certified lower bound for a solved problem (see the module doc).
/// `dra` is the automaton of φ (`None` for the reachability shortcut, which
/// is always exact); `proxy_lower` the solver's certified lower bound at
/// `b0`.
pub fn certify(
    model: &Pomdp,
    dra: Option<&Dra>,
    problem: &ReachabilityProblem,
    policy: &AlphaPolicy,
    proxy_lower: f64,
    config: &CertifyConfig,
) -> Certificate {
    let start = Instant::now();
    let exact = problem.proxy_exact || dra.is_none();
    // The plan's controller: always when the α-vectors carry plan links
    // (cheap); a greedy policy's belief exploration only when it is evaluated.
    let plan = if policy.has_plans() || !exact || config.always_evaluate {
        plan_controller(problem, policy, model, config.max_greedy_beliefs)
    } else {
        None
    };
    let mut cert = Certificate {
        lower: 0.0,
        source: "none".into(),
        proxy_lower,
        proxy_exact: exact,
        controller: None,
        used: Vec::new(),
        chain_states: 0,
        seconds: 0.0,
        candidates: Vec::new(),
        supports: None,
    };
    if exact {
        cert.lower = proxy_lower.max(0.0);
        match &problem.avoid_disabled {
            // Exact among the enabled actions only: the named controller is
            // the plan with disabled actions replaced, worth at least as
            // much (`controller::enabled`).
            Some(disabled) => {
                cert.source = "proxy plan, disabled actions replaced".into();
                cert.controller = plan
                    .as_ref()
                    .map(|c| controller::avoid_disabled(c, disabled));
            }
            _ => {
                cert.source = "proxy plan".into();
                cert.controller = plan.clone();
            }
        }
    }
    let Some(dra) = dra else {
        cert.seconds = start.elapsed().as_secs_f64();
        return cert;
    };
    if exact && !config.always_evaluate {
        cert.seconds = start.elapsed().as_secs_f64();
        return cert;
    }
    let (n_a, n_o) = (model.n_actions(), model.n_observations());
    let run = |name: &str, c: Result<Controller, String>, made: f64, cert: &mut Certificate| {
        let t = Instant::now();
        let mut cand = Candidate {
            name: name.to_string(),
            value: None,
            chain_states: 0,
            nodes: 0,
            seconds: 0.0,
            error: None,
        };
        let mut evaluated = false;
        match c {
            Err(e) => cand.error = Some(e),
            Ok(c) => {
                cand.nodes = c.nodes.len();
                match chain::evaluate(model, dra, &c, &config.chain) {
                    Err(e) => cand.error = Some(e.to_string()),
                    Ok((e, ch)) => {
                        evaluated = true;
                        cand.value = Some((e.lower, e.upper));
                        cand.chain_states = e.states;
                        if e.lower > cert.lower || cert.source == "none" {
                            adopt(cert, name, &c, &ch, e.lower, e.states);
                        }
                    }
                }
            }
        }
        cand.seconds = made + t.elapsed().as_secs_f64();
        cert.candidates.push(cand);
        evaluated
    };
    // Cheap first: the memoryless strategies (chains of at most |S × Q|).
    let uniform: Vec<(u32, f64)> = (0..n_a as u32).map(|a| (a, 1.0 / n_a as f64)).collect();
    run(
        "uniform",
        Ok(controller::memoryless(uniform, n_a, n_o)),
        0.0,
        &mut cert,
    );
    if n_a <= 16 {
        for a in 0..n_a as u32 {
            let name = format!("always {}", model.actions[a as usize]);
            run(
                &name,
                Ok(controller::memoryless(vec![(a, 1.0)], n_a, n_o)),
                0.0,
                &mut cert,
            );
        }
    }
    // No controller beats the MDP's upper bound: once one meets it, the
    // search ends (gridworld:10 `GF A & GF B`: `uniform` is optimal, and the
    // support exploration and the plan's chain cost seconds for nothing).
    // (Within 1e-9: both are outward rounded, and stopping decides only what
    // else is tried, never what is claimed.)
    if cert.lower >= problem.mdp_value().1 - 1e-9 {
        cert.seconds = start.elapsed().as_secs_f64();
        return cert;
    }
    // The plan with the support strategy once winning: never worse than the
    // plan alone (the support strategy wins surely where it takes over), so
    // the plan alone is evaluated only when this one cannot be.
    let t = Instant::now();
    let supports = support::winning(model, dra, &config.supports);
    let made = t.elapsed().as_secs_f64();
    let mut combined_done = false;
    match &supports {
        Ok(sup) => {
            cert.supports = Some(SupportStats {
                supports: sup.len(),
                winning: (0..dra.pairs.len()).map(|i| sup.winning_count(i)).collect(),
                initial_wins: sup.initial_wins(),
                truncated: sup.truncated,
                seconds: sup.seconds,
            });
            if let Some(plan) = &plan {
                let combined = sup.combine(plan, config.supports.max_nodes).ok_or_else(|| {
                    format!("more than {} controller nodes", config.supports.max_nodes)
                });
                combined_done = run("plan+supports", combined, made, &mut cert);
            } else if let Some(s) = sup.strategy() {
                run("support strategy", Ok(s), made, &mut cert);
            }
        }
        Err(e) => {
            run("plan+supports", Err(e.to_string()), made, &mut cert);
        }
    }
    if !combined_done {
        if let Some(plan) = &plan {
            run("plan", Ok(plan.clone()), 0.0, &mut cert);
        }
    }
    // Planning towards winning supports costs a solver run: only when the
    // controllers so far fall short of the proxy's own lower bound.
    if let (Ok(sup), Some(planner)) = (&supports, &config.planner) {
        if !sup.initial_wins() && cert.lower < proxy_lower - 1e-9 {
            let t = Instant::now();
            let c = support_plan(model, dra, sup, planner, config.max_planning_states);
            run("support plan", c, t.elapsed().as_secs_f64(), &mut cert);
        }
    }
    if exact && proxy_lower > cert.lower {
        // Evaluated for the report only: the proxy's plan value still holds.
        cert.lower = proxy_lower;
        cert.source = "proxy plan".into();
        cert.controller = plan;
        cert.used.clear();
    }
    cert.seconds = start.elapsed().as_secs_f64();
    cert
}

/// The controller "plan towards a winning support, then play the support
/// strategy": SARSOP on [`support::winning_support_problem`], its plan,
/// combined with the supports.
fn support_plan(
    model: &Pomdp,
    dra: &Dra,
    sup: &support::Supports,
    planner: &SolverConfig,
    max_states: usize,
) -> Result<Controller, String> {
    let problem = support::winning_support_problem(model, dra, sup, max_states)
        .map_err(|e| e.to_string())?
        .ok_or_else(|| format!("no winning support, or more than {max_states} augmented states"))?;
    let bounds = StateBounds {
        upper: Some(problem.state_upper.clone()),
        lower: Some(problem.state_lower.clone()),
    };
    let pomdp = std::sync::Arc::new(problem.pomdp.clone());
    let mut s = solver::create(SolverKind::Sarsop, pomdp, bounds, planner.clone())
        .map_err(|e| e.to_string())?;
    loop {
        let p = s.step(std::time::Duration::from_millis(250));
        if p.stop.is_some() {
            break;
        }
    }
    let policy = s.policy();
    let plan = plan_controller(&problem, &policy, model, 10_000)
        .ok_or_else(|| "the planner returned no policy".to_string())?;
    sup.combine(&plan, usize::MAX)
        .ok_or_else(|| "the combined controller is too large".to_string())
}

/// Makes `c` (evaluated on `ch` to `lower`) the certificate's controller,
/// restricted to the nodes its chain visits.
fn adopt(
    cert: &mut Certificate,
    name: &str,
    c: &Controller,
    ch: &chain::Chain,
    lower: f64,
    states: usize,
) {
    let keep = ch.nodes();
    let mut index = vec![u32::MAX; c.nodes.len()];
    for (i, &n) in keep.iter().enumerate() {
        index[n as usize] = i as u32;
    }
    cert.used = ch
        .used
        .iter()
        .map(|&(n, a, z)| (index[n as usize], a, z))
        .collect();
    cert.controller = Some(c.restrict(&keep));
    cert.lower = lower;
    cert.source = name.to_string();
    cert.chain_states = states;
}
