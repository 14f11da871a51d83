//! PRISM POMDPs (`.prism`, `.pm`): the PRISM language as PRISM and Storm
//! define it, read into a [`Pomdp`].
//!
//! **Where it fits.** A front end of the `model` layer: `model::load` calls
//! [`parse_with`] for `.prism`/`.pm` files (with the constants of
//! [`PrismConfig::constants`], which the CLI's `--const` and the page fill);
//! the result is an ordinary [`Pomdp`] (discount 1, zero rewards, PRISM
//! labels as state labels) plus the state valuations and the program's
//! [`Scope`], which `props` reads to turn expressions such as `correct=1` or
//! `sched=0 & t=T-1` into labels.
//!
//! **The language** (`docs/model-format.md` lists it): the `pomdp` model
//! type; constants of every type, defined in the file or given
//! ([`undefined_constants`] lists those without a value, without exploring);
//! `formula` definitions; global variables; any number of modules with
//! bounded integer, Boolean and unbounded (32-bit, as Storm) variables,
//! `[]` and labelled commands, and module renaming; `init … endinit`;
//! `observables … endobservables` and `observable "name" = expr;`; labels;
//! `rewards … endrewards` (read, evaluated and kept in [`PrismModel::rewards`]);
//! expressions with `? :`, `min max floor ceil round pow mod log`, `^`, `%`.
//! Not read (each an error at its position): other model types,
//! `system … endsystem`, clocks, transition rewards.
//!
//! **Semantics** (PRISM's and Storm's): a state is a valuation of all
//! variables; only states reachable from the initial states are kept (breadth
//! first, the initial states first); modules are composed in parallel,
//! synchronising on shared action labels (see `prism/explore.rs`); the observation is
//! the valuation of the observables together with the values of the
//! observable expressions (Storm's count). Several initial states (from
//! `init … endinit`) give a uniform initial belief over them; the agent
//! observes nothing before its first action, as everywhere in Pomcheck (a
//! warning says so when the initial states differ in their observation:
//! Storm's belief exploration needs a single initial state). Actions
//! disabled in a state lead to a rejecting sink; states with one observation
//! must enable the same actions unless each enables only one (see
//! [`explicit`] for both rules and why). A reachable state without enabled
//! command gets a self-loop (and the label `deadlock` in properties). Names:
//! states `s=3,b=true` (every variable), observations `o=1,seen=false`
//! (observables then observable expressions; `none` when there are none),
//! the sink `sink`; `[]` commands form the action `_tau`.
//!
//! **Errors** carry a 1-based line and column: a name never defined, a
//! constant without a value (naming `--const NAME=…`), a cycle among
//! constants or formulas, a type error, an update out of its variable's range
//! or two synchronised modules assigning one variable (with the state),
//! probabilities of a command that do not sum to one (with the state and the
//! action), two enabled commands for one action, observations whose states
//! enable different actions, and the state, transition and memory limits.
//!
//! **Cost.** Linear in the file size to parse and elaborate; exploration
//! evaluates, per reachable state and module, only the commands indexed under
//! its value of the module's main state variable (see `prism/explore.rs`). Drone
//! with `N=8,R=2` (about 13,000 states) parses and explores in under 0.1 s (see
//! `benches/model.rs`). Rejected alternative: building the full product of
//! variable ranges and pruning afterwards, which allocates for unreachable
//! valuations.
//!
//! References: the PRISM manual (language reference, "Partially observable
//! models"); Storm's PRISM front end (`PrismNextStateGenerator`,
//! `MakePOMDPCanonic`; Hensel et al., *The probabilistic model checker
//! Storm*, STTT 2022).

pub(crate) mod elaborate;
pub mod explicit;
mod explore;
pub(crate) mod expr;
pub(crate) mod lexer;
pub(crate) mod syntax;
mod write;

use thiserror::Error;

use super::memory::{MemoryError, MemoryLimit};
use super::Pomdp;

pub use explicit::{ActionConflict, ChoiceCounts, DISABLED_LABEL};
pub use write::explicit_program;

