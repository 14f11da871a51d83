//! The session behind the worker: the pipeline's values between requests.
//!
//! One [`Session`] per page (the worker keeps a second one for the batch table). `load_model`
//! replaces the model (and drops any check); `check` prepares the formula's reachability problem
//! ([`pipeline::prepare`]) and starts a [`pipeline::Check`] on it, which `step` then steps through
//! solving and certifying — the same object `pomcheck check` loops, so the page and the command
//! line solve the same problem with the same rules. `simulate`, `monte_carlo`, `certify` and
//! `export` work on the last check.
//!
//! Two caches, each of one entry: loading the built-in model that is already loaded keeps it
//! (generating `rocksample:7:8` takes a while, and the page reloads the model it shows after a
//! crash or a change of mind), and a check of the formula the previous check had, on the same
//! model, reuses its prepared problem (only the solver's settings changed). Answers say when a
//! cache was used (`timings.reused`, `timings.reused_product`) and where the core's time went.

use std::sync::Arc;
use std::time::Duration;

use super::grading::Grading;
use super::play::PlayContext;
use super::protocol::GradeStarted;
use super::protocol::{
    AutomatonReply, CandidateReply, CatalogEntry, CertifyReply, CheckTimings, ControllerReply,
    ErrorReply, EvaluateReply, ExportReply, GridView, LabelledCell, LoadTimings, ModelInfo,
    ModelSource, NamedFormula, Names, ParsedFormula, ProductReply, PropertyReply, PropsReply,
    RefusedReply, Reply, Request, Started, StepReply,
};
use super::rollout;
use crate::automaton::{self, view::AutomatonView, Dra};
use crate::chain::ChainConfig;
use crate::controller::merge::{merge, Merged};
use crate::controller::occupation::{occupation, Occupation, OccupationConfig};
use crate::controller::table::{ControllerTable, TableQuery};
use crate::controller::{self, alpha_file, fsc, Controller};
use crate::ltl::{self, Formula};
use crate::model::{
    self,
    domains::GridLayout,
    load::{Format, Loaded},
    prism::Scope,
    Pomdp,
};
use crate::pipeline::{self, Certificate, Check, CheckConfig, EvaluateConfig, Prepared, Stage};
use crate::props::{self, Variables};
use crate::solver::SolverKind;
use serde::Serialize;
use web_time::Instant;

/// One page's state in the core: the loaded model and the running or finished check.
#[derive(Default)]
pub struct Session {
    model: Option<LoadedModel>,
    /// The prepared problem of the last check on `model`.
    prepared: Option<PreparedEntry>,
    check: Option<Check>,
    /// The last controller shown: the certified one of the last check, or an evaluated file's.
    controller: Option<Shown>,
    /// What playing the last check needs (built on the first `play` after it).
    play: Option<PlayContext>,
    /// The grading in progress (`grade_start`, then `grade`).
    grading: Option<Grading>,
}

/// A prepared problem and what the page draws of it.
struct PreparedEntry {
    /// The formula checked (with `G !"__disabled"` where the model has the sink).
    formula: String,
    prepared: Arc<Prepared>,
    /// The formula's automaton: the product's, or, where the reachability shortcut needed
    /// none, translated for the drawing and the rollouts' automaton states.
    dra: Dra,
    automaton: AutomatonReply,
}

/// A controller the page shows, with what its drawing and export need.
struct Shown {
    controller: Controller,
    /// Whether this controller certifies the last check's lower bound on a chain (the proxy is
    /// not exact): the Monte Carlo estimate then runs it on the model.
    on_model: bool,
    /// Its chain, built on the first rollout (it decides when an episode's verdict is known).
    chain: Option<crate::chain::Chain>,
    /// The controller with its equivalent nodes merged: what is drawn, tabulated and exported
    /// as `controller_fsc_merged` (its value is the same, exactly: [`crate::controller::merge`]).
    merged: Merged,
    /// The moves its exact evaluation saw (empty: none was built), on the merged nodes.
    merged_used: Vec<(u32, u32, u32)>,
    /// How often a run visits each merged node (`None`: its chain was too large).
    occupation: Option<Occupation>,
    /// The merged controller's table, built on the first `controller_table`.
    table: Option<ControllerTable>,
}

impl Shown {
    /// A controller to show on `model`, merged (see the fields).
    fn new(
        controller: Controller,
        used: Vec<(u32, u32, u32)>,
        on_model: bool,
        model: &Pomdp,
    ) -> Shown {
        let merged = merge(&controller);
        let mut merged_used: Vec<(u32, u32, u32)> = used
            .iter()
            .filter_map(|&(n, a, z)| {
                let m = *merged.class.get(n as usize)?;
                (m != u32::MAX).then_some((m, a, z))
            })
            .collect();
        merged_used.sort_unstable();
        merged_used.dedup();
        let occupation = occupation(&merged.controller, model, &OccupationConfig::default()).ok();
        Shown {
            controller,
            on_model,
            chain: None,
            merged,
            merged_used,
            occupation,
            table: None,
        }
    }
}

