//! The worker protocol: every request the page can send and every answer it gets, as serde types.
//!
//! The page posts `{id, kind, ...fields}` to the worker; the worker hands the object to the wasm
//! adapter, which deserialises it into a [`Request`] (tagged by `kind`, named fields, snake
//! case), has [`super::Session::answer`] run it and serialises the [`Reply`]. A malformed request (unknown kind,
//! missing or mistyped field) is an [`ErrorReply`] with stage `protocol`, never a panic. Extra
//! fields (the page's `id`) are ignored.
//!
//! Typing the protocol here rather than in JavaScript keeps one definition of every message; the
//! alternative, hand-written JS objects checked field by field in the worker, drifts from the core.

use serde::{Deserialize, Serialize};

use super::play::PlayReply;
use super::rollout::{Episode, MonteCarlo};
use crate::automaton::view::AutomatonView;
use crate::controller::table::TablePage;
use crate::pipeline::evaluate::{GradeRow, GradeSummary};

/// One request from the page.
#[derive(Clone, Debug, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum Request {
    /// The crate version.
    Version,
    /// The built-in models (the paper's domains, the classic benchmarks) with their sizes.
    Catalog,
    /// Loads a model into the session, replacing any previous one (and its check).
    LoadModel {
        /// Where the model comes from.
        source: ModelSource,
    },
    /// The constants a PRISM program declares without a value (`const int N;`), in declaration
    /// order, without exploring it: what the page asks the user for before loading. Empty for
    /// any other format.
    ModelConstants {
        /// The file name, for the format (see [`ModelSource::File`]).
        #[serde(default)]
        name: String,
        /// The model text.
        text: String,
    },
    /// Reads a PRISM/Storm property file (`Pmax=? [ φ ]`, one a line) against the loaded model:
    /// each property as an LTL formula (the labels its comparisons need are added to the model).
    LoadProps {
        /// The `.props` text.
        text: String,
        /// The file's name, for messages.
        #[serde(default)]
        name: Option<String>,
    },
    /// Parses a formula: its normal form and atomic propositions, or an error with a column.
    ParseFormula {
        /// The formula, Spot syntax.
        text: String,
    },
    /// The automaton of a formula (view and DOT), without a model.
    Automaton {
        /// The formula, Spot syntax.
        formula: String,
    },
    /// Prepares a check on the loaded model: automaton, product, solver. The worker then calls
    /// [`Request::Step`] until the answer says `done`.
    Check {
        /// The formula, Spot syntax.
        formula: String,
        /// The solver.
        #[serde(default = "default_solver")]
        solver: String,
        /// The target gap UB − LB.
        #[serde(default = "default_precision")]
        precision: f64,
        /// Wall-clock limit of the solve, in milliseconds.
        #[serde(default = "default_timeout_ms")]
        timeout_ms: u64,
        /// Stop after this many backups (a budget of work: the same run on every machine).
        #[serde(default)]
        max_backups: Option<u64>,
    },
    /// Ends the solving stage of the running check (the page's Stop): the next `step` stops
    /// the solver, and the certificate follows in its own steps.
    StopCheck,
    /// Steps the running check for about `budget_ms` milliseconds (the solver's units of work,
    /// or one unit of its certificate).
    Step {
        /// The time budget of this slice.
        budget_ms: f64,
    },
    /// Certifies the last check's (finished or stopped) lower bound on `Pr^max(b0 ⊨ φ)` itself
    /// ([`crate::pipeline::certify()`]): which controller achieves it, its drawing, and whether the
    /// reachability proxy overstates φ.
    Certify,
    /// Evaluates a policy file (`pomcheck-fsc/1`, Pomcheck's policy JSON or a SARSOP `.policy`)
    /// on the loaded model for a formula, exactly ([`crate::pipeline::evaluate()`]).
    Evaluate {
        /// The formula, Spot syntax.
        formula: String,
        /// The policy file's text.
        policy: String,
        /// The file's name, for messages.
        #[serde(default)]
        name: Option<String>,
    },
    /// The policy's action at a belief over product states.
    PolicyAction {
        /// Sparse belief: `(product state, probability)` pairs.
        belief: Vec<(usize, f64)>,
    },
    /// Simulates one episode of the policy.
    Simulate {
        /// The random seed.
        seed: u64,
        /// The episode length limit.
        #[serde(default = "default_max_steps")]
        max_steps: usize,
    },
    /// Simulates a batch of episodes: the estimate and its 95% interval as they grow.
    MonteCarlo {
        /// How many episodes.
        episodes: usize,
        /// The random seed.
        seed: u64,
        /// The episode length limit.
        #[serde(default = "default_max_steps")]
        max_steps: usize,
    },
    /// A file for download: `hoa`, `dot`, `product`, `policy_json`, `policy_xml`, `result_json`,
    /// after `certify` or `evaluate` `controller_fsc` (as evaluated), `controller_fsc_merged`
    /// (its equivalent nodes merged: what is drawn) and `controller_dot`, and after `grade`
    /// `grades_csv` and `grades_json`.
    Export {
        /// Which file.
        what: String,
    },
    /// Plays the agent on the last check (its certificate done): replays the episode of `seed`
    /// with `actions` (the student's moves, by name), then lets the certified controller make
    /// up to `controller_moves` moves, and answers the steps, how the episode ended, and at its
    /// last step every action's certified bounds ([`super::play`]).
    Play {
        /// The episode's seed.
        seed: u64,
        /// The actions played, by name, in order.
        #[serde(default)]
        actions: Vec<String>,
        /// Moves the controller makes after them (1: "the controller's move"; many: "let the
        /// controller finish").
        #[serde(default)]
        controller_moves: usize,
        /// The episode length limit (at most 10,000).
        #[serde(default = "default_play_steps")]
        max_steps: usize,
    },
    /// Starts grading submissions on the loaded model for a formula (the command line's
    /// `evaluate --policy A B … --threshold θ`): the formula is translated once; `grade` then
    /// grades one file at a time. The threshold must lie in [0, 1].
    GradeStart {
        /// The formula, Spot syntax.
        formula: String,
        /// The bar to pass (none: no verdicts, the values only).
        #[serde(default)]
        threshold: Option<f64>,
    },
    /// Grades one submission (`pomcheck-fsc/1`, Pomcheck's policy JSON or a SARSOP `.policy`):
    /// one row, a broken file a row with its error. Exports `grades_csv` and `grades_json` write
    /// every row since `grade_start`.
    Grade {
        /// The file's name as the rows show it (a folder's files: `folder/path/inside`).
        name: String,
        /// The file's text.
        text: String,
    },
    /// One page of the table of the controller shown (merged): rows matching `search`, from
    /// `offset`, at most `limit` ([`crate::controller::table`]).
    ControllerTable {
        /// Search terms (action or observation names, node numbers).
        #[serde(default)]
        search: String,
        /// Matching rows to skip.
        #[serde(default)]
        offset: usize,
        /// The most rows (at most 1,000).
        #[serde(default = "default_table_rows")]
        limit: usize,
    },
    /// Test hook: panics deliberately, so the tests can check that a crash reaches the page and a
    /// fresh worker takes over. Not reachable from the page's controls.
    DebugPanic,
    /// Test hook: keeps the worker busy for `ms` milliseconds without answering anything else, as
    /// a long certification does, so the tests can check that Stop replaces a worker that cannot
    /// stop by itself. Not reachable from the page's controls.
    DebugBusy {
        /// How long, in milliseconds (at most 60,000).
        ms: f64,
    },
}