/// A PRISM or DRN model read into a [`Pomdp`], with what `props` needs.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct PrismModel {
    /// The POMDP: discount 1, zero rewards, deterministic observations, the
    /// file's labels as state labels.
    pub pomdp: Pomdp,
    /// Variable names, in declaration order (globals first; empty for DRN
    /// files).
    pub variables: Vec<String>,
    /// Per state, the value of each variable, Booleans as 0 and 1 (empty for
    /// the sink and for DRN files).
    pub valuations: Vec<Vec<i64>>,
    /// The sink that disabled actions lead to, if any state disables one.
    pub sink: Option<u32>,
    /// States that enable no action (self-loops on every action added).
    pub deadlocks: Vec<u32>,
    /// Per state, the POMDP actions its enabled choices are (empty for
    /// deadlocks and the sink; for PRISM and DRN models): what
    /// [`explicit_program`] writes.
    pub enabled: Vec<Vec<u32>>,
    /// The sizes as Storm counts them (choices, transitions), for PRISM and
    /// DRN models.
    pub counts: Option<ChoiceCounts>,
    /// The `rewards … endrewards` structures, evaluated.
    pub rewards: Vec<RewardStructure>,
    /// What properties may refer to: variables, constants, formulas.
    pub scope: Scope,
    /// Things the reader noticed that are not errors (deadlocks, actions
    /// that never fire, given constants the model does not declare, initial
    /// states that differ in their observation).
    pub warnings: Vec<String>,
    /// Names of [`PrismConfig::constants`] the program does not declare (a
    /// property file may).
    pub unused_constants: Vec<String>,
}

/// A reward structure of the program, evaluated on the POMDP's states.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct RewardStructure {
    /// Its name (`rewards "steps"`), if any.
    pub name: Option<String>,
    /// Per state, the sum of its state rewards (0 on the sink).
    pub state: Vec<f64>,
    /// `action[a][s]`: the action reward of taking the POMDP's action `a`
    /// in state `s` (0 where `a` is disabled).
    pub action: Vec<Vec<f64>>,
}

/// The names a property may use beyond labels: the program's variables (with
/// their types), constants (with their values) and formulas.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Scope {
    /// `(name, is_bool)`, in the order of [`PrismModel::variables`].
    pub(crate) variables: Vec<(String, bool)>,
    pub(crate) constants: Vec<(String, expr::Value)>,
    pub(crate) formulas: Vec<(String, syntax::Node)>,
}

impl Scope {
    /// The constants and their values (printed), in declaration order.
    pub fn constants(&self) -> Vec<(String, String)> {
        self.constants
            .iter()
            .map(|(n, v)| (n.clone(), v.to_string()))
            .collect()
    }
}

/// The declared type of a constant.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum ConstType {
    /// `const int` (and untyped `const`).
    Int,
    /// `const double`.
    Double,
    /// `const bool`.
    Bool,
}

/// A constant the program declares without a value (`const int N;`).
#[derive(Clone, Debug, PartialEq, Eq, serde::Serialize)]
pub struct UndefinedConstant {
    /// Its name.
    pub name: String,
    /// Its declared type.
    #[serde(rename = "type")]
    pub ty: ConstType,
    /// Where it is declared (1-based).
    pub line: usize,
    /// The column of its name (1-based).
    pub column: usize,
}

/// The constants of a PRISM program (or property file, with `props` set)
/// that have no value, in declaration order, without evaluating or exploring
/// anything: what a front end asks the user for.
pub fn undefined_constants(text: &str) -> Result<Vec<UndefinedConstant>, PrismError> {
    let program = syntax::parse(lexer::tokenize(text)?)?;
    Ok(undefined_of(&program.constants))
}

pub(crate) fn undefined_of(constants: &[syntax::ConstDecl]) -> Vec<UndefinedConstant> {
    constants
        .iter()
        .filter(|c| c.value.is_none())
        .map(|c| UndefinedConstant {
            name: c.name.clone(),
            ty: match c.ty {
                syntax::DeclType::Int => ConstType::Int,
                syntax::DeclType::Double => ConstType::Double,
                syntax::DeclType::Bool => ConstType::Bool,
            },
            line: c.line,
            column: c.col,
        })
        .collect()
}