/// The most controller nodes drawn on the page: Graphviz lays out a hundred boxes in about a
/// second in the browser (a 300-node plan took tens of seconds on a loaded machine), and a larger
/// picture is not read anyway. The page says how many were cut; the DOT export draws up to
/// [`MAX_EXPORTED_NODES`] (the CLI's `--controller-dot` limit), the pomcheck-fsc/1 export has all.
const MAX_DRAWN_NODES: usize = 100;
/// The most edges drawn on the page (dashed edges to the cut included): Graphviz's cost grows with
/// the edges more than with the boxes — the hundred most visited nodes of the drone [5,5]
/// controller, merged, have 718 edges and took 263 s to lay out (viz.js under Node), its first 40
/// (214 edges) 3 s, its first 30 (143 edges) 1.2 s — and a denser picture is not read either.
const MAX_DRAWN_EDGES: usize = 150;
/// The most controller nodes in the DOT export.
const MAX_EXPORTED_NODES: usize = 500;

/// The page's chain limits: the core's states limit, half its memory (a tab has less room).
fn chain_config() -> ChainConfig {
    ChainConfig {
        max_bytes: 1 << 29,
        ..ChainConfig::default()
    }
}

/// The check's settings as the page sends them: the command line's defaults, with the page's
/// chain limits; the solver name and the numbers are checked by [`Check::new`].
fn check_config(
    solver: &str,
    precision: f64,
    timeout_ms: u64,
    max_backups: Option<u64>,
) -> Result<CheckConfig, ErrorReply> {
    let solver: SolverKind = solver.parse().map_err(|e| ErrorReply::new("solver", e))?;
    let mut config = CheckConfig {
        solver,
        precision,
        timeout: Some(timeout_ms as f64 / 1000.0),
        max_backups,
        ..CheckConfig::default()
    };
    config.certify.chain = chain_config();
    Ok(config)
}

/// A controller's drawing (merged), most visited first: the longest prefix of at most
/// `max_nodes` nodes whose drawing has at most `max_edges` edges (at least one node).
fn controller_reply(
    shown: &Shown,
    model: &Pomdp,
    max_nodes: usize,
    max_edges: usize,
) -> ControllerReply {
    let used = (!shown.merged_used.is_empty()).then_some(shown.merged_used.as_slice());
    let view = |k: usize| {
        controller::view::view_with(
            &shown.merged.controller,
            model,
            used,
            shown.occupation.as_ref(),
            k,
        )
    };
    let edges = |v: &controller::view::ControllerView| v.edges.len() + v.cut_from.len();
    let mut v = view(max_nodes);
    if edges(&v) > max_edges && v.nodes.len() > 1 {
        // Binary search for the longest prefix within the budget: `lo` fits (or is 1), `hi` not.
        let (mut lo, mut hi) = (1, v.nodes.len());
        let mut best = view(1);
        while hi - lo > 1 {
            let mid = (lo + hi) / 2;
            let m = view(mid);
            if edges(&m) <= max_edges {
                lo = mid;
                best = m;
            } else {
                hi = mid;
            }
        }
        v = best;
    }
    ControllerReply {
        dot: controller::view::to_dot(&v, None),
        drawn_nodes: v.nodes.len(),
        reachable_nodes: v.reachable_nodes,
        hidden_nodes: v.hidden_nodes,
        total_nodes: shown.merged.controller.nodes.len(),
        exact_edges: used.is_some() || shown.occupation.is_some(),
        unmerged_nodes: shown.merged.nodes_before,
        order: v.order.name().to_string(),
        hidden_reach: v.hidden_reach,
        hidden_reach_text: v.hidden_reach.map(controller::view::format_probability),
        budget: (max_nodes, max_edges),
    }
}

/// A loaded model and what the page needs to draw it.
struct LoadedModel {
    name: String,
    /// `builtin`, `pomdp`, `json`, `prism` or `drn`.
    format: &'static str,
    /// The built-in spec it was generated from, if any.
    spec: Option<String>,
    pomdp: Pomdp,
    /// A PRISM or DRN model's variables, their values and its deadlocks (for properties).
    vars: Option<OwnedVariables>,
    /// A PRISM program's constants and formulas (for its property file's expressions).
    scope: Option<Scope>,
    /// The values given to the program's undefined constants (they apply to its properties).
    constants: Vec<(String, String)>,
    layout: Option<GridLayout>,
}

/// [`Variables`], owned: what a PRISM or DRN file adds to its POMDP.
struct OwnedVariables {
    names: Vec<String>,
    valuations: Vec<Vec<i64>>,
    deadlocks: Vec<u32>,
}

impl OwnedVariables {
    fn view(&self) -> Variables<'_> {
        Variables {
            names: &self.names,
            valuations: &self.valuations,
            deadlocks: &self.deadlocks,
        }
    }
}

/// Milliseconds since `start`.
fn ms_since(start: Instant) -> f64 {
    start.elapsed().as_secs_f64() * 1e3
}

fn no_model() -> ErrorReply {
    ErrorReply::new("model", "no model is loaded")
}

fn no_check() -> ErrorReply {
    ErrorReply::new("check", "no check has run yet")
}

fn no_controller() -> ErrorReply {
    ErrorReply::new(
        "export",
        "no controller yet: check a formula (and wait for its certificate) or evaluate a policy",
    )
}

impl Session {
    /// An empty session.
    pub fn new() -> Session {
        Session::default()
    }

    fn check_ref(&self) -> Result<&Check, ErrorReply> {
        self.check.as_ref().ok_or_else(no_check)
    }

    fn entry(&self) -> Result<&PreparedEntry, ErrorReply> {
        self.prepared.as_ref().ok_or_else(no_check)
    }

