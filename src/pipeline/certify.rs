//! Certified bounds on `Pr^max(b0 ⊨ φ)` itself: the best of several
//! finite-state controllers, each evaluated exactly, below; the smaller of
//! the proxy's bound and φ's own backed-up bound, above.
//!
//! The solver's lower bound is the value of a plan on the *reachability
//! problem* (the proxy). It bounds `Pr^max(φ)` only when reaching success
//! implies φ whatever happens next ([`ReachabilityProblem::proxy_exact`]:
//! guarantee formulas, the paper's three domains); otherwise the agent may
//! be unable to stay in an accepting end component it cannot see, and the
//! proxy overstates φ ("guess": proxy 1, truth ½). So [`certify`]:
//!
//! - when the proxy is exact, takes the proxy's bounds (the plan's value;
//!   reaching success is satisfying φ) — no chain is built, so Table 1 and
//!   the peer rows stay as cheap as they were. On PRISM models, whose
//!   formulas carry `G !"__disabled"`, the proxy is exact among the enabled
//!   actions when the agent sees which are disabled
//!   ([`ReachabilityProblem::avoid_disabled`]); the named controller is then
//!   the plan with disabled actions replaced ([`Source::ProxyPlanEnabled`]:
//!   [`controller::avoid_disabled`] says why it is worth at least the plan's
//!   value);
//! - otherwise evaluates, with [`crate::chain`], cheapest first:
//!   1. `uniform` and `always <a>` (at most 16 actions): memoryless;
//!   2. the **upper bound on φ** itself ([`crate::bound`]: backups from
//!      above on the product without success absorption; exact in the
//!      limit for safety formulas), which every later step aims at;
//!   3. `plan+supports`: the solver's plan, switching to the almost-sure
//!      winning support strategy ([`crate::support`]) once the belief
//!      support is winning for some Rabin pair (`plan` alone when that
//!      cannot be evaluated; the supports are explored from the initial
//!      support and, guided, from the supports the plan visits);
//!   4. `search`: small finite-state controllers ([`crate::search`]:
//!      memoryless observation-based, 2 and 3 nodes, deterministic and
//!      randomised; exhaustive where the family is small, local improvement
//!      seeded from the plan and the support strategy where not);
//!   5. `support plan`: when some belief support is winning but the initial
//!      one is not and the others fall short of the proxy's own lower bound,
//!      SARSOP's plan on "reach a winning support"
//!      ([`crate::support::plan`]), switching to the support strategy there;
//!
//!   stopping as soon as a controller meets the upper bound (no controller
//!   can do better), and reports the best certified value and which
//!   controller achieved it. A controller whose chain exceeds the limits is
//!   skipped with its error recorded; with none evaluated the certified
//!   lower bound is 0.
//!
//! **Bounded.** Every phase spends one [`Budget`]: a deadline
//! ([`CertifyConfig::deadline`], set from the check's `--timeout`) and a
//! work allowance ([`CertifyConfig::max_work`], chain states and
//! transitions, support states, belief entries), checked between
//! candidates and inside the long phases (support exploration, search,
//! upper-bound trials; chains get the work left as their state limit; the
//! support planner the time left). A cut certificate says so
//! ([`Certificate::cut`]) and the best controller proved so far stands.
//!
//! The upper bound printed is the smaller of the proxy's certified upper
//! bound (sound for every formula, `ltl-semantics.md` §1) and φ's own
//! ([`Certificate::upper_source`] says which).

use std::fmt;

use web_time::Instant;

use crate::automaton::Dra;
use crate::bound::{self, UpperConfig, UpperOutcome};
use crate::chain::{self, ChainConfig, ChainError};
use crate::controller::{self, Controller};
use crate::model::Pomdp;
use crate::product::{ProductError, ReachabilityProblem};
use crate::search::{self, Budget, Cut, Family, How, SearchConfig};
use crate::solver::{self, AlphaPolicy, SolverConfig, SolverError, SolverKind, StateBounds};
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
    /// The controller search (`None` skips it).
    pub search: Option<SearchConfig>,
    /// The upper bound on φ itself (`None` skips it).
    pub upper: Option<UpperConfig>,
    /// The deadline of the whole certificate (`None`: none). Set by
    /// [`super::solve_prepared`] from the check's timeout.
    pub deadline: Option<Instant>,
    /// The work budget of the whole certificate, in chain states and
    /// transitions, support states and belief entries (default `5·10⁷`,
    /// seconds; see [`crate::search::budget`]).
    pub max_work: u64,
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
            search: Some(SearchConfig::default()),
            upper: Some(UpperConfig::default()),
            deadline: None,
            max_work: 50_000_000,
        }
    }
}