/// Splits `N=5,R=3` (PRISM's `-const`, Storm's `--constants`) into
/// `(name, value)` pairs; a value may be any constant expression (commas
/// inside parentheses are kept).
pub fn parse_constants(spec: &str) -> Result<Vec<(String, String)>, String> {
    let mut out: Vec<(String, String)> = Vec::new();
    let mut depth = 0i32;
    let mut start = 0;
    let mut parts = Vec::new();
    for (i, c) in spec.char_indices() {
        match c {
            '(' => depth += 1,
            ')' => depth -= 1,
            ',' if depth == 0 => {
                parts.push(&spec[start..i]);
                start = i + 1;
            }
            _ => {}
        }
    }
    parts.push(&spec[start..]);
    for part in parts {
        let part = part.trim();
        if part.is_empty() {
            continue;
        }
        let Some((name, value)) = part.split_once('=') else {
            return Err(format!("`{part}` is not NAME=VALUE"));
        };
        let (name, value) = (name.trim(), value.trim());
        let ident = name
            .chars()
            .next()
            .is_some_and(|c| c.is_ascii_alphabetic() || c == '_')
            && name.chars().all(|c| c.is_ascii_alphanumeric() || c == '_');
        if !ident {
            return Err(format!("`{name}` is not a constant name"));
        }
        if value.is_empty() {
            return Err(format!("`{name}=` has no value"));
        }
        if value.contains(':') {
            return Err(format!(
                "`{name}={value}`: ranges of values are not supported (give one value)"
            ));
        }
        if out.iter().any(|(n, _)| n == name) {
            return Err(format!("`{name}` is given twice"));
        }
        out.push((name.to_string(), value.to_string()));
    }
    Ok(out)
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
    /// The memory the model may take, checked as states are added (an
    /// estimate of the final [`Pomdp`] and the explorer's tables). Default
    /// 2 GiB, what a browser tab holds.
    pub memory: MemoryLimit,
    /// Values for the program's undefined constants: `(name, value)` with
    /// the value as PRISM text (`5`, `0.1`, `true`, `N+1`). Names the program
    /// does not declare are reported in [`PrismModel::unused_constants`].
    pub constants: Vec<(String, String)>,
}