fn default_solver() -> String {
    "sarsop".to_string()
}
fn default_precision() -> f64 {
    1e-3
}
fn default_timeout_ms() -> u64 {
    60_000
}
fn default_max_steps() -> usize {
    10_000
}
fn default_play_steps() -> usize {
    1_000
}
fn default_table_rows() -> usize {
    50
}

/// Where a model comes from.
#[derive(Clone, Debug, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum ModelSource {
    /// A built-in spec such as `rocksample:5:3`.
    Builtin {
        /// The spec.
        spec: String,
    },
    /// Cassandra `.pomdp` text, with an optional JSON label sidecar.
    Cassandra {
        /// The model text.
        text: String,
        /// The label sidecar (JSON text), if any.
        #[serde(default)]
        labels: Option<String>,
    },
    /// Pomcheck's JSON model format (labels included).
    Json {
        /// The model text.
        text: String,
    },
    /// A model file of any format the CLI reads: `.pomdp` (with an optional label sidecar),
    /// `.json`, explicit PRISM (`.prism`, `.pm`) or Storm's DRN (`.drn`), told apart by the
    /// name's extension, or by the text itself when the name has none of these (pasted text).
    File {
        /// The file name (`refuel-06.prism`), or empty for pasted text.
        #[serde(default)]
        name: String,
        /// The model text.
        text: String,
        /// The label sidecar (JSON text) of a `.pomdp` model, if any.
        #[serde(default)]
        labels: Option<String>,
        /// Values of a PRISM program's undefined constants, `N=5,R=3` (the command line's
        /// `--const`); they apply to its property file too.
        #[serde(default)]
        constants: Option<String>,
    },
}