    /// Answers one request.
    pub fn answer(&mut self, request: Request) -> Result<Reply, ErrorReply> {
        match request {
            Request::Version => Ok(Reply::Text(crate::VERSION.to_string())),
            Request::Catalog => Ok(Reply::Catalog(catalog())),
            Request::LoadModel { source } => self.load_model(&source),
            Request::ModelConstants { name, text } => {
                Ok(Reply::Constants(model_constants(&name, &text)?))
            }
            Request::LoadProps { text, name } => {
                let model = self.model.as_mut().ok_or_else(no_model)?;
                let vars = model.vars.as_ref().map(OwnedVariables::view);
                let prefix = name.as_deref().map_or(String::new(), |n| format!("{n}: "));
                // The code `pomcheck check --props` runs: the file's own constants and formulas,
                // the program's constants (with the values given to it), Pmin as 1 − Pmax(¬φ).
                let options = props::QueryOptions {
                    property: None,
                    constants: &model.constants,
                };
                let set = props::queries_with(
                    &text,
                    &mut model.pomdp,
                    vars.unwrap_or_default(),
                    model.scope.as_ref(),
                    &options,
                )
                .map_err(|e| {
                    ErrorReply::at("props", format!("{prefix}{e}"), &text, e.line, e.column)
                })?;
                // The model's labels changed: a cached product of an older formula stays valid
                // (it used none of the new labels), so the cache is kept.
                Ok(Reply::Props(PropsReply {
                    properties: set
                        .queries
                        .into_iter()
                        .map(|q| PropertyReply {
                            name: q.name,
                            ltl: q.ltl,
                            line: q.line.unwrap_or(0),
                            negated: q.negated,
                        })
                        .collect(),
                    refused: set
                        .refused
                        .into_iter()
                        .map(|r| RefusedReply {
                            message: format!("{prefix}{}", r.error),
                            line: r.error.line,
                            name: r.name,
                        })
                        .collect(),
                    aps: aps_of(&model.pomdp),
                }))
            }
            Request::ParseFormula { text } => {
                let f = parse_formula(&text)?;
                Ok(Reply::Formula(ParsedFormula {
                    formula: f.to_string(),
                    atoms: f.atoms(),
                }))
            }
            Request::Automaton { formula } => {
                let dra = translate(&parse_formula(&formula)?)?;
                Ok(Reply::Automaton(automaton_reply(&dra)))
            }
            Request::DebugPanic => panic!("debug_panic: a deliberate panic (test hook)"),
            Request::DebugBusy { ms } => {
                let until = ms.clamp(0.0, 60_000.0) / 1000.0;
                let start = Instant::now();
                while start.elapsed().as_secs_f64() < until {
                    std::hint::spin_loop();
                }
                Ok(Reply::Null)
            }
            Request::Check {
                formula,
                solver,
                precision,
                timeout_ms,
                max_backups,
            } => {
                let config = check_config(&solver, precision, timeout_ms, max_backups)?;
                self.start_check(&formula, &config)
            }
            Request::StopCheck => {
                self.check.as_mut().ok_or_else(no_check)?.stop();
                Ok(Reply::Null)
            }
            Request::Step { budget_ms } => {
                let check = self.check.as_mut().ok_or_else(no_check)?;
                let budget = Duration::from_secs_f64(budget_ms.clamp(1.0, 10_000.0) / 1000.0);
                Ok(Reply::Step(step_reply(&check.step(budget))))
            }
            Request::PolicyAction { belief } => {
                let check = self.check_ref()?;
                let n = check.pomdp().n_states();
                let mut b: Vec<(u32, f64)> = Vec::with_capacity(belief.len());
                for (s, p) in belief {
                    if s >= n || !(p.is_finite() && p >= 0.0) {
                        return Err(ErrorReply::new("policy", format!("belief entry ({s}, {p}) is not a probability of one of the {n} product states")));
                    }
                    b.push((s as u32, p));
                }
                b.sort_by_key(|e| e.0);
                let a = check.policy().action(&b);
                Ok(Reply::Action((
                    a,
                    check.pomdp().actions.get(a as usize).cloned(),
                )))
            }
            Request::Simulate { seed, max_steps } => self.simulate(seed, max_steps.min(10_000)),
            Request::MonteCarlo {
                episodes,
                seed,
                max_steps,
            } => self.monte_carlo(episodes.min(1_000_000), seed, max_steps.min(10_000)),
            Request::Certify => self.certify(),
            Request::Evaluate {
                formula,
                policy,
                name,
            } => self.evaluate(&formula, &policy, name.as_deref()),
            Request::Play {
                seed,
                actions,
                controller_moves,
                max_steps,
            } => self.play(
                seed,
                &actions,
                controller_moves.min(10_000),
                max_steps.min(10_000),
            ),
            Request::GradeStart { formula, threshold } => self.grade_start(&formula, threshold),
            Request::Grade { name, text } => {
                let model = self.model.as_ref().ok_or_else(no_model)?;
                let grading = self.grading.as_mut().ok_or_else(|| {
                    ErrorReply::new("grade", "no grading started (grade_start first)")
                })?;
                Ok(Reply::Grade(Box::new(grading.grade(
                    &model.pomdp,
                    &name,
                    &text,
                ))))
            }
            Request::ControllerTable {
                search,
                offset,
                limit,
            } => {
                let model = self.model.as_ref().ok_or_else(no_model)?;
                let shown = self.controller.as_mut().ok_or_else(no_controller)?;
                if shown.table.is_none() {
                    let used =
                        (!shown.merged_used.is_empty()).then_some(shown.merged_used.as_slice());
                    shown.table = Some(controller::table::table(
                        &shown.merged.controller,
                        &model.pomdp,
                        used,
                        shown.occupation.as_ref(),
                    ));
                }
                let table = shown.table.as_ref().expect("built above");
                Ok(Reply::Table(table.page(&TableQuery {
                    search,
                    offset,
                    limit: limit.min(1_000),
                })))
            }
            Request::Export { what } => {
                if what.starts_with("grades_") {
                    return Ok(Reply::Export(self.export_grades(&what)?));
                }
                if what.starts_with("controller_") {
                    return Ok(Reply::Export(self.export_controller(&what)?));
                }
                Ok(Reply::Export(self.export(&what)?))
            }
        }
    }