/// Which controller a lower bound comes from. `Display` gives the names the
/// reports print (`proxy plan`, `plan+supports`, `always a`, …).
#[derive(Clone, Debug, PartialEq)]
pub enum Source {
    /// Nothing was certified (the lower bound is 0).
    None,
    /// The solver's plan, where the proxy is exact (no chain needed).
    ProxyPlan,
    /// The plan with PRISM's disabled actions replaced by enabled ones,
    /// where the proxy is exact among the enabled actions.
    ProxyPlanEnabled,
    /// The plan's value on the discounted success value (`--discount`).
    ProxyPlanDiscounted,
    /// The solver's plan, evaluated on φ.
    Plan,
    /// The plan, switching to the support strategy once winning.
    PlanSupports,
    /// The support strategy alone (no plan).
    SupportStrategy,
    /// SARSOP's plan towards a winning support, then the support strategy.
    SupportPlan,
    /// The memoryless uniform random strategy.
    Uniform,
    /// The memoryless strategy playing this action.
    Always(String),
    /// A controller found by [`crate::search`].
    Search {
        /// Its family.
        family: Family,
        /// How the family was searched.
        how: How,
    },
}

impl Source {
    /// Whether this is the solver's own plan (expressible as α-vectors).
    pub fn is_plan(&self) -> bool {
        matches!(
            self,
            Source::ProxyPlan | Source::ProxyPlanDiscounted | Source::Plan
        )
    }
}

impl fmt::Display for Source {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Source::None => f.write_str("none"),
            Source::ProxyPlan => f.write_str("proxy plan"),
            Source::ProxyPlanEnabled => f.write_str("proxy plan, disabled actions replaced"),
            Source::ProxyPlanDiscounted => f.write_str("proxy plan (discounted)"),
            Source::Plan => f.write_str("plan"),
            Source::PlanSupports => f.write_str("plan+supports"),
            Source::SupportStrategy => f.write_str("support strategy"),
            Source::SupportPlan => f.write_str("support plan"),
            Source::Uniform => f.write_str("uniform"),
            Source::Always(a) => write!(f, "always {a}"),
            Source::Search { family, how } => write!(f, "search: {family} ({how})"),
        }
    }
}

/// Which bound the printed upper bound is.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum UpperSource {
    /// The reachability proxy's certified upper bound.
    Proxy,
    /// Backups from above on φ's own value, for a safety formula (they
    /// converge to it).
    Safety,
    /// Backups from above on φ's own value, for another formula.
    Backups,
}

impl fmt::Display for UpperSource {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            UpperSource::Proxy => "proxy",
            UpperSource::Safety => "safety fixpoint",
            UpperSource::Backups => "backups on φ",
        })
    }
}