/// A failed request, as the page shows it.
#[derive(Clone, Debug, Serialize)]
pub struct ErrorReply {
    /// The pipeline stage: `protocol`, `model`, `formula`, `automaton`, `product`, `solver`, …
    pub stage: String,
    /// The message (lower case, no final period).
    pub message: String,
    /// For an error in a model or property file: the 1-based line.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub line: Option<usize>,
    /// For an error in a formula or a file: the 1-based column.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub column: Option<usize>,
    /// The offending source line with a caret under the column.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub caret: Option<String>,
}

impl ErrorReply {
    /// An error of `stage` with `message`.
    pub fn new(stage: &str, message: impl ToString) -> ErrorReply {
        ErrorReply {
            stage: stage.to_string(),
            message: message.to_string(),
            line: None,
            column: None,
            caret: None,
        }
    }

    /// An error of `stage` at `line` and `column` of `text` (both from 1), with the message
    /// `prefix` + `message` and the line with a caret under the column.
    pub fn at(
        stage: &str,
        message: impl ToString,
        text: &str,
        line: usize,
        column: usize,
    ) -> ErrorReply {
        ErrorReply {
            line: Some(line),
            column: Some(column),
            caret: Some(caret(text, line, column)),
            ..ErrorReply::new(stage, message)
        }
    }
}

/// Line `line` of `text` (from 1) and a caret under byte column `column` (from 1), as the page
/// shows it under the text: `"  12 | [a] s=0 -> x;\n     |            ^"`. Tabs before the
/// column are kept, so the caret lines up; a line longer than 160 characters is cut around the
/// column.
pub fn caret(text: &str, line: usize, column: usize) -> String {
    let source = text.lines().nth(line.saturating_sub(1)).unwrap_or("");
    let mut at = column.saturating_sub(1).min(source.len());
    while !source.is_char_boundary(at) {
        at -= 1;
    }
    let (mut before, mut after) = (&source[..at], &source[at..]);
    let mut cut = "";
    if before.chars().count() > 100 {
        let skip = before.char_indices().rev().nth(60).map_or(0, |(i, _)| i);
        before = &before[skip..];
        cut = "…";
    }
    if let Some((end, _)) = after.char_indices().nth(60) {
        after = &after[..end];
    }
    let gutter = format!("{line:>4} | ");
    let pad: String = cut
        .chars()
        .chain(before.chars())
        .map(|c| if c == '\t' { '\t' } else { ' ' })
        .collect();
    format!(
        "{gutter}{cut}{before}{after}\n{:>w$} | {pad}^",
        "",
        w = gutter.len() - 3
    )
}

/// One entry of the model catalog.
#[derive(Clone, Debug, Serialize)]
pub struct CatalogEntry {
    /// The spec to load it with.
    pub spec: String,
    /// The group the picker shows it under.
    pub group: String,
    /// One line.
    pub description: String,
    /// |S|.
    pub states: usize,
    /// |A|.
    pub actions: usize,
    /// |Ω|.
    pub observations: usize,
    /// Example formulas.
    pub formulas: Vec<NamedFormula>,
}

/// An example formula.
#[derive(Clone, Debug, Serialize)]
pub struct NamedFormula {
    /// Its short name (`φ1`).
    pub name: String,
    /// Its text.
    pub text: String,
}

/// A loaded model, as the page shows it.
#[derive(Clone, Debug, Serialize)]
pub struct ModelInfo {
    /// A display name.
    pub name: String,
    /// The format it was read from: `builtin`, `pomdp`, `json`, `prism` or `drn`.
    pub format: String,
    /// Whether actions disabled in some state lead to the sink (PRISM/DRN models): every
    /// formula is then checked with `G !"__disabled"` conjoined.
    pub disabled_sink: bool,
    /// |S|.
    pub states: usize,
    /// |A|.
    pub actions: usize,
    /// |Ω|.
    pub observations: usize,
    /// The atomic propositions the model labels.
    pub aps: Vec<String>,
    /// Names of states, actions and observations.
    pub names: Names,
    /// The grid drawing of a grid domain.
    pub layout: Option<GridView>,
    /// Where the core's time went.
    pub timings: LoadTimings,
}

