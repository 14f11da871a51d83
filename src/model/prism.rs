//! Explicit PRISM POMDPs (`.prism`, `.pm`): the flattened one-module subset
//! that benchmark sets and model exporters use, read into a [`Pomdp`].
//!
//! **Where it fits.** A front end of the `model` layer: `model::load` calls
//! [`parse`] for `.prism`/`.pm` files; the result is an ordinary [`Pomdp`]
//! (discount 1, zero rewards, PRISM labels as state labels) plus the state
//! valuations, which `props` reads to turn comparisons such as `s=3` into
//! labels.
//!
//! **The subset.** The `pomdp` keyword; `observables x, y endobservables`;
//! `const int|double|bool N = …;`; exactly one `module` of bounded integer
//! variables `x : [lo..hi] init v;` and guarded commands
//! `[act] guard -> p1 : (x'=e1) & (y'=e2) + p2 : … ;` (a single branch may
//! omit its probability; probabilities are decimals, fractions such as `1/3`,
//! or any numeric expression); `label "name" = expr;`. Expressions have
//! `=`, `!=`, `<`, `<=`, `>`, `>=`, `+`, `-`, `*`, `/`, `!`, `&`, `|`, `=>`,
//! `<=>`, parentheses, `true` and `false`. Everything else (several modules,
//! `formula`, `rewards`, `global`, `init…endinit`, functions, `?:`, bool
//! variables, other model types) is [`PrismErrorKind::NotSupported`] with its
//! line and column, never a silently different model.
//!
//! **Semantics** (as PRISM and Storm define them): a state is a valuation of
//! all variables; only states reachable from the `init` valuation are kept
//! (breadth-first order, the initial state first); the observation is the
//! valuation of the observables; an action is enabled where a command for it
//! has a true guard. Two commands of one action enabled in one state is an
//! error (Storm and PRISM would build a nondeterministic choice that a POMDP
//! with named actions cannot express). Actions disabled in a state lead to
//! a rejecting sink; states with one observation must enable the same actions
//! (see [`explicit`] for both choices and why). Names: states `s=3,o=1` (every
//! variable), observations `o=1` (the observables; `none` when there are
//! none), the sink `sink`; unlabelled commands `[]` form the action `_tau`.
//!
//! **Cost.** Linear in the file size to parse; exploration evaluates, per
//! reachable state, only the commands indexed under its value of the main
//! state variable (see `explore`). A 2 MB flattened file with about 7,000
//! states is read in well under a second in release builds.
//! Rejected alternative: building the full product of variable ranges and
//! pruning afterwards, which allocates for unreachable valuations.
//!
//! References: the PRISM manual (language reference, "Partially observable
//! models"); Storm's PRISM and DRN front ends (Hensel et al., *The
//! probabilistic model checker Storm*, STTT 2022).

pub mod explicit;
mod explore;
mod expr;
pub(crate) mod lexer;
mod syntax;

use thiserror::Error;

use super::Pomdp;

pub use explicit::{ActionConflict, DISABLED_LABEL};

/// A PRISM or DRN model read into a [`Pomdp`], with what `props` needs.
#[derive(Clone, Debug, PartialEq)]
pub struct PrismModel {
    /// The POMDP: discount 1, zero rewards, deterministic observations, the
    /// file's labels as state labels.
    pub pomdp: Pomdp,
    /// Variable names, in declaration order (empty for DRN files).
    pub variables: Vec<String>,
    /// Per state, the value of each variable (empty for the sink and for
    /// DRN files).
    pub valuations: Vec<Vec<i64>>,
    /// The sink that disabled actions lead to, if any state disables one.
    pub sink: Option<u32>,
    /// States that enable no action (self-loops on every action added).
    pub deadlocks: Vec<u32>,
}