    /// Loads a model (see [`Request::LoadModel`]); the built-in model already loaded is kept.
    fn load_model(&mut self, source: &ModelSource) -> Result<Reply, ErrorReply> {
        self.check = None;
        self.controller = None;
        self.play = None;
        self.grading = None;
        let same = |m: &LoadedModel| match source {
            ModelSource::Builtin { spec } => m.spec.as_deref() == Some(spec.as_str()),
            _ => false,
        };
        if let Some(m) = self.model.as_ref().filter(|m| same(m)) {
            let timings = LoadTimings {
                reused: true,
                ..LoadTimings::default()
            };
            return Ok(Reply::Model(Box::new(model_info(m, timings))));
        }
        self.model = None;
        self.prepared = None;
        let (loaded, timings) = load(source)?;
        let info = model_info(&loaded, timings);
        self.model = Some(loaded);
        Ok(Reply::Model(Box::new(info)))
    }

    /// Prepares `asked` on the loaded model (or reuses the last preparation of the same
    /// formula) and starts a check with `config` (see [`Request::Check`]).
    fn start_check(&mut self, asked: &str, config: &CheckConfig) -> Result<Reply, ErrorReply> {
        self.check = None;
        self.controller = None;
        self.play = None;
        let model = self.model.as_ref().ok_or_else(no_model)?;
        let formula = props::formula_query(asked, &model.pomdp).ltl;
        if formula != asked {
            // Errors are shown under the text as typed, not the conjunction.
            parse_formula(asked)?;
        }
        let mut timings = CheckTimings::default();
        if self.prepared.as_ref().is_some_and(|p| p.formula == formula) {
            timings.reused_product = true;
        } else {
            self.prepared = None;
            let t = Instant::now();
            let parsed = parse_formula(&formula)?;
            timings.parse_ms = ms_since(t);
            let t = Instant::now();
            let prepared = pipeline::prepare(&model.pomdp, &formula, &config.product)
                .map_err(|e| pipeline_error(&e, &formula))?;
            let translate_ms = prepared.problem.stats.automaton_seconds * 1e3;
            timings.product_ms = ms_since(t) - translate_ms;
            let t = Instant::now();
            let dra = match &prepared.dra {
                Some(dra) => dra.clone(),
                None => translate(&parsed)?,
            };
            timings.translate_ms = translate_ms + ms_since(t);
            let t = Instant::now();
            let automaton = automaton_reply(&dra);
            timings.automaton_view_ms = ms_since(t);
            self.prepared = Some(PreparedEntry {
                formula: formula.clone(),
                prepared: Arc::new(prepared),
                dra,
                automaton,
            });
        }
        let entry = self.entry()?;
        let t = Instant::now();
        let check =
            Check::new(entry.prepared.clone(), config).map_err(|e| pipeline_error(&e, &formula))?;
        timings.solver_init_ms = ms_since(t);
        let started = Started {
            formula,
            automaton: entry.automaton.clone(),
            product: product_reply(entry),
            timings,
        };
        self.check = Some(check);
        Ok(Reply::Started(Box::new(started)))
    }

    /// One episode of the last check: the controller behind its lower bound (or the evaluated
    /// one) on the model, so the page can show its current node; without one, the α-vector
    /// policy on the product.
    fn simulate(&mut self, seed: u64, max_steps: usize) -> Result<Reply, ErrorReply> {
        let check = self.check.as_ref().ok_or_else(no_check)?;
        let entry = self.prepared.as_ref().ok_or_else(no_check)?;
        match (&mut self.controller, &self.model) {
            (Some(shown), Some(model)) => {
                if shown.chain.is_none() {
                    let ch = crate::chain::build(
                        &model.pomdp,
                        &entry.dra,
                        &shown.controller,
                        &chain_config(),
                    )
                    .map_err(|e| ErrorReply::new("simulate", e))?;
                    shown.chain = Some(ch);
                }
                let ch = shown.chain.as_ref().expect("built above");
                let ep = rollout::simulate_controller(
                    &model.pomdp,
                    &entry.dra,
                    &shown.controller,
                    ch,
                    seed,
                    max_steps,
                )
                .map_err(|e| ErrorReply::new("simulate", e))?;
                // The drawing shows the merged controller: its node numbers.
                let mut ep = ep;
                for step in &mut ep.steps {
                    step.node = step
                        .node
                        .and_then(|n| shown.merged.class.get(n as usize).copied());
                }
                Ok(Reply::Episode(ep))
            }
            _ => Ok(Reply::Episode(rollout::simulate(
                &entry.prepared.problem,
                &entry.dra,
                &check.policy(),
                seed,
                max_steps,
            ))),
        }
    }