/// Where `load_model` spent its time in the core, in milliseconds. Serialising the answer is not
/// included (the worker measures the whole call).
#[derive(Clone, Debug, Default, Serialize)]
pub struct LoadTimings {
    /// Generating the built-in model or parsing the text.
    pub build_ms: f64,
    /// Validating it.
    pub validate_ms: f64,
    /// Whether the session already held this built-in model and kept it (no time spent).
    pub reused: bool,
}

/// Where `check` spent its time in the core before the first solver slice, in milliseconds.
#[derive(Clone, Debug, Default, Serialize)]
pub struct CheckTimings {
    /// Parsing the formula.
    pub parse_ms: f64,
    /// Translating it to a Rabin automaton.
    pub translate_ms: f64,
    /// The automaton's view and DOT text for the page.
    pub automaton_view_ms: f64,
    /// The product, its end components, success states and MDP bounds.
    pub product_ms: f64,
    /// The solver's initialisation (for SARSOP: FIB and blind-policy bounds, the guide).
    pub solver_init_ms: f64,
    /// Whether the automaton and product of the previous check of the same formula on the same
    /// model were reused (parse, translation, view and product then took no time).
    pub reused_product: bool,
}

/// Names of a model's states, actions and observations.
#[derive(Clone, Debug, Serialize)]
pub struct Names {
    /// State names.
    pub states: Vec<String>,
    /// Action names.
    pub actions: Vec<String>,
    /// Observation names.
    pub observations: Vec<String>,
}

/// What the rollout view needs to draw a grid domain. Coordinates are 1-based `(x, y)`, y up.
#[derive(Clone, Debug, Serialize)]
pub struct GridView {
    /// Columns.
    pub width: usize,
    /// Rows.
    pub height: usize,
    /// The agents drawn (`robot`; `drone`, `agent`).
    pub agents: Vec<String>,
    /// Per model state, each agent's cell; `None` for a state off the grid (the terminal state).
    pub positions: Vec<Option<Vec<(usize, usize)>>>,
    /// Labelled cells.
    pub cells: Vec<LabelledCell>,
    /// RockSample: the rocks' cells, in rock order; empty otherwise.
    pub rocks: Vec<(usize, usize)>,
    /// RockSample: per state, a bit mask of the good rocks (bit `k` for rock `k`), `None` off the
    /// grid; empty otherwise. (A mask, not a list of booleans: on `rocksample:7:8` the lists were
    /// two thirds of the `load_model` answer.)
    pub rock_bits: Vec<Option<u32>>,
}

/// A labelled cell of a grid.
#[derive(Clone, Debug, Serialize)]
pub struct LabelledCell {
    /// Column.
    pub x: usize,
    /// Row.
    pub y: usize,
    /// Its label.
    pub label: String,
}

/// The properties of a `.props` file, as formulas.
#[derive(Clone, Debug, Serialize)]
pub struct PropsReply {
    /// One entry per property checked, in file order.
    pub properties: Vec<PropertyReply>,
    /// The properties refused, in file order (the others still load).
    pub refused: Vec<RefusedReply>,
    /// The model's propositions after the properties' labels were added.
    pub aps: Vec<String>,
}

/// One property of a `.props` file.
#[derive(Clone, Debug, Serialize)]
pub struct PropertyReply {
    /// Its `"name"`, else its 1-based index.
    pub name: String,
    /// The formula to check (Spot syntax).
    pub ltl: String,
    /// Its line in the file.
    pub line: usize,
    /// `true` for `Pmin=? [ φ ]`: `ltl` is `¬φ`, and `Pmin(φ) = 1 − Pmax(¬φ)` over the same
    /// observation-based strategies, so the page reports `[1 − UB, 1 − LB]` of the check.
    pub negated: bool,
}

/// A property of a `.props` file that Pomcheck does not compute (a reward property, a bound).
#[derive(Clone, Debug, Serialize)]
pub struct RefusedReply {
    /// Its `"name"`, else its 1-based index.
    pub name: String,
    /// Why, with its line and column.
    pub message: String,
    /// Its line in the file.
    pub line: usize,
}

/// A parsed formula.
#[derive(Clone, Debug, Serialize)]
pub struct ParsedFormula {
    /// The formula as the core prints it.
    pub formula: String,
    /// Its atomic propositions.
    pub atoms: Vec<String>,
}

