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
    CatalogEntry, CheckTimings, ErrorReply, GridView, LabelledCell, LoadTimings, ModelInfo,
    ModelSource, NamedFormula, Names, ParsedFormula, Request,
};
use super::rollout;
use crate::automaton::{self, view::AutomatonView, Dra};
use crate::ltl::{self, Formula};
use crate::model::{self, domains::GridLayout, Pomdp};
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
}

/// A loaded model and what the page needs to draw it.
struct LoadedModel {
    name: String,
    /// The built-in spec it was generated from, if any.
    spec: Option<String>,
    pomdp: Pomdp,
    layout: Option<GridLayout>,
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
            Request::Check {
                formula,
                solver,
                precision,
                timeout_ms,
                max_backups,
            } => {
                self.check = None;
                let model = self.model.as_ref().ok_or_else(no_model)?;
                let settings =
                    Settings::new(&solver, precision, timeout_ms)?.with_max_backups(max_backups);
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
                    let product = Product::build(&model.pomdp, &formula, dra)?;
                    timings.product_ms = ms_since(t);
                    self.product = Some((automaton, product));
                }
                let (automaton, product) = self.product.as_ref().ok_or_else(no_check)?;
                let t = Instant::now();
                let check = Check::new(product, &settings)?;
                timings.solver_init_ms = ms_since(t);
                let started = Started {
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
            Request::Simulate { seed, max_steps } => Ok(to_js(&rollout::simulate(
                self.check_ref()?,
                seed,
                max_steps.min(10_000),
            ))),
            Request::MonteCarlo {
                episodes,
                seed,
                max_steps,
            } => Ok(to_js(&rollout::monte_carlo(
                self.check_ref()?,
                episodes.min(1_000_000),
                seed,
                max_steps.min(10_000),
            ))),
            Request::Export { what } => {
                let name = self.model.as_ref().map_or("", |m| m.name.as_str());
                Ok(to_js(&self.check_ref()?.export(&what, name)?))
            }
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
    let (pomdp, layout) = match source {
        ModelSource::Builtin { spec } => {
            if !model::load::is_spec(spec) {
                return Err(ErrorReply::new(
                    "model",
                    format!("unknown model spec `{spec}`"),
                ));
            }
            (
                model::load::generate(spec).map_err(|e| err(&e))?,
                model::domains::layout(spec),
            )
        }
        ModelSource::Cassandra { text, labels } => {
            let mut m = model::cassandra::parse(text).map_err(|e| err(&e))?;
            model::load::renormalise(
                &mut m,
                model::load::LoadConfig::default().renormalise_tolerance,
            );
            if let Some(labels) = labels.as_deref().filter(|l| !l.trim().is_empty()) {
                let spec = model::labels::parse_sidecar(labels).map_err(|e| err(&e))?;
                model::labels::apply(&mut m, &spec).map_err(|e| err(&e))?;
            }
            (m, None)
        }
        ModelSource::Json { text } => (model::json::parse(text).map_err(|e| err(&e))?, None),
    };
    let build_ms = ms_since(t);
    let t = Instant::now();
    model::validate(&pomdp).map_err(|e| err(&e))?;
    let timings = LoadTimings {
        build_ms,
        validate_ms: ms_since(t),
        reused: false,
    };
    let name = match source {
        ModelSource::Builtin { spec } => spec.clone(),
        ModelSource::Cassandra { .. } => "your .pomdp model".to_string(),
        ModelSource::Json { .. } => "your JSON model".to_string(),
    };
    let spec = match source {
        ModelSource::Builtin { spec } => Some(spec.clone()),
        _ => None,
    };
    let loaded = LoadedModel {
        name,
        spec,
        pomdp,
        layout,
    };
    Ok((loaded, timings))
}

fn model_info(loaded: &LoadedModel, timings: LoadTimings) -> ModelInfo {
    let m = &loaded.pomdp;
    ModelInfo {
        name: loaded.name.clone(),
        states: m.states.len(),
        actions: m.actions.len(),
        observations: m.observations.len(),
        aps: m.labels.names().into_iter().map(str::to_string).collect(),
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
        stage: "formula".to_string(),
        message: format!("column {}: {}", e.column(), e.message()),
        column: Some(e.column()),
        caret: Some(e.render(text)),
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
