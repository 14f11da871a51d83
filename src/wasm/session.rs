//! The session behind the worker: the pipeline's values between requests.
//!
//! One `Session` per worker. `load_model` replaces the model (and drops any check); `check`
//! builds automaton, product and solver and keeps them, so `step`, `simulate`, `monte_carlo` and
//! `export` work on the last check.
//!
//! Two caches, each of one entry: loading the built-in model that is already loaded keeps it
//! (generating `rocksample:7:8` takes a while, and the page reloads the model it shows after a
//! crash or a change of mind), and a check of the formula the previous check had, on the same
//! model, reuses its automaton and product (only the solver's settings changed). Answers say when
//! a cache was used (`timings.reused`, `timings.reused_product`) and where the core's time went.

use super::check::{Check, Product, ProductReply, Settings};
use super::protocol::{
    CandidateReply, CatalogEntry, CertifyReply, CheckTimings, ControllerReply, ErrorReply,
    EvaluateReply, ExportReply, GridView, LabelledCell, LoadTimings, ModelInfo, ModelSource,
    NamedFormula, Names, ParsedFormula, PropertyReply, PropsReply, Request,
};
use super::rollout;
use crate::automaton::{self, view::AutomatonView, Dra};
use crate::chain::ChainConfig;
use crate::controller::{self, fsc, Controller};
use crate::ltl::{self, Formula};
use crate::model::{self, domains::GridLayout, prism::PrismModel, Pomdp};
use crate::pipeline::{self, Certificate, CertifyConfig, EvaluateConfig};
use crate::props::{self, Variables};
use crate::solver::SolverConfig;
use serde::Serialize;
use wasm_bindgen::prelude::*;
use web_time::Instant;

/// One page's state in the core: the loaded model and the running or finished check.
#[wasm_bindgen]
#[derive(Default)]
pub struct Session {
    model: Option<LoadedModel>,
    /// The automaton and product of the last check on `model`.
    product: Option<(AutomatonReply, Product)>,
    check: Option<Check>,
    /// The last controller shown: the certified one of the last check, or an evaluated file's.
    controller: Option<Shown>,
}

/// A controller the page shows, with what its drawing and export need.
struct Shown {
    controller: Controller,
    /// The moves its exact evaluation saw (empty: none was built).
    used: Vec<(u32, u32, u32)>,
    /// Whether this controller certifies the last check's lower bound on a chain (the proxy is
    /// not exact): the Monte Carlo estimate then runs it on the model.
    on_model: bool,
    /// Its chain, built on the first rollout (it decides when an episode's verdict is known).
    chain: Option<crate::chain::Chain>,
}

/// The most controller nodes drawn on the page: Graphviz lays out a hundred boxes in about a
/// second in the browser (a 300-node plan took tens of seconds on a loaded machine), and a larger
/// picture is not read anyway. The page says how many were cut; the DOT export draws up to
/// [`MAX_EXPORTED_NODES`] (the CLI's `--controller-dot` limit), the pomcheck-fsc/1 export has all.
const MAX_DRAWN_NODES: usize = 100;
/// The most controller nodes in the DOT export.
const MAX_EXPORTED_NODES: usize = 500;

/// The page's chain limits: the core's states limit, half its memory (a tab has less room).
fn chain_config() -> ChainConfig {
    ChainConfig {
        max_bytes: 1 << 29,
        ..ChainConfig::default()
    }
}

