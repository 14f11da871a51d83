//! LTL to a complete deterministic Rabin automaton with state-based
//! acceptance: the entry point of the automaton stage.
//!
//! Route (Spot's `ltl2tgba -D` follows the same overall plan):
//! 1. negation normal form and rewrite simplifications
//!    ([`crate::ltl::nnf`]);
//! 2. obligation formulas (positive Boolean combinations of safety and
//!    co-safety formulas: `G !C`, `!C U A & !C U B`,
//!    `F good & F exit & G !bad`, most specification patterns) go through
//!    formula progression to a weak automaton ([`super::progress`]);
//! 3. every other formula goes through the Couvreur tableau to a Büchi
//!    automaton ([`super::tableau`]), which is used as it is when it
//!    happens to be deterministic and otherwise determinised by
//!    Safra–Piterman ([`super::safra`]) into a parity automaton, simplified
//!    and made state-based ([`super::parity`]);
//! 4. the state-based automaton is minimised by partition refinement with
//!    the acceptance signature of the states as initial partition, and its
//!    Rabin pairs are cleaned (a state of `Inf` that is also in `Fin` is
//!    useless there; pairs with empty `Inf` and duplicates are dropped).
//!
//! Limits are errors, not panics: more than [`MAX_APS`] propositions,
//! formulas deeper than [`MAX_DEPTH`], automata beyond
//! [`Config::max_states`].

use super::parity::{quotient, refine};
use super::rabin::{Dra, RabinPair, MAX_APS};
use super::{progress, safra, tableau};
use crate::ltl::nnf::Store;
use crate::ltl::{Formula, MAX_DEPTH};
use thiserror::Error;

/// Why a formula could not be translated.
#[derive(Clone, Debug, Error, PartialEq, Eq)]
pub enum TranslateError {
    /// Too many atomic propositions for the dense transition table.
    #[error("formula has {given} atomic propositions, more than the limit of {limit}")]
    TooManyAps {
        /// How many the formula has.
        given: usize,
        /// [`MAX_APS`].
        limit: usize,
    },
    /// The formula is nested too deeply.
    #[error("formula too deep ({depth} nested operators, limit {limit})")]
    TooDeep {
        /// The formula's depth.
        depth: usize,
        /// [`MAX_DEPTH`].
        limit: usize,
    },
    /// An intermediate automaton grew beyond the limit.
    #[error("the {stage} automaton exceeds {limit} states")]
    TooLarge {
        /// Which construction: `progression`, `tableau` or `determinisation`.
        stage: &'static str,
        /// [`Config::max_states`] (scaled down by the number of letters).
        limit: usize,
    },
}

/// Options of the translation.
#[derive(Clone, Debug)]
pub struct Config {
    /// The most states × letters any intermediate automaton may have
    /// (default 4 million).
    pub max_states: usize,
}

impl Default for Config {
    fn default() -> Config {
        Config {
            max_states: 1 << 22,
        }
    }
}

/// Translates `f` with the default [`Config`]. `Dra.aps` is `f.atoms()`.
pub fn translate(f: &Formula) -> Result<Dra, TranslateError> {
    translate_with(f, &Config::default())
}

/// Translates `f`.
pub fn translate_with(f: &Formula, config: &Config) -> Result<Dra, TranslateError> {
    let aps = f.atoms();
    if aps.len() > MAX_APS {
        return Err(TranslateError::TooManyAps {
            given: aps.len(),
            limit: MAX_APS,
        });
    }
    let depth = f.depth();
    if depth > MAX_DEPTH {
        return Err(TranslateError::TooDeep {
            depth,
            limit: MAX_DEPTH,
        });
    }
    let (store, root) = Store::from_formula(f);
    let limit = (config.max_states >> aps.len()).max(16);
    let too_large = |stage| move |_| TranslateError::TooLarge { stage, limit };
    let dra = match progress::translate(&store, root, limit) {
        Some(r) => r.map_err(too_large("progression"))?,
        None => {
            let tba = tableau::build(&store, root, limit).map_err(too_large("tableau"))?;
            let dpa = if tba.is_deterministic() {
                safra::from_deterministic(&tba)
            } else {
                safra::determinise(&tba, limit).map_err(too_large("determinisation"))?
            };
            dpa.to_dra(aps.clone())
        }
    };
    debug_assert_eq!(dra.aps, aps);
    Ok(minimise(&dra))
}

/// Cleans the pairs, merges equivalent states (partition refinement from
/// the acceptance signature) and numbers states in breadth-first order from
/// the initial state.
pub fn minimise(dra: &Dra) -> Dra {
    let n = dra.n_states;
    let l = dra.n_letters();
    let pairs = clean_pairs(&dra.pairs);
    // Initial partition: which sets each state belongs to.
    let mut sig_of: std::collections::HashMap<Vec<(bool, bool)>, u32> = Default::default();
    let init: Vec<u32> = (0..n as u32)
        .map(|q| {
            let sig: Vec<(bool, bool)> = pairs
                .iter()
                .map(|p| (p.fin.binary_search(&q).is_ok(), p.inf.binary_search(&q).is_ok()))
                .collect();
            let k = sig_of.len() as u32;
            *sig_of.entry(sig).or_insert(k)
        })
        .collect();
    let class = refine(n, l, &dra.delta, |_| (), init);
    let (k, initial, succ, _) = quotient(l, dra.initial, &dra.delta, &class);
    // Breadth-first renumbering of the reachable classes.
    let mut order = vec![initial];
    let mut new_id = vec![u32::MAX; k];
    new_id[initial as usize] = 0;
    let mut i = 0;
    while i < order.len() {
        let c = order[i] as usize;
        for a in 0..l {
            let t = succ[c * l + a];
            if new_id[t as usize] == u32::MAX {
                new_id[t as usize] = order.len() as u32;
                order.push(t);
            }
        }
        i += 1;
    }
    let mut delta = Vec::with_capacity(order.len() * l);
    for &c in &order {
        for a in 0..l {
            delta.push(new_id[succ[c as usize * l + a] as usize]);
        }
    }
    let map_set = |set: &[u32]| -> Vec<u32> {
        let mut v: Vec<u32> = set
            .iter()
            .map(|&q| new_id[class[q as usize] as usize])
            .filter(|&q| q != u32::MAX)
            .collect();
        v.sort_unstable();
        v.dedup();
        v
    };
    let pairs = clean_pairs(
        &pairs
            .iter()
            .map(|p| RabinPair {
                fin: map_set(&p.fin),
                inf: map_set(&p.inf),
            })
            .collect::<Vec<_>>(),
    );
    Dra {
        aps: dra.aps.clone(),
        n_states: order.len(),
        initial: 0,
        delta,
        pairs,
    }
}

fn clean_pairs(pairs: &[RabinPair]) -> Vec<RabinPair> {
    let mut out: Vec<RabinPair> = Vec::new();
    for p in pairs {
        let mut fin = p.fin.clone();
        fin.sort_unstable();
        fin.dedup();
        let mut inf: Vec<u32> = p
            .inf
            .iter()
            .copied()
            .filter(|q| fin.binary_search(q).is_err())
            .collect();
        inf.sort_unstable();
        inf.dedup();
        if inf.is_empty() {
            continue;
        }
        let q = RabinPair { fin, inf };
        if !out.contains(&q) {
            out.push(q);
        }
    }
    out
}