/// Limits and tolerances of [`parse_with`].
#[derive(Clone, Debug, PartialEq)]
pub struct PrismConfig {
    /// The most reachable states to store before giving up. Default
    /// 1,000,000: at roughly 1 KiB per state (valuation, name, hash entry,
    /// transitions, observation rows) this stays within half of a 2 GiB
    /// browser budget.
    pub max_states: usize,
    /// The most stored transition probabilities (over all states and
    /// actions). Default 20,000,000 (about 0.5 GiB).
    pub max_transitions: usize,
    /// How far a command's probabilities may sum from 1 (they are then
    /// rescaled to sum to 1). Default `1e-6`.
    pub probability_tolerance: f64,
}

impl Default for PrismConfig {
    fn default() -> Self {
        PrismConfig {
            max_states: 1_000_000,
            max_transitions: 20_000_000,
            probability_tolerance: 1e-6,
        }
    }
}

/// An error reading a PRISM file, at a 1-based line and column.
#[derive(Clone, Debug, Error, PartialEq)]
#[error("line {line}, column {column}: {kind}")]
pub struct PrismError {
    /// The line, from 1.
    pub line: usize,
    /// The column, from 1.
    pub column: usize,
    /// What went wrong.
    pub kind: PrismErrorKind,
}

impl PrismError {
    pub(crate) fn at(line: usize, column: usize, kind: PrismErrorKind) -> PrismError {
        PrismError { line, column, kind }
    }
}

/// What went wrong reading a PRISM file.
#[derive(Clone, Debug, Error, PartialEq)]
pub enum PrismErrorKind {
    /// A construct outside the supported subset.
    #[error("not supported yet: {0}")]
    NotSupported(String),
    /// A character that starts no token.
    #[error("unexpected character `{0}`")]
    UnexpectedChar(char),
    /// A string literal without its closing quote.
    #[error("unterminated string")]
    UnterminatedString,
    /// A number that does not fit.
    #[error("bad number `{0}`")]
    BadNumber(String),
    /// A syntax error.
    #[error("expected {expected}, found {found}")]
    Expected {
        /// What the grammar allows here.
        expected: String,
        /// What the input has.
        found: String,
    },
    /// A name that is neither a variable nor a constant declared before.
    #[error("unknown variable or constant `{0}`")]
    UnknownIdentifier(String),
    /// An `observables` entry that is not a variable of the module.
    #[error("undeclared observable `{0}`")]
    UndeclaredObservable(String),
    /// A name declared twice.
    #[error("`{0}` is declared twice")]
    DuplicateName(String),
    /// One update assigns the same variable twice.
    #[error("variable `{0}` is assigned twice in one update")]
    DuplicateAssignment(String),
    /// A command with several branches where one has no probability.
    #[error("each branch of a command with several branches needs a probability")]
    MissingProbability,
    /// A type error.
    #[error("type error: {0}")]
    Type(String),
    /// A variable range `[lo..hi]` with `lo > hi`.
    #[error("variable `{var}` has an empty range [{lo}..{hi}]")]
    EmptyRange {
        /// The variable.
        var: String,
        /// The lower bound.
        lo: i64,
        /// The upper bound.
        hi: i64,
    },
    /// An initial value outside the variable's range.
    #[error("initial value {value} of `{var}` is outside its range [{lo}..{hi}]")]
    InitOutOfRange {
        /// The variable.
        var: String,
        /// The initial value.
        value: i64,
        /// The lower bound.
        lo: i64,
        /// The upper bound.
        hi: i64,
    },
    /// An update leaves a variable's range.
    #[error("command sets `{var}` to {value}, outside its range [{lo}..{hi}], in state {state}")]
    UpdateOutOfRange {
        /// The variable.
        var: String,
        /// The value it would get.
        value: i64,
        /// The lower bound.
        lo: i64,
        /// The upper bound.
        hi: i64,
        /// The state the command was taken in.
        state: String,
    },
    /// A command's probabilities do not sum to one.
    #[error(
        "probabilities of the command for action `{action}` sum to {sum}, not 1, in state {state}"
    )]
    ProbabilitySum {
        /// The command's action.
        action: String,
        /// The sum.
        sum: f64,
        /// The state.
        state: String,
    },
    /// A probability outside `[0, 1]` or not finite.
    #[error("probability {value} of the command for action `{action}` is not in [0, 1], in state {state}")]
    BadProbability {
        /// The command's action.
        action: String,
        /// The value.
        value: f64,
        /// The state.
        state: String,
    },
    /// Two commands of one action are enabled in one state.
    #[error("guards overlap: this command and the one at line {other_line} for action `{action}` are both enabled in state {state}")]
    OverlappingGuards {
        /// The action.
        action: String,
        /// The line of the other command.
        other_line: usize,
        /// A state enabling both.
        state: String,
    },
    /// Two states with one observation enable different action sets.
    #[error("{0}")]
    InconsistentActions(Box<ActionConflict>),
    /// More reachable states than [`PrismConfig::max_states`].
    #[error("more than {limit} reachable states (the configured limit)")]
    TooManyStates {
        /// The limit.
        limit: usize,
    },
    /// More transitions than [`PrismConfig::max_transitions`].
    #[error("more than {limit} transitions (the configured limit)")]
    TooManyTransitions {
        /// The limit.
        limit: usize,
    },
    /// An evaluation failed in a state.
    #[error("{what} in state {state}")]
    Evaluation {
        /// What failed.
        what: String,
        /// The state.
        state: String,
    },
    /// No `module`.
    #[error("the model has no module")]
    NoModule,
    /// No `observables` block.
    #[error("a pomdp needs an observables…endobservables block")]
    NoObservables,
    /// A label named like the sink's reserved label.
    #[error("the label name `{DISABLED_LABEL}` is reserved")]
    ReservedLabel,
}