/// A check's progress after one slice.
#[derive(Clone, Debug, Serialize)]
pub struct StepReply {
    /// The certified lower bound.
    pub lower: f64,
    /// The certified upper bound.
    pub upper: f64,
    /// |Γ|.
    pub alpha_vectors: usize,
    /// Belief points in the search tree.
    pub belief_points: usize,
    /// Seconds since the check started (its solver's initialisation and certificate included).
    pub elapsed: f64,
    /// Backups so far.
    pub backups: u64,
    /// The check's stage after the step: `solving`, `certifying` or `done`.
    pub stage: String,
    /// Whether the check is over (its certificate included).
    pub done: bool,
    /// Why the solver stopped: `converged`, `timeout`, … (empty while it runs).
    pub reason: String,
}

/// A file for download.
#[derive(Clone, Debug, Serialize)]
pub struct ExportReply {
    /// Suggested file name.
    pub filename: String,
    /// MIME type.
    pub mime: String,
    /// The contents.
    pub text: String,
}

/// The drawing of a controller: Graphviz DOT of its reachable part and what was cut.
#[derive(Clone, Debug, Serialize)]
pub struct ControllerReply {
    /// DOT text ([`crate::controller::view::to_dot`]).
    pub dot: String,
    /// Nodes drawn.
    pub drawn_nodes: usize,
    /// Nodes reachable from the initial one along the moves that occur (all moves of played
    /// actions when no chain was built).
    pub reachable_nodes: usize,
    /// Reachable nodes not drawn (beyond the drawing's limit).
    pub hidden_nodes: usize,
    /// Nodes of the controller as a whole.
    pub total_nodes: usize,
    /// Whether the drawn edges are the moves the exact evaluation saw with positive probability
    /// (`false`: every move of a played action).
    pub exact_edges: bool,
    /// Reachable nodes of the controller as evaluated, before its equivalent nodes were merged
    /// (the drawing, the table and the `controller_fsc_merged` export are of the merged one; same
    /// value; `controller_fsc` exports the controller as evaluated, as `pomcheck check
    /// --controller-out` writes it).
    pub unmerged_nodes: usize,
    /// How the drawn nodes were chosen: `reach` (most visited first) or `breadth first` (the
    /// chain over model states and nodes was too large to compute the visits).
    pub order: String,
    /// The probability that a run ever visits a node that is not drawn (0 when all are drawn;
    /// `None` in breadth-first order).
    pub hidden_reach: Option<f64>,
    /// `hidden_reach` in words (`0.0012`, `1 − 3e-9`).
    pub hidden_reach_text: Option<String>,
    /// The drawing's budget, `(nodes, edges)`: the most visited nodes are drawn while both
    /// hold (Graphviz's time grows with the edges; a denser picture is not read either).
    pub budget: (usize, usize),
}

/// One controller the certification evaluated.
#[derive(Clone, Debug, Serialize)]
pub struct CandidateReply {
    /// Its name (`plan`, `plan+supports`, `uniform`, `always a`, `support plan`).
    pub name: String,
    /// Its certified probability interval, when evaluated.
    pub value: Option<(f64, f64)>,
    /// States of its Markov chain.
    pub chain_states: usize,
    /// Its nodes.
    pub nodes: usize,
    /// Why it was not evaluated.
    pub error: Option<String>,
}

/// A certified lower bound on `Pr^max(b0 ⊨ φ)` and where it comes from.
#[derive(Clone, Debug, Serialize)]
pub struct CertifyReply {
    /// The certified lower bound on φ.
    pub lower: f64,
    /// The check's certified upper bound.
    pub upper: f64,
    /// The controller that achieved `lower` (`proxy plan` when the proxy is exact, `none`).
    pub source: String,
    /// The reachability proxy's own lower bound.
    pub proxy_lower: f64,
    /// Whether the proxy's lower bound is a lower bound on φ.
    pub proxy_exact: bool,
    /// Whether the proxy overstates φ: its lower bound is above the certified one.
    pub overstated: bool,
    /// States of the winning controller's chain (0 when none was built).
    pub chain_states: usize,
    /// Seconds spent certifying.
    pub seconds: f64,
    /// Every controller evaluated.
    pub candidates: Vec<CandidateReply>,
    /// The supports explored when the belief-support analysis stopped at its cap (beyond it
    /// no support counts as winning, so the bound may be weaker than the model allows); `None`
    /// when it did not run or saw every support.
    pub supports_capped: Option<usize>,
    /// The controller behind `lower`, drawn; `None` when nothing was certified.
    pub controller: Option<ControllerReply>,
}