impl Default for PrismConfig {
    fn default() -> Self {
        PrismConfig {
            max_states: 1_000_000,
            max_transitions: 20_000_000,
            probability_tolerance: 1e-6,
            memory: MemoryLimit::default(),
            constants: Vec::new(),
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
    /// A `/*` comment without its `*/`.
    #[error("unterminated comment")]
    UnterminatedComment,
    /// A call of a function PRISM does not have.
    #[error("unknown function `{0}` (PRISM has min, max, floor, ceil, round, pow, mod, log)")]
    UnknownFunction(String),
    /// A constant declared without a value and not given one.
    #[error("constant `{0}` has no value: give it with --const {0}=…")]
    UndefinedConstant(String),
    /// A given constant value that does not fit its declaration.
    #[error("--const {name}={value}: {reason}")]
    BadConstantValue {
        /// The constant.
        name: String,
        /// The value given.
        value: String,
        /// Why it does not fit.
        reason: String,
    },
    /// A constant or formula defined in terms of itself.
    #[error("`{0}` is defined in terms of itself")]
    Cycle(String),
    /// A module assigning another module's variable.
    #[error("module `{module}` assigns `{var}`, a variable of module `{owner}`")]
    NotWritable {
        /// The variable.
        var: String,
        /// The module with the assignment.
        module: String,
        /// The module that owns the variable.
        owner: String,
    },
    /// Two synchronised commands assigning one variable.
    #[error("this command (module `{module}`) and the one at line {other_line} (module `{other_module}`), synchronised, both assign `{var}` in state {state}")]
    SyncConflict {
        /// The variable.
        var: String,
        /// The module of this command.
        module: String,
        /// The module of the other command.
        other_module: String,
        /// The line of the other command.
        other_line: usize,
        /// The state.
        state: String,
    },
    /// A renamed module whose source does not exist.
    #[error("no module named `{0}` to copy")]
    UnknownModule(String),
    /// A reward item for an action no command has.
    #[error("no command has the action `{0}`")]
    UnknownAction(String),
    /// `init … endinit` over too many valuations to enumerate.
    #[error("init…endinit: {count} valuations of the variables to enumerate, more than {limit}")]
    TooManyInitialValuations {
        /// The product of the variables' range sizes.
        count: u64,
        /// The limit.
        limit: u64,
    },
    /// `init … endinit` that no valuation satisfies.
    #[error("no valuation satisfies init…endinit")]
    NoInitialState,
    /// The model's estimated memory exceeds [`PrismConfig::memory`].
    #[error("{0}")]
    TooLarge(MemoryError),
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
    /// A name that is neither a variable, a constant nor a formula.
    #[error("unknown variable, constant or formula `{0}`")]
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
    /// Two commands of one action (of one module) are enabled in one state.
    #[error("guards overlap: this command and the one at line {other_line} for action `{action}` are both enabled in state {state} (a POMDP action must be one choice)")]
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

/// Reads a PRISM POMDP with the default [`PrismConfig`] (no constants).
pub fn parse(text: &str) -> Result<PrismModel, PrismError> {
    parse_with(text, &PrismConfig::default())
}

/// Reads a PRISM POMDP.
pub fn parse_with(text: &str, config: &PrismConfig) -> Result<PrismModel, PrismError> {
    let toks = lexer::tokenize(text)?;
    let mut program = syntax::parse(toks)?;
    let mut model = elaborate::elaborate(&program, &config.constants)?;
    // Only the formulas are needed later (for properties): free the rest of
    // the tree before the state space grows.
    let formulas: Vec<(String, syntax::Node)> = std::mem::take(&mut program.formulas)
        .into_iter()
        .map(|f| (f.name, f.body))
        .collect();
    drop(program);
    let explored = explore::explore(&model, config)?;
    // The commands are explored: free them before the POMDP is assembled.
    model.modules = Vec::new();
    let (ol, oc) = model.observables_pos;
    let mut warnings = explored.warnings;
    let initial = &explored.explicit.initial;
    if initial.len() > 1 {
        let mut obs: Vec<u32> = initial
            .iter()
            .map(|&s| explored.explicit.observation_of[s as usize])
            .collect();
        obs.sort_unstable();
        obs.dedup();
        if obs.len() > 1 {
            warnings.push(format!(
                "the initial belief is uniform over the {} initial states of init…endinit, which show {} different observations: the agent does not see which before its first action (Storm's belief exploration needs a single initial state)",
                initial.len(),
                obs.len()
            ));
        }
    }
    for name in &model.unused_given {
        warnings.push(format!(
            "--const {name}: the model declares no constant `{name}`"
        ));
    }
    let built = explicit::build(explored.explicit).map_err(|e| match e {
        explicit::ExplicitError::InconsistentActions(c) => {
            PrismError::at(ol, oc, PrismErrorKind::InconsistentActions(c))
        }
        explicit::ExplicitError::ReservedLabel => {
            PrismError::at(1, 1, PrismErrorKind::ReservedLabel)
        }
    })?;
    let n = built.pomdp.n_states();
    let rewards = explored
        .rewards
        .into_iter()
        .zip(&model.rewards)
        .map(|((state, per_choice), r)| {
            let mut st = state;
            st.resize(n, 0.0);
            let mut action = vec![vec![0.0; n]; built.kept_actions.len()];
            for (s, rs) in per_choice.iter().enumerate() {
                for (c, &x) in rs.iter().enumerate() {
                    if built.forced[s] {
                        for row in action.iter_mut() {
                            row[s] += x;
                        }
                    } else if let Some(a) = built.choice_actions[s].get(c) {
                        action[*a as usize][s] += x;
                    }
                }
            }
            RewardStructure {
                name: r.name.clone(),
                state: st,
                action,
            }
        })
        .collect();
    let mut valuations = explored.valuations;
    if built.sink.is_some() {
        valuations.push(Vec::new());
    }
    let enabled = built.choice_actions.clone();
    let scope = Scope {
        variables: model
            .vars
            .iter()
            .map(|v| (v.name.clone(), v.is_bool))
            .collect(),
        constants: model.constants.clone(),
        formulas,
    };
    Ok(PrismModel {
        pomdp: built.pomdp,
        variables: model.vars.iter().map(|v| v.name.clone()).collect(),
        valuations,
        sink: built.sink,
        deadlocks: built.deadlocks,
        enabled,
        counts: Some(built.counts),
        rewards,
        scope,
        warnings,
        unused_constants: model.unused_given.clone(),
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