/// Reads an explicit PRISM POMDP with the default [`PrismConfig`].
pub fn parse(text: &str) -> Result<PrismModel, PrismError> {
    parse_with(text, &PrismConfig::default())
}

/// Reads an explicit PRISM POMDP.
pub fn parse_with(text: &str, config: &PrismConfig) -> Result<PrismModel, PrismError> {
    let toks = lexer::tokenize(text)?;
    let syn = syntax::parse(toks)?;
    let explored = explore::explore(&syn, config)?;
    let (ol, oc) = syn.observables_pos;
    let built = explicit::build(explored.explicit).map_err(|e| match e {
        explicit::ExplicitError::InconsistentActions(c) => {
            PrismError::at(ol, oc, PrismErrorKind::InconsistentActions(c))
        }
        explicit::ExplicitError::ReservedLabel => {
            PrismError::at(1, 1, PrismErrorKind::ReservedLabel)
        }
    })?;
    let mut valuations = explored.valuations;
    if built.sink.is_some() {
        valuations.push(Vec::new());
    }
    Ok(PrismModel {
        pomdp: built.pomdp,
        variables: syn.variables.iter().map(|v| v.name.clone()).collect(),
        valuations,
        sink: built.sink,
        deadlocks: built.deadlocks,
    })
}

/// The JSON label sidecar (the format of [`crate::model::labels`], states
/// and actions by index) holding a model's labels, to write beside a
/// `.pomdp` file, which has no labels: `pomcheck convert model.prism -o
/// model.pomdp` writes it as `model.labels.json`.
pub fn labels_sidecar(m: &Pomdp) -> String {
    let state: serde_json::Map<String, serde_json::Value> = m
        .labels
        .state
        .iter()
        .map(|(k, v)| (k.clone(), serde_json::json!(v)))
        .collect();
    let state_action: serde_json::Map<String, serde_json::Value> = m
        .labels
        .state_action
        .iter()
        .map(|(k, v)| (k.clone(), serde_json::json!(v)))
        .collect();
    let mut out = serde_json::json!({ "state": state });
    if !state_action.is_empty() {
        out["state_action"] = serde_json::Value::Object(state_action);
    }
    let mut text = serde_json::to_string_pretty(&out).unwrap_or_default();
    text.push('\n');
    text
}