/// A controller's drawing, of at most `max_nodes` nodes.
fn controller_reply(shown: &Shown, model: &Pomdp, max_nodes: usize) -> ControllerReply {
    let used = (!shown.used.is_empty()).then_some(shown.used.as_slice());
    let v = controller::view(&shown.controller, model, used, max_nodes);
    ControllerReply {
        dot: controller::view::to_dot(&v, None),
        drawn_nodes: v.nodes.len(),
        reachable_nodes: v.reachable_nodes,
        hidden_nodes: v.hidden_nodes,
        total_nodes: shown.controller.nodes.len(),
        exact_edges: used.is_some(),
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

#[wasm_bindgen]
impl Session {
    /// An empty session.
    #[wasm_bindgen(constructor)]
    pub fn new() -> Session {
        Session::default()
    }

    /// Answers one protocol request (`{kind, ...}`); throws an `ErrorReply` object on failure.
    pub fn handle(&mut self, request: JsValue) -> Result<JsValue, JsValue> {
        let request: Request = serde_wasm_bindgen::from_value(request).map_err(|e| {
            to_js(&ErrorReply::new(
                "protocol",
                format!("malformed request: {e}"),
            ))
        })?;
        self.answer(request).map_err(|e| to_js(&e))
    }
}

/// What `check` answers before the solver runs.
#[derive(Serialize)]
struct Started<'a> {
    /// The formula checked: the one asked for, with `G !"__disabled"` conjoined when the model
    /// has the sink for disabled actions (as `pomcheck check` does).
    formula: &'a str,
    automaton: &'a AutomatonReply,
    product: ProductReply,
    timings: CheckTimings,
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

impl Session {
    fn check_ref(&self) -> Result<&Check, ErrorReply> {
        self.check.as_ref().ok_or_else(no_check)
    }

    fn check_mut(&mut self) -> Result<&mut Check, ErrorReply> {
        self.check.as_mut().ok_or_else(no_check)
    }

    fn answer(&mut self, request: Request) -> Result<JsValue, ErrorReply> {
        match request {
            Request::Version => Ok(to_js(crate::VERSION)),
            Request::Catalog => Ok(to_js(&catalog())),
            Request::LoadModel { source } => {
                self.check = None;
                self.controller = None;
                let same = |m: &LoadedModel| match &source {
                    ModelSource::Builtin { spec } => m.spec.as_deref() == Some(spec.as_str()),
                    _ => false,
                };
                if let Some(m) = self.model.as_ref().filter(|m| same(m)) {
                    let timings = LoadTimings {
                        reused: true,
                        ..LoadTimings::default()
                    };
                    return Ok(to_js(&model_info(m, timings)));
                }
                self.model = None;
                self.product = None;
                let (loaded, timings) = load(&source)?;
                let info = model_info(&loaded, timings);
                self.model = Some(loaded);
                Ok(to_js(&info))
            }
            Request::LoadProps { text, name } => {
                let model = self.model.as_mut().ok_or_else(no_model)?;
                let vars = model.vars.as_ref().map(OwnedVariables::view);
                let queries =
                    props::queries(&text, &mut model.pomdp, vars.unwrap_or_default(), None)
                        .map_err(|e| {
                            let prefix =
                                name.as_deref().map_or(String::new(), |n| format!("{n}: "));
                            ErrorReply::at("props", format!("{prefix}{e}"), &text, e.line, e.column)
                        })?;
                // The model's labels changed: a cached product of an older formula stays valid
                // (it used none of the new labels), so the cache is kept.
                Ok(to_js(&PropsReply {
                    properties: queries
                        .into_iter()
                        .map(|q| PropertyReply {
                            name: q.name,
                            ltl: q.ltl,
                            line: q.line.unwrap_or(0),
                        })
                        .collect(),
                    aps: aps_of(&model.pomdp),
                }))
            }
            Request::ParseFormula { text } => {
                let f = parse_formula(&text)?;
                Ok(to_js(&ParsedFormula {
                    formula: f.to_string(),
                    atoms: f.atoms(),
                }))
            }
            Request::Automaton { formula } => {
                let dra = translate(&parse_formula(&formula)?)?;
                Ok(to_js(&automaton_reply(&dra)))
            }
            Request::DebugPanic => {
                super::debug_panic();
                Ok(JsValue::NULL)
            }
            Request::DebugBusy { ms } => {
                let until = ms.clamp(0.0, 60_000.0) / 1000.0;
                let start = Instant::now();
                while start.elapsed().as_secs_f64() < until {
                    std::hint::spin_loop();
                }
                Ok(JsValue::NULL)
            }
            Request::Check {
                formula,
                solver,
                precision,
                timeout_ms,
                max_backups,
            } => {
                self.check = None;
                self.controller = None;
                let model = self.model.as_ref().ok_or_else(no_model)?;
                let settings =
                    Settings::new(&solver, precision, timeout_ms)?.with_max_backups(max_backups);
                let asked = formula;
                let formula = props::formula_query(&asked, &model.pomdp).ltl;
                if formula != asked {
                    // Errors are shown under the text as typed, not the conjunction.
                    parse_formula(&asked)?;
                }
                let mut timings = CheckTimings::default();
                let reuse = self
                    .product
                    .as_ref()
                    .is_some_and(|(_, p)| p.formula == formula);
                if reuse {
                    timings.reused_product = true;
                } else {
                    self.product = None;
                    let t = Instant::now();
                    let f = parse_formula(&formula)?;
                    timings.parse_ms = ms_since(t);
                    let t = Instant::now();
                    let dra = translate(&f)?;
                    timings.translate_ms = ms_since(t);
                    let t = Instant::now();
                    let automaton = automaton_reply(&dra);
                    timings.automaton_view_ms = ms_since(t);
                    let t = Instant::now();
                    let product = Product::build(&model.pomdp, &formula, &f, dra)?;
                    timings.product_ms = ms_since(t);
                    self.product = Some((automaton, product));
                }
                let (automaton, product) = self.product.as_ref().ok_or_else(no_check)?;
                let t = Instant::now();
                let check = Check::new(product, &settings)?;
                timings.solver_init_ms = ms_since(t);
                let started = Started {
                    formula: &formula,
                    automaton,
                    product: check.product_reply(),
                    timings,
                };
                let answer = to_js(&started);
                self.check = Some(check);
                Ok(answer)
            }
            Request::Step { budget_ms } => Ok(to_js(&self.check_mut()?.step(budget_ms))),
            Request::PolicyAction { belief } => {
                let check = self.check_ref()?;
                let n = check.pomdp.n_states();
                let mut b: Vec<(u32, f64)> = Vec::with_capacity(belief.len());
                for (s, p) in belief {
                    if s >= n || !(p.is_finite() && p >= 0.0) {
                        return Err(ErrorReply::new("policy", format!("belief entry ({s}, {p}) is not a probability of one of the {n} product states")));
                    }
                    b.push((s as u32, p));
                }
                b.sort_by_key(|e| e.0);
                let a = check.policy().action(&b);
                Ok(to_js(&(a, check.pomdp.actions.get(a as usize))))
            }
            Request::Simulate { seed, max_steps } => {
                let max_steps = max_steps.min(10_000);
                let check = self.check.as_ref().ok_or_else(no_check)?;
                // The controller behind the lower bound (or the evaluated one) runs on the model,
                // so the page can show its current node; without one, the α-vector policy.
                match (&mut self.controller, &self.model) {
                    (Some(shown), Some(model)) => {
                        if shown.chain.is_none() {
                            let ch = crate::chain::build(
                                &model.pomdp,
                                &check.dra,
                                &shown.controller,
                                &chain_config(),
                            )
                            .map_err(|e| ErrorReply::new("simulate", e))?;
                            shown.chain = Some(ch);
                        }
                        let ch = shown.chain.as_ref().expect("built above");
                        let ep = rollout::simulate_controller(
                            &model.pomdp,
                            &check.dra,
                            &shown.controller,
                            ch,
                            seed,
                            max_steps,
                        )
                        .map_err(|e| ErrorReply::new("simulate", e))?;
                        Ok(to_js(&ep))
                    }
                    _ => Ok(to_js(&rollout::simulate(check, seed, max_steps))),
                }
            }
            Request::MonteCarlo {
                episodes,
                seed,
                max_steps,
            } => {
                let check = self.check_ref()?;
                let (episodes, max_steps) = (episodes.min(1_000_000), max_steps.min(10_000));
                match (&self.controller, &self.model) {
                    (Some(shown), Some(model)) if shown.on_model => {
                        let mc = rollout::monte_carlo_controller(
                            &model.pomdp,
                            &check.dra,
                            &shown.controller,
                            episodes,
                            seed,
                            max_steps,
                        )
                        .map_err(|e| ErrorReply::new("simulate", e))?;
                        Ok(to_js(&mc))
                    }
                    _ => Ok(to_js(&rollout::monte_carlo(
                        check, episodes, seed, max_steps,
                    ))),
                }
            }
            Request::Certify => self.certify(),
            Request::Evaluate {
                formula,
                policy,
                name,
            } => self.evaluate(&formula, &policy, name.as_deref()),
            Request::Export { what } => {
                let name = self.model.as_ref().map_or("", |m| m.name.as_str());
                if what.starts_with("controller_") {
                    return Ok(to_js(&self.export_controller(&what)?));
                }
                Ok(to_js(&self.check_ref()?.export(&what, name)?))
            }
        }
    }
}

impl Session {
    /// The certified lower bound of the last check (see [`Request::Certify`]).
    fn certify(&mut self) -> Result<JsValue, ErrorReply> {
        let check = self.check.as_ref().ok_or_else(no_check)?;
        let model = self.model.as_ref().ok_or_else(no_model)?;
        // A stopped check has a plan too: its value is certified like a finished one's.
        let p = check.progress();
        let (proxy_lower, upper) = (p.lower.max(0.0), p.upper.min(1.0));
        let config = CertifyConfig {
            chain: chain_config(),
            // Planning towards winning supports, capped: the worker is busy meanwhile.
            // With a work budget it gets the same budget and no clock, so a link reproduces.
            planner: Some(SolverConfig {
                precision: check.precision,
                timeout: if check.max_backups.is_some() {
                    None
                } else {
                    Some(10.0)
                },
                max_backups: check.max_backups,
                ..SolverConfig::default()
            }),
            ..CertifyConfig::default()
        };
        let policy = check.policy();
        let cert: Certificate = pipeline::certify(
            &model.pomdp,
            Some(&check.dra),
            &check.problem,
            &policy,
            proxy_lower,
            &config,
        );
        self.controller = cert.controller.clone().map(|controller| Shown {
            controller,
            used: cert.used.clone(),
            on_model: !cert.proxy_exact && cert.chain_states > 0,
            chain: None,
        });
        let reply = CertifyReply {
            lower: cert.lower.min(upper),
            upper,
            overstated: proxy_lower > cert.lower + 1e-9,
            source: cert.source,
            proxy_lower,
            proxy_exact: cert.proxy_exact,
            chain_states: cert.chain_states,
            seconds: cert.seconds,
            candidates: cert
                .candidates
                .into_iter()
                .map(|c| CandidateReply {
                    name: c.name,
                    value: c.value,
                    chain_states: c.chain_states,
                    nodes: c.nodes,
                    error: c.error,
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
                .map(|s| controller_reply(s, &model.pomdp, MAX_DRAWN_NODES)),
        };
        Ok(to_js(&reply))
    }

    /// Evaluates a policy file on the loaded model (see [`Request::Evaluate`]).
    fn evaluate(
        &mut self,
        formula: &str,
        policy: &str,
        name: Option<&str>,
    ) -> Result<JsValue, ErrorReply> {
        let model = self.model.as_ref().ok_or_else(no_model)?;
        let formula = props::formula_query(formula, &model.pomdp).ltl;
        let config = EvaluateConfig {
            chain: chain_config(),
            ..EvaluateConfig::default()
        };
        let e = pipeline::evaluate(&model.pomdp, &formula, policy, &config).map_err(|e| {
            let prefix = name.map_or(String::new(), |n| format!("{n}: "));
            match &e {
                pipeline::PipelineError::Formula { error, rendered } => ErrorReply {
                    column: Some(error.column()),
                    caret: Some(rendered.clone()),
                    ..ErrorReply::new("formula", e.to_string())
                },
                _ => ErrorReply::new("evaluate", format!("{prefix}{e}")),
            }
        })?;
        // The moves the chain visits are drawn.
        let shown = Shown {
            used: e.chain.used.clone(),
            controller: e.controller,
            on_model: false,
            chain: None,
        };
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
            controller: controller_reply(&shown, &model.pomdp, MAX_DRAWN_NODES),
        };
        self.controller = Some(shown);
        Ok(to_js(&reply))
    }

    /// `controller_fsc` (pomcheck-fsc/1 JSON, as `pomcheck check --controller-out` writes it) or
    /// `controller_dot` of the controller shown.
    fn export_controller(&self, what: &str) -> Result<ExportReply, ErrorReply> {
        let model = self.model.as_ref().ok_or_else(no_model)?;
        let shown = self.controller.as_ref().ok_or_else(|| {
            ErrorReply::new(
                "export",
                "no controller yet: check a formula (and wait for its certificate) or evaluate a policy",
            )
        })?;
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
            "controller_dot" => Ok(file(
                "controller.dot",
                "text/vnd.graphviz",
                controller_reply(shown, &model.pomdp, MAX_EXPORTED_NODES).dot,
            )),
            other => Err(ErrorReply::new(
                "export",
                format!("unknown export `{other}` (expected controller_fsc or controller_dot)"),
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
    let err = |e: &dyn std::fmt::Display| ErrorReply::new("model", e);
    let t = Instant::now();
    let plain = |format, name: &str, pomdp| LoadedModel {
        name: name.to_string(),
        format,
        spec: None,
        pomdp,
        vars: None,
        layout: None,
    };
    let loaded = match source {
        ModelSource::Builtin { spec } => {
            if !model::load::is_spec(spec) {
                return Err(ErrorReply::new(
                    "model",
                    format!("unknown model spec `{spec}`"),
                ));
            }
            LoadedModel {
                spec: Some(spec.clone()),
                layout: model::domains::layout(spec),
                ..plain(
                    "builtin",
                    spec,
                    model::load::generate(spec).map_err(|e| err(&e))?,
                )
            }
        }
        ModelSource::Cassandra { text, labels } => plain(
            "pomdp",
            "your .pomdp model",
            read_cassandra("", text, labels.as_deref())?,
        ),
        ModelSource::Json { text } => plain(
            "json",
            "your JSON model",
            model::json::parse(text).map_err(|e| err(&e))?,
        ),
        ModelSource::File { name, text, labels } => {
            let shown = if name.is_empty() {
                "your model"
            } else {
                name.as_str()
            };
            match format_of(name, text) {
                "pomdp" => plain(
                    "pomdp",
                    shown,
                    read_cassandra(name, text, labels.as_deref())?,
                ),
                "json" => plain(
                    "json",
                    shown,
                    model::json::parse(text).map_err(|e| err(&format!("{}{e}", prefix(name))))?,
                ),
                format => {
                    let parsed = if format == "drn" {
                        model::drn::parse(text).map_err(|e| (e.line, e.column, e.to_string()))
                    } else {
                        model::prism::parse(text).map_err(|e| (e.line, e.column, e.to_string()))
                    };
                    let m = parsed.map_err(|(line, column, message)| {
                        ErrorReply::at(
                            "model",
                            format!("{}{message}", prefix(name)),
                            text,
                            line,
                            column,
                        )
                    })?;
                    with_variables(format, shown, m)
                }
            }
        }
    };
    let build_ms = ms_since(t);
    let t = Instant::now();
    model::validate(&loaded.pomdp).map_err(|e| err(&format!("invalid model: {e}")))?;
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

/// A `.pomdp` text with its rows renormalised as the CLI's loader does and its label sidecar
/// applied; errors at a line and column carry the caret.
fn read_cassandra(name: &str, text: &str, labels: Option<&str>) -> Result<Pomdp, ErrorReply> {
    let mut m = model::cassandra::parse(text).map_err(|e| {
        ErrorReply::at(
            "model",
            format!("{}{e}", prefix(name)),
            text,
            e.line,
            e.column,
        )
    })?;
    model::load::renormalise(
        &mut m,
        model::load::LoadConfig::default().renormalise_tolerance,
    );
    if let Some(labels) = labels.filter(|l| !l.trim().is_empty()) {
        let err = |e: &dyn std::fmt::Display| ErrorReply::new("model", format!("labels: {e}"));
        let spec = model::labels::parse_sidecar(labels).map_err(|e| err(&e))?;
        model::labels::apply(&mut m, &spec).map_err(|e| err(&e))?;
    }
    Ok(m)
}

fn with_variables(format: &'static str, name: &str, m: PrismModel) -> LoadedModel {
    LoadedModel {
        name: name.to_string(),
        format,
        spec: None,
        pomdp: m.pomdp,
        vars: Some(OwnedVariables {
            names: m.variables,
            valuations: m.valuations,
            deadlocks: m.deadlocks,
        }),
        layout: None,
    }
}

/// The format of a model file: by the extension of `name` as `pomcheck`'s loader decides
/// (`.pomdp`, `.json`, `.prism`/`.pm`, `.drn`), else by the text (pasted models): JSON starts
/// with `{`, DRN's first directive is `@type:`, a PRISM file's first word (after `//` comments)
/// is a model type or `module`/`const`; anything else is read as `.pomdp`.
fn format_of(name: &str, text: &str) -> &'static str {
    let ext = name.rsplit_once('.').map(|(_, e)| e.to_ascii_lowercase());
    match ext.as_deref() {
        Some("pomdp") => return "pomdp",
        Some("json") => return "json",
        Some("prism") | Some("pm") => return "prism",
        Some("drn") => return "drn",
        _ => {}
    }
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
        "json"
    } else if first.starts_with('@') {
        "drn"
    } else if matches!(
        word,
        "pomdp" | "mdp" | "dtmc" | "ctmc" | "smg" | "module" | "const" | "formula" | "label"
    ) {
        "prism"
    } else {
        "pomdp"
    }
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

/// The automaton as the page draws it.
#[derive(Serialize)]
struct AutomatonReply {
    view: AutomatonView,
    dot: String,
}

fn automaton_reply(dra: &Dra) -> AutomatonReply {
    AutomatonReply {
        view: AutomatonView::of(dra),
        dot: automaton::dot::to_dot(dra),
    }
}

pub(super) fn to_js<T: Serialize + ?Sized>(value: &T) -> JsValue {
    value
        .serialize(&serde_wasm_bindgen::Serializer::json_compatible())
        .unwrap_or(JsValue::NULL)
}