    /// A Monte Carlo estimate of the last check's controller (on the model) or policy.
    fn monte_carlo(
        &self,
        episodes: usize,
        seed: u64,
        max_steps: usize,
    ) -> Result<Reply, ErrorReply> {
        let check = self.check_ref()?;
        let entry = self.entry()?;
        match (&self.controller, &self.model) {
            (Some(shown), Some(model)) if shown.on_model => {
                let mc = rollout::monte_carlo_controller(
                    &model.pomdp,
                    &entry.dra,
                    &shown.controller,
                    episodes,
                    seed,
                    max_steps,
                )
                .map_err(|e| ErrorReply::new("simulate", e))?;
                Ok(Reply::MonteCarlo(mc))
            }
            _ => Ok(Reply::MonteCarlo(rollout::monte_carlo(
                &entry.prepared.problem,
                &check.policy(),
                episodes,
                seed,
                max_steps,
            ))),
        }
    }

    /// The certified lower bound of the last check (see [`Request::Certify`]): the check's own
    /// certificate, once it is over; a check still solving (stopped on the page) is stopped and
    /// certified on the plan it has.
    fn certify(&mut self) -> Result<Reply, ErrorReply> {
        let check = self.check.as_mut().ok_or_else(no_check)?;
        let model = self.model.as_ref().ok_or_else(no_model)?;
        if check.stage() != Stage::Done {
            check.stop();
            check.run_to_end(Duration::from_millis(40));
        }
        let report = check.report().ok_or_else(no_check)?;
        let cert: &Certificate = check.certificate().ok_or_else(no_check)?;
        self.controller = cert.controller.clone().map(|controller| {
            Shown::new(
                controller,
                cert.used.clone(),
                !cert.proxy_exact && cert.chain_states > 0,
                &model.pomdp,
            )
        });
        let upper = report.upper;
        let reply = CertifyReply {
            lower: cert.lower.min(upper),
            upper,
            overstated: report.proxy_lower > cert.lower + 1e-9,
            source: cert.source.to_string(),
            proxy_lower: report.proxy_lower,
            proxy_exact: cert.proxy_exact,
            chain_states: cert.chain_states,
            seconds: cert.seconds,
            candidates: cert
                .candidates
                .iter()
                .map(|c| CandidateReply {
                    name: c.name.to_string(),
                    value: c.value,
                    chain_states: c.chain_states,
                    nodes: c.nodes,
                    error: c.error.as_ref().map(|e| e.to_string()),
                })
                .collect(),
            supports_capped: cert
                .supports
                .as_ref()
                .filter(|s| s.truncated)
                .map(|s| s.supports),
            controller: self
                .controller
                .as_ref()
                .map(|s| controller_reply(s, &model.pomdp, MAX_DRAWN_NODES, MAX_DRAWN_EDGES)),
        };
        Ok(Reply::Certify(Box::new(reply)))
    }

    /// Evaluates a policy file on the loaded model (see [`Request::Evaluate`]).
    fn evaluate(
        &mut self,
        formula: &str,
        policy: &str,
        name: Option<&str>,
    ) -> Result<Reply, ErrorReply> {
        let model = self.model.as_ref().ok_or_else(no_model)?;
        let formula = props::formula_query(formula, &model.pomdp).ltl;
        let config = EvaluateConfig {
            chain: chain_config(),
            ..EvaluateConfig::default()
        };
        let e = pipeline::evaluate(&model.pomdp, &formula, policy, &config).map_err(|e| {
            let prefix = name.map_or(String::new(), |n| format!("{n}: "));
            match &e {
                pipeline::PipelineError::Formula { .. } => pipeline_error(&e, &formula),
                _ => ErrorReply::new("evaluate", format!("{prefix}{e}")),
            }
        })?;
        // The moves the chain visits are drawn.
        let shown = Shown::new(e.controller, e.chain.used.clone(), false, &model.pomdp);
        let r = e.report;
        let reply = EvaluateReply {
            lower: r.lower,
            upper: r.upper,
            kind: r.kind.name().to_string(),
            nodes: r.nodes,
            chain_states: r.chain_states,
            chain_transitions: r.chain_transitions,
            automaton_states: r.automaton_states,
            converged: r.converged,
            seconds: r.seconds,
            controller: controller_reply(&shown, &model.pomdp, MAX_DRAWN_NODES, MAX_DRAWN_EDGES),
        };
        self.controller = Some(shown);
        Ok(Reply::Evaluate(Box::new(reply)))
    }