/// An evaluated policy file.
#[derive(Clone, Debug, Serialize)]
pub struct EvaluateReply {
    /// A certified lower bound on the policy's probability of satisfying φ.
    pub lower: f64,
    /// A certified upper bound on it.
    pub upper: f64,
    /// The file's kind: `fsc`, `plan` or `greedy`.
    pub kind: String,
    /// Reachable controller nodes.
    pub nodes: usize,
    /// States of the induced Markov chain.
    pub chain_states: usize,
    /// Its transitions.
    pub chain_transitions: usize,
    /// Automaton states.
    pub automaton_states: usize,
    /// Whether the interval iteration reached its precision.
    pub converged: bool,
    /// Seconds, reading and translating included.
    pub seconds: f64,
    /// The controller, drawn.
    pub controller: ControllerReply,
}

/// Product sizes and timings, as the page shows them.
#[derive(Clone, Debug, Serialize)]
pub struct ProductReply {
    /// Automaton states (of the automaton drawn, also when the product did not need it).
    pub automaton_states: usize,
    /// Whether the pure reachability shortcut built the problem (no product with the
    /// automaton: `stay U goal`, `F goal`).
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

/// The automaton as the page draws it.
#[derive(Clone, Debug, Serialize)]
pub struct AutomatonReply {
    /// Its states and edges as plain data.
    pub view: AutomatonView,
    /// Graphviz DOT.
    pub dot: String,
}

/// What `check` answers before the solver runs.
#[derive(Clone, Debug, Serialize)]
pub struct Started {
    /// The formula checked: the one asked for, with `G !"__disabled"` conjoined when the model
    /// has the sink for disabled actions (as `pomcheck check` does).
    pub formula: String,
    /// The formula's automaton.
    pub automaton: AutomatonReply,
    /// The product's sizes.
    pub product: ProductReply,
    /// Where the core's time went.
    pub timings: CheckTimings,
}

/// What `grade_start` answers.
#[derive(Clone, Debug, Serialize)]
pub struct GradeStarted {
    /// The formula graded (with `G !"__disabled"` conjoined where the model has the sink).
    pub formula: String,
    /// The threshold.
    pub threshold: Option<f64>,
}

/// One graded submission.
#[derive(Clone, Debug, Serialize)]
pub struct GradeReply {
    /// Its row, in the command line's schema (`docs/controller-format.md`, "Grading").
    pub row: GradeRow,
    /// The row's index since `grade_start`.
    pub index: usize,
    /// The certified lower bound rounded down (six decimals), when evaluated.
    pub lower_text: Option<String>,
    /// The certified upper bound rounded up, when evaluated.
    pub upper_text: Option<String>,
    /// The verdicts so far.
    pub summary: GradeSummary,
}

/// Any answer (serialised as the value inside: the page knows what it asked for).
#[derive(Clone, Debug, Serialize)]
#[serde(untagged)]
pub enum Reply {
    /// No value (`null`).
    Null,
    /// A string (`version`).
    Text(String),
    /// `catalog`.
    Catalog(Vec<CatalogEntry>),
    /// `load_model`.
    Model(Box<ModelInfo>),
    /// `load_props`.
    Props(PropsReply),
    /// `model_constants`.
    Constants(Vec<crate::model::prism::UndefinedConstant>),
    /// `parse_formula`.
    Formula(ParsedFormula),
    /// `automaton`.
    Automaton(AutomatonReply),
    /// `check`.
    Started(Box<Started>),
    /// `step`.
    Step(StepReply),
    /// `policy_action`: the action's index and name.
    Action((u32, Option<String>)),
    /// `simulate`.
    Episode(Episode),
    /// `monte_carlo`.
    MonteCarlo(MonteCarlo),
    /// `certify`.
    Certify(Box<CertifyReply>),
    /// `evaluate`.
    Evaluate(Box<EvaluateReply>),
    /// `export`.
    Export(ExportReply),
    /// `play`.
    Play(Box<PlayReply>),
    /// `grade_start`.
    GradeStarted(GradeStarted),
    /// `grade`.
    Grade(Box<GradeReply>),
    /// `controller_table`.
    Table(TablePage),
}
