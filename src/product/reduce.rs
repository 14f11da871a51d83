//! From a formula to the reachability problem, in one call: the pure
//! reachability shortcut when it applies, the automaton product otherwise.
//!
//! `check`, the web worker and the benchmark runner call [`reduce`], so they
//! cannot disagree on when the shortcut applies. The shortcut is tried for
//! `F goal` and `stay U goal` with propositional `stay` and `goal`
//! ([`crate::ltl::Formula::as_reachability`]); when one of the formula's
//! atoms is a state–action label of the model, it does not apply
//! ([`crate::letters::LettersError::StateActionProposition`]) and the formula goes
//! through the translator ([`crate::automaton::translate()`]) and
//! [`super::build()`]. Cost: that of the stage that runs.

use web_time::Instant;

use super::{build, build_reachability, ProductConfig, ProductError, ReachabilityProblem};
use crate::automaton::translate::{translate, TranslateError};
use crate::automaton::{Dra, Letter};
use crate::letters::LettersError;
use crate::ltl::Formula;
use crate::model::Pomdp;

/// Why a formula could not be reduced to a reachability problem.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum ReduceError {
    /// The translation to a Rabin automaton failed.
    #[error("translation failed: {0}")]
    Translate(#[from] TranslateError),
    /// The product could not be built.
    #[error(transparent)]
    Product(#[from] ProductError),
}

/// The reachability problem of `Pr^max(b0 ⊨ formula)` on `pomdp`.
///
/// `stats.shortcut` says whether the automaton was skipped;
/// `stats.automaton_seconds` is the translation time.
pub fn reduce(
    pomdp: &Pomdp,
    formula: &Formula,
    config: &ProductConfig,
) -> Result<ReachabilityProblem, ReduceError> {
    reduce_with_automaton(pomdp, formula, config).map(|(p, _)| p)
}

/// [`reduce`], also returning the automaton when one was built (`None` when
/// the pure reachability shortcut applied).
pub fn reduce_with_automaton(
    pomdp: &Pomdp,
    formula: &Formula,
    config: &ProductConfig,
) -> Result<(ReachabilityProblem, Option<Dra>), ReduceError> {
    if let Some(objective) = formula.as_reachability() {
        let aps = formula.atoms();
        let holds = |l: Letter, f: &Formula| {
            f.eval_propositional(&|a: &str| {
                aps.iter()
                    .position(|x| x == a)
                    .is_some_and(|i| l & (1 << i) != 0)
            })
        };
        let stay = |l: Letter| objective.stay.as_ref().is_none_or(|s| holds(l, s));
        let goal = |l: Letter| holds(l, &objective.goal);
        match build_reachability(pomdp, &aps, &stay, &goal, config) {
            Err(ProductError::Letters(LettersError::StateActionProposition { .. })) => {}
            other => return Ok((other?, None)),
        }
    }
    let start = Instant::now();
    let dra = translate(formula)?;
    let automaton_seconds = start.elapsed().as_secs_f64();
    let mut problem = build(pomdp, &dra, config)?;
    problem.stats.automaton_seconds = automaton_seconds;
    Ok((problem, Some(dra)))
}