    /// Plays the agent on the last check (see [`Request::Play`]).
    fn play(
        &mut self,
        seed: u64,
        actions: &[String],
        controller_moves: usize,
        max_steps: usize,
    ) -> Result<Reply, ErrorReply> {
        let check = self.check.as_ref().ok_or_else(no_check)?;
        let entry = self.prepared.as_ref().ok_or_else(no_check)?;
        if check.stage() != Stage::Done {
            return Err(ErrorReply::new(
                "play",
                "the check is not over: play once its certificate is done",
            ));
        }
        let model = &check.prepared().model;
        let moves = actions
            .iter()
            .map(|name| {
                model
                    .actions
                    .iter()
                    .position(|a| a == name)
                    .map(|a| a as u32)
                    .ok_or_else(|| {
                        ErrorReply::new(
                            "play",
                            format!(
                                "unknown action `{name}` (the model's actions: {})",
                                quoted(&model.actions)
                            ),
                        )
                    })
            })
            .collect::<Result<Vec<u32>, ErrorReply>>()?;
        if self.play.is_none() {
            let cert = check.certificate().ok_or_else(no_check)?;
            let source = cert.source.to_string();
            let controller = cert.controller.as_ref().map(|c| (source.as_str(), c));
            let ctx = PlayContext::new(check, &entry.dra, controller, &chain_config())
                .map_err(|e| ErrorReply::new("play", e))?;
            self.play = Some(ctx);
        }
        let ctx = self.play.as_ref().expect("built above");
        Ok(Reply::Play(Box::new(ctx.play(
            check,
            seed,
            &moves,
            controller_moves,
            max_steps,
        ))))
    }

    /// Starts grading (see [`Request::GradeStart`]).
    fn grade_start(&mut self, formula: &str, threshold: Option<f64>) -> Result<Reply, ErrorReply> {
        self.grading = None;
        let model = self.model.as_ref().ok_or_else(no_model)?;
        let checked = props::formula_query(formula, &model.pomdp).ltl;
        if checked != formula {
            parse_formula(formula)?;
        }
        let config = EvaluateConfig {
            chain: chain_config(),
            ..EvaluateConfig::default()
        };
        let (grading, started): (Grading, GradeStarted) =
            Grading::new(&model.pomdp, &model.name, &checked, threshold, &config)?;
        self.grading = Some(grading);
        Ok(Reply::GradeStarted(started))
    }

    /// `grades_csv` or `grades_json`: every row since `grade_start`, in the command line's schema.
    fn export_grades(&self, what: &str) -> Result<ExportReply, ErrorReply> {
        let grading = self
            .grading
            .as_ref()
            .ok_or_else(|| ErrorReply::new("export", "no grades yet: grade some files first"))?;
        let (filename, mime, text) = match what {
            "grades_csv" => ("grades.csv", "text/csv", grading.csv()),
            "grades_json" => ("grades.json", "application/json", grading.json()),
            other => {
                return Err(ErrorReply::new(
                    "export",
                    format!("unknown export `{other}` (expected grades_csv or grades_json)"),
                ))
            }
        };
        Ok(ExportReply {
            filename: filename.to_string(),
            mime: mime.to_string(),
            text,
        })
    }

    /// A file of the last check for download (see [`Request::Export`]).
    fn export(&self, what: &str) -> Result<ExportReply, ErrorReply> {
        let check = self.check_ref()?;
        let entry = self.entry()?;
        let file = |filename: &str, mime: &str, text: String| ExportReply {
            filename: filename.to_string(),
            mime: mime.to_string(),
            text,
        };
        let dra = &entry.dra;
        let problem = &entry.prepared.problem;
        Ok(match what {
            "hoa" => file("automaton.hoa", "text/plain", automaton::hoa::to_hoa(dra)),
            "dot" => file("automaton.dot", "text/vnd.graphviz", automaton::dot::to_dot(dra)),
            "product" => file("product.pomdp", "text/plain", model::cassandra::write(&problem.pomdp)),
            "policy_xml" => file("product.policy", "application/xml", crate::solver::policy_xml::write(&check.policy())),
            "policy_json" => file("policy.json", "application/json", alpha_file::write_json(&check.policy(), &problem.pomdp)),
            "result_json" => {
                let json = ResultJson {
                    model: self.model.as_ref().map_or("", |m| m.name.as_str()),
                    formula: &entry.formula,
                    solver: &check.config().solver.to_string(),
                    precision: check.config().precision,
                    progress: step_reply(&check.progress()),
                    product: product_reply(entry),
                };
                file("result.json", "application/json", serde_json::to_string_pretty(&json).unwrap_or_default())
            }
            other => return Err(ErrorReply::new("export", format!("unknown export `{other}` (expected hoa, dot, product, policy_json, policy_xml or result_json)"))),
        })
    }

    /// `controller_fsc` (pomcheck-fsc/1 JSON, as `pomcheck check --controller-out` writes it) or
    /// `controller_dot` of the controller shown.
    fn export_controller(&self, what: &str) -> Result<ExportReply, ErrorReply> {
        let model = self.model.as_ref().ok_or_else(no_model)?;
        let shown = self.controller.as_ref().ok_or_else(no_controller)?;
        let file = |filename: &str, mime: &str, text: String| ExportReply {
            filename: filename.to_string(),
            mime: mime.to_string(),
            text,
        };
        match what {
            "controller_fsc" => Ok(file(
                "controller.fsc.json",
                "application/json",
                fsc::write(&shown.controller, &model.pomdp),
            )),
            "controller_fsc_merged" => Ok(file(
                "controller-merged.fsc.json",
                "application/json",
                fsc::write(&shown.merged.controller, &model.pomdp),
            )),
            "controller_dot" => Ok(file(
                "controller.dot",
                "text/vnd.graphviz",
                controller_reply(shown, &model.pomdp, MAX_EXPORTED_NODES, usize::MAX).dot,
            )),
            other => Err(ErrorReply::new(
                "export",
                format!("unknown export `{other}` (expected controller_fsc, controller_fsc_merged or controller_dot)"),
            )),
        }
    }
}