/// Why a candidate controller could not be evaluated.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum CandidateError {
    /// Its chain could not be built (over the limits).
    #[error(transparent)]
    Chain(#[from] ChainError),
    /// The support exploration failed.
    #[error(transparent)]
    Product(#[from] ProductError),
    /// The support planner refused its problem.
    #[error("support planner: {0}")]
    Solver(#[from] SolverError),
    /// The combined controller would exceed its node limit.
    #[error("more than {limit} controller nodes")]
    TooManyNodes {
        /// The limit.
        limit: usize,
    },
    /// No support is winning, or the augmented problem is too large.
    #[error("no winning support, or more than {limit} augmented states")]
    NoWinningSupport {
        /// The augmented states' limit.
        limit: usize,
    },
    /// The planner returned no policy.
    #[error("the planner returned no policy")]
    NoPolicy,
    /// Not tried: the budget ran out first.
    #[error("not tried: {0}")]
    Cut(Cut),
}

/// One evaluated controller.
#[derive(Clone, Debug, PartialEq)]
pub struct Candidate {
    /// Which controller.
    pub name: Source,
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
    pub error: Option<CandidateError>,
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

/// What the controller search did.
#[derive(Clone, Debug, PartialEq)]
pub struct SearchStats {
    /// Controllers evaluated.
    pub evaluations: u64,
    /// Per family searched.
    pub families: Vec<search::FamilyRun>,
    /// The best certified value it found (0 when none).
    pub best: f64,
    /// Why it stopped early, if it did.
    pub cut: Option<Cut>,
    /// Seconds.
    pub seconds: f64,
}

/// The certified bounds on `Pr^max(b0 ⊨ φ)` and where they come from.
#[derive(Clone, Debug, PartialEq)]
pub struct Certificate {
    /// A certified lower bound on `Pr^max(b0 ⊨ φ)`.
    pub lower: f64,
    /// The controller that achieved it.
    pub source: Source,
    /// A certified upper bound on `Pr^max(b0 ⊨ φ)`: the smaller of the
    /// proxy's and φ's own.
    pub upper: f64,
    /// Which bound `upper` is.
    pub upper_source: UpperSource,
    /// The reachability problem's own lower bound.
    pub proxy_lower: f64,
    /// The reachability problem's certified upper bound.
    pub proxy_upper: f64,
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
    /// Seconds spent on supports, chains, the search and the upper bound.
    pub seconds: f64,
    /// Every controller evaluated.
    pub candidates: Vec<Candidate>,
    /// The support analysis, when it ran.
    pub supports: Option<SupportStats>,
    /// The controller search, when it ran.
    pub search: Option<SearchStats>,
    /// The upper bound on φ itself, when it ran.
    pub objective_upper: Option<UpperOutcome>,
    /// Why the certificate stopped before trying everything, if it did.
    pub cut: Option<Cut>,
    /// Work units spent.
    pub work: u64,
}

impl Certificate {
    /// The certificate of a discounted check: the proxy's bounds, the
    /// plan's value (φ itself is not what is bounded).
    pub fn discounted(proxy_lower: f64, proxy_upper: f64, proxy_exact: bool) -> Certificate {
        Certificate {
            source: Source::ProxyPlanDiscounted,
            lower: proxy_lower,
            ..Certificate::empty(proxy_lower, proxy_upper, proxy_exact)
        }
    }

    fn empty(proxy_lower: f64, proxy_upper: f64, proxy_exact: bool) -> Certificate {
        Certificate {
            lower: 0.0,
            source: Source::None,
            upper: proxy_upper,
            upper_source: UpperSource::Proxy,
            proxy_lower,
            proxy_upper,
            proxy_exact,
            controller: None,
            used: Vec::new(),
            chain_states: 0,
            seconds: 0.0,
            candidates: Vec::new(),
            supports: None,
            search: None,
            objective_upper: None,
            cut: None,
            work: 0,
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
    plan_until(problem, policy, model, max_greedy_beliefs, None)
}

/// [`plan_controller`], given up (`None`) once `deadline` passes.
fn plan_until(
    problem: &ReachabilityProblem,
    policy: &AlphaPolicy,
    model: &Pomdp,
    max_greedy_beliefs: usize,
    deadline: Option<Instant>,
) -> Option<Controller> {
    if policy.vectors.is_empty() {
        return None;
    }
    let (n_a, n_o) = (model.n_actions(), model.n_observations());
    if policy.has_plans() {
        let start = policy.best(&problem.pomdp.initial)?;
        reachable_plan(policy, start, n_a, n_o, deadline)
    } else {
        Some(controller::greedy(
            &problem.pomdp,
            policy,
            n_o,
            max_greedy_beliefs,
        ))
    }
}

/// [`controller::from_plan`] built from the reachable vectors only: the
/// same controller (nodes in breadth-first order from `start`; an unplayed
/// action keeps the node), in time linear in what the plan reaches rather
/// than in all vectors × actions × observations (drone-5-3: seconds and
/// hundreds of MB for 1,849 observations).
fn reachable_plan(
    policy: &AlphaPolicy,
    start: usize,
    n_a: usize,
    n_o: usize,
    deadline: Option<Instant>,
) -> Option<Controller> {
    let mut index: std::collections::HashMap<usize, u32> = Default::default();
    let mut order = vec![start];
    index.insert(start, 0);
    let mut nodes = Vec::new();
    let mut next = 0;
    while next < order.len() {
        if next % 256 == 255 && deadline.is_some_and(|d| Instant::now() >= d) {
            return None;
        }
        let i = order[next];
        let me = next as u32;
        next += 1;
        let a = policy.vectors[i].action;
        let mut row = vec![me; n_a * n_o];
        for z in 0..n_o {
            let j = policy.next(i, z as u32);
            let id = *index.entry(j).or_insert_with(|| {
                order.push(j);
                order.len() as u32 - 1
            });
            row[a as usize * n_o + z] = id;
        }
        nodes.push(controller::Node {
            act: vec![(a, 1.0)],
            next: row,
        });
    }
    Some(Controller {
        initial: 0,
        nodes,
        n_actions: n_a,
        n_observations: n_o,
    })
}

/// The certified bounds for a solved problem (see the module doc). `dra` is
/// the automaton of φ (`None` for the reachability shortcut, which is always
/// exact); `proxy` the solver's certified `(lower, upper)` at `b0`.
pub fn certify(
    model: &Pomdp,
    dra: Option<&Dra>,
    problem: &ReachabilityProblem,
    policy: &AlphaPolicy,
    proxy: (f64, f64),
    config: &CertifyConfig,
) -> Certificate {
    let start = Instant::now();
    let (proxy_lower, proxy_upper) = proxy;
    let exact = problem.proxy_exact || dra.is_none();
    // The plan's controller: always when the α-vectors carry plan links
    // (cheap); a greedy policy's belief exploration only when it is evaluated.
    let past = || config.deadline.is_some_and(|d| Instant::now() >= d);
    let plan = if (policy.has_plans() || !exact || config.always_evaluate) && !past() {
        plan_until(
            problem,
            policy,
            model,
            config.max_greedy_beliefs,
            config.deadline,
        )
    } else {
        None
    };
    let mut cert = Certificate::empty(proxy_lower, proxy_upper, exact);
    if plan.is_none() && past() {
        // The plan's controller was not built in time: the bounds stand
        // (the proxy's plan value is the solver's certified bound when the
        // proxy is exact), only no controller is named.
        cert.cut = Some(Cut::Deadline);
    }
    if exact {
        cert.lower = proxy_lower.max(0.0);
        match &problem.avoid_disabled {
            // Exact among the enabled actions only: the named controller is
            // the plan with disabled actions replaced, worth at least as
            // much (`controller::enabled`).
            Some(disabled) => {
                cert.source = Source::ProxyPlanEnabled;
                cert.controller = plan
                    .as_ref()
                    .filter(|_| !past())
                    .map(|c| controller::avoid_disabled(c, disabled));
            }
            _ => {
                cert.source = Source::ProxyPlan;
                cert.controller = plan.clone();
            }
        }
    }
    let dra = match dra {
        Some(dra) if !exact || config.always_evaluate => dra,
        _ => {
            cert.seconds = start.elapsed().as_secs_f64();
            return cert;
        }
    };
    let mut run = Run {
        model,
        dra,
        config,
        budget: Budget::new(config.deadline, config.max_work),
        cert,
        rate: (0.0, 0.0),
    };
    run.candidates(problem, plan.as_ref(), proxy_lower);
    let mut cert = run.cert;
    cert.cut = cert.cut.or(run.budget.cut());
    cert.work = run.budget.spent();
    if exact && proxy_lower > cert.lower {
        // Evaluated for the report only: the proxy's plan value still holds.
        cert.lower = proxy_lower;
        cert.source = Source::ProxyPlan;
        cert.controller = plan;
        cert.used.clear();
    }
    cert.seconds = start.elapsed().as_secs_f64();
    cert
}

/// One certification in progress.
struct Run<'a> {
    model: &'a Pomdp,
    dra: &'a Dra,
    config: &'a CertifyConfig,
    budget: Budget,
    cert: Certificate,
    /// Chain states and transitions built per second so far (for the
    /// deadline: a chain cannot be stopped once started, so its size is
    /// capped by what the time left can build).
    rate: (f64, f64),
}

impl Run<'_> {
    /// The best any controller can reach: the certified upper bound.
    fn target(&self, problem: &ReachabilityProblem) -> f64 {
        self.cert.upper.min(problem.mdp_value().1)
    }

    /// Whether nothing is left to gain: a controller meets the upper bound
    /// (within 1e-9: both are outward rounded, and stopping decides only what
    /// else is tried, never what is claimed).
    fn closed(&self, problem: &ReachabilityProblem) -> bool {
        self.cert.source != Source::None && self.cert.lower >= self.target(problem) - 1e-9
    }

    /// Tries the candidates in order (module doc).
    fn candidates(
        &mut self,
        problem: &ReachabilityProblem,
        plan: Option<&Controller>,
        proxy_lower: f64,
    ) {
        let (model, dra) = (self.model, self.dra);
        let (n_a, n_o) = (model.n_actions(), model.n_observations());
        // Cheap first: the memoryless strategies (chains of at most |S × Q|).
        // `uniform` is always evaluated, so every certificate has a
        // controller unless its chain is over the limits.
        let uniform: Vec<(u32, f64)> = (0..n_a as u32).map(|a| (a, 1.0 / n_a as f64)).collect();
        self.evaluate(
            Source::Uniform,
            Ok(controller::memoryless(uniform, n_a, n_o)),
            0.0,
            true,
        );
        if n_a <= 16 {
            for a in 0..n_a as u32 {
                let name = Source::Always(model.actions[a as usize].clone());
                let c = controller::memoryless(vec![(a, 1.0)], n_a, n_o);
                self.evaluate(name, Ok(c), 0.0, false);
            }
        }
        // φ's own upper bound: what every later candidate aims at.
        if let Some(upper) = &self.config.upper {
            if !self.closed(problem) && !self.budget.exhausted() {
                let mut part = self.budget.share(self.budget.left() / 4);
                if let Ok(u) = bound::objective_upper(model, dra, self.cert.lower, upper, &mut part)
                {
                    if u.upper < self.cert.upper {
                        self.cert.upper = u.upper;
                        self.cert.upper_source = if u.safety {
                            UpperSource::Safety
                        } else {
                            UpperSource::Backups
                        };
                    }
                    self.cert.objective_upper = Some(u);
                }
                self.budget.absorb(&part);
            }
        }
        if self.closed(problem) {
            return;
        }
        // The plan with the support strategy once winning: never worse than
        // the plan alone (the support strategy wins surely where it takes
        // over), so the plan alone is evaluated only when this one cannot be.
        let t = Instant::now();
        let mut sup_config = self.config.supports.clone();
        sup_config.deadline = self.budget.deadline();
        sup_config.max_entries = sup_config
            .max_entries
            .min(self.budget.left().min(usize::MAX as u64) as usize);
        let supports = if self.budget.exhausted() {
            None
        } else {
            Some(support::winning_guided(model, dra, plan, &sup_config))
        };
        let made = t.elapsed().as_secs_f64();
        let mut combined_done = false;
        let mut strategy = None;
        match &supports {
            Some(Ok(sup)) => {
                self.budget.spend(sup.entries() as u64);
                self.cert.supports = Some(SupportStats {
                    supports: sup.len(),
                    winning: (0..dra.pairs.len()).map(|i| sup.winning_count(i)).collect(),
                    initial_wins: sup.initial_wins(),
                    truncated: sup.truncated,
                    seconds: sup.seconds,
                });
                strategy = sup.strategy();
                if let Some(plan) = plan {
                    let limit = self.config.supports.max_nodes;
                    let combined = sup
                        .combine(plan, limit)
                        .ok_or(CandidateError::TooManyNodes { limit });
                    combined_done = self.evaluate(Source::PlanSupports, combined, made, false);
                } else if let Some(s) = &strategy {
                    self.evaluate(Source::SupportStrategy, Ok(s.clone()), made, false);
                }
            }
            Some(Err(e)) => {
                self.evaluate(Source::PlanSupports, Err(e.clone().into()), made, false);
            }
            None => {}
        }
        if !combined_done && !self.closed(problem) {
            if let Some(plan) = plan {
                self.evaluate(Source::Plan, Ok(plan.clone()), 0.0, false);
            }
        }
        // Small controllers, searched directly.
        if let Some(search_config) = &self.config.search {
            if !self.closed(problem) && !self.budget.exhausted() {
                let t = Instant::now();
                let mut seeds: Vec<&Controller> = Vec::new();
                seeds.extend(plan);
                seeds.extend(strategy.as_ref());
                let target = self.target(problem);
                let mut part = self.budget.share(self.budget.left() / 2);
                let out = search::search(
                    model,
                    dra,
                    &seeds,
                    target,
                    search_config,
                    &self.config.chain,
                    &mut part,
                );
                self.budget.absorb(&part);
                let seconds = t.elapsed().as_secs_f64();
                self.cert.search = Some(SearchStats {
                    evaluations: out.evaluations,
                    families: out.families.clone(),
                    best: out.best.as_ref().map_or(0.0, |f| f.evaluation.lower),
                    cut: out.cut,
                    seconds,
                });
                match out.best {
                    Some(found) => {
                        let name = Source::Search {
                            family: found.family,
                            how: found.how,
                        };
                        let e = &found.evaluation;
                        self.cert.candidates.push(Candidate {
                            name: name.clone(),
                            value: Some((e.lower, e.upper)),
                            chain_states: e.states,
                            nodes: found.controller.nodes.len(),
                            seconds,
                            error: None,
                        });
                        if e.lower > self.cert.lower || self.cert.source == Source::None {
                            adopt(
                                &mut self.cert,
                                name,
                                &found.controller,
                                &found.chain,
                                e.lower,
                                e.states,
                            );
                        }
                    }
                    None => {
                        if let Some(e) = out.error {
                            self.cert.candidates.push(Candidate {
                                name: Source::Search {
                                    family: Family {
                                        memory: 1,
                                        reads_observation: true,
                                    },
                                    how: How::Exhaustive,
                                },
                                value: None,
                                chain_states: 0,
                                nodes: 0,
                                seconds,
                                error: Some(e.into()),
                            });
                        }
                    }
                }
            }
        }
        // Planning towards winning supports costs a solver run: only when the
        // controllers so far fall short of the proxy's own lower bound.
        if let (Some(Ok(sup)), Some(planner)) = (&supports, &self.config.planner) {
            if !sup.initial_wins() && self.cert.lower < proxy_lower - 1e-9 && !self.closed(problem)
            {
                // Under a deadline the planner gets 40 % of the time left
                // (its problem's construction and the chain come on top),
                // and is not started with less than 1.5 s left.
                let left = self.budget.seconds_left();
                if self.budget.exhausted() || left.is_some_and(|t| t < 1.5) {
                    let cut = self.budget.cut().unwrap_or(Cut::Deadline);
                    self.cert.cut.get_or_insert(cut);
                    self.evaluate(
                        Source::SupportPlan,
                        Err(CandidateError::Cut(cut)),
                        0.0,
                        true,
                    );
                } else {
                    let t = Instant::now();
                    let mut planner = planner.clone();
                    if let Some(left) = left {
                        let share = 0.4 * left;
                        planner.timeout = Some(planner.timeout.map_or(share, |t| t.min(share)));
                    }
                    let c =
                        support_plan(model, dra, sup, &planner, self.config.max_planning_states);
                    self.evaluate(Source::SupportPlan, c, t.elapsed().as_secs_f64(), false);
                }
            }
        }
    }

    /// Evaluates one candidate (unless the budget is spent and `always` is
    /// false); adopts it when it is the best so far. Returns whether it was
    /// evaluated.
    fn evaluate(
        &mut self,
        name: Source,
        c: Result<Controller, CandidateError>,
        made: f64,
        always: bool,
    ) -> bool {
        let t = Instant::now();
        let mut cand = Candidate {
            name: name.clone(),
            value: None,
            chain_states: 0,
            nodes: 0,
            seconds: 0.0,
            error: None,
        };
        let mut evaluated = false;
        let cut = (!always && self.budget.exhausted()).then(|| self.budget.cut());
        match (c, cut) {
            (_, Some(cut)) => cand.error = Some(CandidateError::Cut(cut.unwrap_or(Cut::Work))),
            (Err(e), None) => cand.error = Some(e),
            (Ok(c), None) => {
                cand.nodes = c.nodes.len();
                let mut config = self.config.chain.clone();
                if !always {
                    config.max_states = config
                        .max_states
                        .min(self.budget.left().max(1).min(usize::MAX as u64) as usize);
                    if let Some(left) = self.budget.seconds_left() {
                        // What the time left can build at the rate seen so
                        // far (at least 10⁶ units a second: a guess before
                        // any chain), a state costing about 4 units, with a
                        // factor 2 of slack.
                        let (units, seconds) = self.rate;
                        let rate = if seconds > 0.05 { units / seconds } else { 0.0 };
                        let states = left * rate.max(1e6) / 8.0;
                        config.max_states = config.max_states.min(states.max(1.0) as usize);
                        // And its interval iteration to what the time left
                        // can sweep (10⁸ edge visits a second, conservatively):
                        // a capped bracket is still sound, only wider.
                        config.max_work = config.max_work.min((left * 1e8).max(1.0) as u64);
                    }
                }
                let started = Instant::now();
                let result = chain::evaluate(self.model, self.dra, &c, &config);
                let took = started.elapsed().as_secs_f64();
                if let Ok((e, _)) = &result {
                    self.rate.0 += (e.states + e.transitions) as f64;
                    self.rate.1 += took;
                }
                match result {
                    Err(e) => {
                        self.budget.spend(cand.nodes as u64);
                        cand.error = Some(e.into());
                    }
                    Ok((e, ch)) => {
                        self.budget.spend((e.states + e.transitions) as u64);
                        evaluated = true;
                        cand.value = Some((e.lower, e.upper));
                        cand.chain_states = e.states;
                        if e.lower > self.cert.lower || self.cert.source == Source::None {
                            adopt(&mut self.cert, name, &c, &ch, e.lower, e.states);
                        }
                    }
                }
            }
        }
        cand.seconds = made + t.elapsed().as_secs_f64();
        self.cert.candidates.push(cand);
        evaluated
    }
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
) -> Result<Controller, CandidateError> {
    let problem = support::winning_support_problem(model, dra, sup, max_states)?
        .ok_or(CandidateError::NoWinningSupport { limit: max_states })?;
    let bounds = StateBounds {
        upper: Some(problem.state_upper.clone()),
        lower: Some(problem.state_lower.clone()),
    };
    let pomdp = std::sync::Arc::new(problem.pomdp.clone());
    let mut s = solver::create(SolverKind::Sarsop, pomdp, bounds, planner.clone())?;
    solver::run_to_end(s.as_mut(), std::time::Duration::from_millis(250));
    let policy = s.policy();
    let plan = plan_controller(&problem, &policy, model, 10_000).ok_or(CandidateError::NoPolicy)?;
    sup.combine(&plan, usize::MAX)
        .ok_or(CandidateError::TooManyNodes { limit: usize::MAX })
}

/// Makes `c` (evaluated on `ch` to `lower`) the certificate's controller,
/// restricted to the nodes its chain visits.
fn adopt(
    cert: &mut Certificate,
    name: Source,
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
    cert.source = name;
    cert.chain_states = states;
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::solver::AlphaVector;

    #[test]
    fn the_reachable_plan_is_from_plan() {
        let v = |action| AlphaVector {
            action,
            values: vec![0.0],
        };
        let policy = AlphaPolicy {
            vectors: vec![v(0), v(1), v(1), v(0), v(1)],
            successors: vec![
                Some(vec![2, 0]),
                None,
                Some(vec![0, 1]),
                Some(vec![3, 3]),
                Some(vec![4, 2]),
            ],
        };
        for start in 0..5 {
            assert_eq!(
                reachable_plan(&policy, start, 2, 2, None),
                controller::from_plan(&policy, start, 2, 2),
                "start {start}"
            );
        }
        let past = Some(Instant::now());
        assert!(
            reachable_plan(&policy, 0, 2, 2, past).is_some(),
            "checked every 256 nodes"
        );
    }

    #[test]
    fn sources_keep_their_report_names() {
        assert_eq!(Source::PlanSupports.to_string(), "plan+supports");
        assert_eq!(Source::Always("N".into()).to_string(), "always N");
        assert_eq!(
            Source::ProxyPlanEnabled.to_string(),
            "proxy plan, disabled actions replaced"
        );
        assert!(Source::ProxyPlanDiscounted.is_plan() && !Source::SupportPlan.is_plan());
        assert_eq!(UpperSource::Safety.to_string(), "safety fixpoint");
    }
}