/// The paper's formulas for each built-in domain (`domains.md`).
fn example_formulas(spec: &str) -> Vec<NamedFormula> {
    let named = |pairs: &[(&str, &str)]| {
        pairs
            .iter()
            .map(|(n, t)| NamedFormula {
                name: n.to_string(),
                text: t.to_string(),
            })
            .collect()
    };
    if spec.starts_with("gridworld") {
        named(&[("φ1", "!C U A & !C U B"), ("φ2", "G !C")])
    } else if spec.starts_with("rocksample") {
        named(&[
            ("φ3", "F good & F exit & G !bad"),
            ("φ2", "F good & F exit"),
            ("φ1", "G !bad"),
        ])
    } else if spec.starts_with("drone") {
        named(&[("φ", "!det U b")])
    } else {
        Vec::new()
    }
}

fn catalog() -> Vec<CatalogEntry> {
    model::load::builtin_specs()
        .into_iter()
        .map(|b| CatalogEntry {
            formulas: example_formulas(&b.spec),
            group: "The paper's domains".to_string(),
            spec: b.spec,
            description: b.description,
            states: b.states,
            actions: b.actions,
            observations: b.observations,
        })
        .collect()
}

fn load(source: &ModelSource) -> Result<(LoadedModel, LoadTimings), ErrorReply> {
    let t = Instant::now();
    let loaded = match source {
        ModelSource::Builtin { spec } => {
            if !model::load::is_spec(spec) {
                return Err(ErrorReply::new(
                    "model",
                    format!("unknown model spec `{spec}`"),
                ));
            }
            let pomdp = model::load::generate(spec).map_err(|e| ErrorReply::new("model", e))?;
            LoadedModel {
                spec: Some(spec.clone()),
                layout: model::domains::layout(spec),
                ..loaded_model("builtin", spec, Loaded::from(pomdp), Vec::new())
            }
        }
        ModelSource::Cassandra { text, labels } => read_text(
            "",
            "your .pomdp model",
            Format::Pomdp,
            text,
            labels.as_deref(),
            None,
        )?,
        ModelSource::Json { text } => {
            read_text("", "your JSON model", Format::Json, text, None, None)?
        }
        ModelSource::File {
            name,
            text,
            labels,
            constants,
        } => {
            let shown = if name.is_empty() {
                "your model"
            } else {
                name.as_str()
            };
            let format = Format::of(name, text);
            read_text(
                name,
                shown,
                format,
                text,
                labels.as_deref(),
                constants.as_deref(),
            )?
        }
    };
    let build_ms = ms_since(t);
    let t = Instant::now();
    model::validate(&loaded.pomdp)
        .map_err(|e| ErrorReply::new("model", format!("invalid model: {e}")))?;
    let timings = LoadTimings {
        build_ms,
        validate_ms: ms_since(t),
        reused: false,
    };
    Ok((loaded, timings))
}

/// `name: ` for messages about a named file, nothing for pasted text.
fn prefix(name: &str) -> String {
    if name.is_empty() {
        String::new()
    } else {
        format!("{name}: ")
    }
}

/// A model's text through the core's one loader ([`model::load::load_format`], what `pomcheck`
/// runs on a file): `.pomdp` rows renormalised, a PRISM program with the `constants` given
/// (`N=6,R=2`), then the label sidecar (`.pomdp`) applied; errors at a line and column carry the
/// caret.
fn read_text(
    name: &str,
    shown: &str,
    format: Format,
    text: &str,
    labels: Option<&str>,
    constants: Option<&str>,
) -> Result<LoadedModel, ErrorReply> {
    let constants = match constants {
        Some(spec) if format == Format::Prism => model::prism::parse_constants(spec)
            .map_err(|e| ErrorReply::new("constants", format!("{}{e}", prefix(name))))?,
        _ => Vec::new(),
    };
    let config = model::load::LoadConfig {
        constants: constants.clone(),
        ..model::load::LoadConfig::default()
    };
    let mut loaded = model::load::load_format(name, format, text, &config).map_err(|e| {
        let message = format!("{}{}", prefix(name), e.detail());
        match e.position() {
            Some((line, column)) => ErrorReply::at("model", message, text, line, column),
            None => ErrorReply::new("model", message),
        }
    })?;
    if let Some(labels) = labels.filter(|l| !l.trim().is_empty() && format == Format::Pomdp) {
        let err = |e: &dyn std::fmt::Display| ErrorReply::new("model", format!("labels: {e}"));
        let spec = model::labels::parse_sidecar(labels).map_err(|e| err(&e))?;
        model::labels::apply(&mut loaded.pomdp, &spec).map_err(|e| err(&e))?;
    }
    Ok(loaded_model(format.name(), shown, loaded, constants))
}

/// The session's model from the loader's.
fn loaded_model(
    format: &'static str,
    name: &str,
    loaded: Loaded,
    constants: Vec<(String, String)>,
) -> LoadedModel {
    let (vars, scope) = match loaded.program {
        Some(p) => (
            Some(OwnedVariables {
                names: p.variables,
                valuations: p.valuations,
                deadlocks: p.deadlocks,
            }),
            Some(p.scope),
        ),
        None => (None, None),
    };
    LoadedModel {
        name: name.to_string(),
        format,
        spec: None,
        pomdp: loaded.pomdp,
        vars,
        scope,
        constants,
        layout: None,
    }
}

/// The undefined constants of a PRISM program (see [`Request::ModelConstants`]); none for
/// another format.
fn model_constants(
    name: &str,
    text: &str,
) -> Result<Vec<model::prism::UndefinedConstant>, ErrorReply> {
    if Format::of(name, text) != Format::Prism {
        return Ok(Vec::new());
    }
    model::prism::undefined_constants(text).map_err(|e| {
        ErrorReply::at(
            "model",
            format!("{}{e}", prefix(name)),
            text,
            e.line,
            e.column,
        )
    })
}

/// `` `a`, `b`, `c` ``.
fn quoted(names: &[String]) -> String {
    names
        .iter()
        .map(|n| format!("`{n}`"))
        .collect::<Vec<_>>()
        .join(", ")
}

fn aps_of(m: &Pomdp) -> Vec<String> {
    m.labels.names().into_iter().map(str::to_string).collect()
}

fn model_info(loaded: &LoadedModel, timings: LoadTimings) -> ModelInfo {
    let m = &loaded.pomdp;
    ModelInfo {
        name: loaded.name.clone(),
        format: loaded.format.to_string(),
        disabled_sink: m
            .labels
            .state
            .contains_key(crate::model::prism::DISABLED_LABEL),
        states: m.states.len(),
        actions: m.actions.len(),
        observations: m.observations.len(),
        aps: aps_of(m),
        names: Names {
            states: m.states.clone(),
            actions: m.actions.clone(),
            observations: m.observations.clone(),
        },
        layout: loaded.layout.as_ref().map(grid_view),
        timings,
    }
}

/// The layout in the protocol's shape.
fn grid_view(l: &GridLayout) -> GridView {
    let cell = |c: [u32; 2]| (c[0] as usize, c[1] as usize);
    GridView {
        width: l.width as usize,
        height: l.height as usize,
        agents: l.agents.clone(),
        positions: l
            .positions
            .iter()
            .map(|p| (!p.is_empty()).then(|| p.iter().copied().map(cell).collect()))
            .collect(),
        cells: l
            .cells
            .iter()
            .map(|c| LabelledCell {
                x: c.x as usize,
                y: c.y as usize,
                label: c.label.clone(),
            })
            .collect(),
        rocks: l.rocks.iter().copied().map(cell).collect(),
        rock_bits: l.rock_bits.iter().map(|bits| rock_mask(bits)).collect(),
    }
}

/// A state's rocks as a bit mask (bit `k` set when rock `k` is good); `None` for a state without
/// rocks (off the grid). RockSample has at most a few rocks, far fewer than 32.
fn rock_mask(bits: &[bool]) -> Option<u32> {
    (!bits.is_empty()).then(|| {
        bits.iter()
            .enumerate()
            .filter(|&(k, &good)| good && k < 32)
            .fold(0, |mask, (k, _)| mask | 1 << k)
    })
}

fn parse_formula(text: &str) -> Result<Formula, ErrorReply> {
    ltl::parse(text).map_err(|e| ErrorReply {
        column: Some(e.column()),
        caret: Some(e.render(text)),
        ..ErrorReply::new("formula", format!("column {}: {}", e.column(), e.message()))
    })
}

fn translate(f: &Formula) -> Result<Dra, ErrorReply> {
    automaton::translate(f).map_err(|e| ErrorReply::new("automaton", e))
}

fn automaton_reply(dra: &Dra) -> AutomatonReply {
    AutomatonReply {
        view: AutomatonView::of(dra),
        dot: automaton::dot::to_dot(dra),
    }
}

/// The protocol's view of a check's progress.
pub fn step_reply(p: &pipeline::CheckProgress) -> StepReply {
    let s = &p.solver;
    StepReply {
        lower: s.lower,
        upper: s.upper,
        alpha_vectors: s.alpha_vectors,
        belief_points: s.belief_points,
        elapsed: p.elapsed,
        backups: s.backups,
        stage: p.stage.name().to_string(),
        done: p.done(),
        reason: s.stop.map_or(String::new(), |r| r.name().to_string()),
    }
}

/// The prepared problem's sizes and timings.
fn product_reply(entry: &PreparedEntry) -> ProductReply {
    let problem = &entry.prepared.problem;
    let s = &problem.stats;
    ProductReply {
        automaton_states: entry.dra.n_states,
        shortcut: s.shortcut,
        product_states: s.product_states,
        pomdp_states: problem.pomdp.n_states(),
        mecs: s.mecs,
        success_states: s.success_states,
        prob0: s.prob0,
        prob1: s.prob1,
        product_seconds: s.product_seconds,
        mec_seconds: s.mec_seconds,
        mdp_seconds: s.mdp_seconds,
        mdp_value: problem.mdp_value(),
        proxy_exact: problem.proxy_exact,
    }
}

/// A pipeline error as the page shows it: a formula error with its column and caret under
/// the formula text, any other with its stage.
fn pipeline_error(e: &pipeline::PipelineError, formula: &str) -> ErrorReply {
    match e {
        pipeline::PipelineError::Formula { error, .. } => ErrorReply {
            column: Some(error.column()),
            caret: Some(error.render(formula)),
            ..ErrorReply::new(
                "formula",
                format!("column {}: {}", error.column(), error.message()),
            )
        },
        pipeline::PipelineError::Product(_) => ErrorReply::new("product", e),
        pipeline::PipelineError::Solver(_) | pipeline::PipelineError::Config(_) => {
            ErrorReply::new("solver", e)
        }
        _ => ErrorReply::new("check", e),
    }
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
