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
//!    automaton ([`super::tableau`]), reduced by direct simulation, used as
//!    it is when it happens to be deterministic and otherwise determinised
//!    by Safra–Piterman ([`super::safra`]) into a parity automaton,
//!    simplified and made state-based ([`super::parity`]). The same is done
//!    for the negation, whose parity automaton complemented (priorities
//!    shifted by one) is often much smaller; when the result has more than
//!    8 states the unreduced Büchi automata are tried too. The smallest
//!    candidate wins (cost: up to four translations; the alternative, one
//!    fixed route, gave up to 234 states on the specification patterns);
//! 4. the state-based automaton is minimised by partition refinement with
//!    the acceptance signature of the states as initial partition, and its
//!    Rabin pairs are cleaned (a state of `Inf` that is also in `Fin` is
//!    useless there; pairs with empty `Inf` and duplicates are dropped);
//!    states on no cycle lose their marks (they are visited at most once);
//! 5. language-equivalent states are merged where an exact equivalence
//!    check proves the merge harmless ([`super::merge`], [`super::equiv`]):
//!    this took the largest specification pattern from 39 states to 15.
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

/// Which construction produced an automaton, and the sizes on the way.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct Stats {
    /// `progression` (obligation formulas), `buchi` (the tableau was
    /// already deterministic) or `safra` (determinised).
    pub route: &'static str,
    /// States of the Büchi automaton (zero on the progression route).
    pub buchi_states: usize,
    /// States before the final minimisation (on the general route the
    /// candidates are minimised to pick the smallest, so this equals the
    /// final count there).
    pub unminimised_states: usize,
}

/// Translates `f`.
pub fn translate_with(f: &Formula, config: &Config) -> Result<Dra, TranslateError> {
    translate_with_stats(f, config).map(|(d, _)| d)
}

/// Translates `f` and reports how.
pub fn translate_with_stats(f: &Formula, config: &Config) -> Result<(Dra, Stats), TranslateError> {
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
    let mut stats = Stats::default();
    let dra = match progress::translate(&store, root, limit) {
        Some(r) => {
            stats.route = "progression";
            r.map_err(too_large("progression"))?
        }
        None => {
            // The complement of the negation's automaton is sometimes much
            // smaller (nondeterminism in the tableau is not symmetric), and
            // the simulation quotient does not always help Safra: keep the
            // smallest of the four.
            let mut store = store.clone();
            let neg = store.negate(root);
            let mut best: Option<(Dra, &'static str, usize)> = None;
            for simplify in [true, false] {
                // The unsimplified variants only when the result is large.
                if !simplify && best.as_ref().is_some_and(|b| b.0.n_states <= 8) {
                    break;
                }
                for (r, complement) in [(root, false), (neg, true)] {
                    let (d, route, buchi) = general(&store, r, &aps, limit, complement, simplify)?;
                    let d = minimise(&d);
                    let better = best.as_ref().is_none_or(|(b, _, _)| {
                        (d.n_states, d.pairs.len()) < (b.n_states, b.pairs.len())
                    });
                    if better {
                        best = Some((d, route, buchi));
                    }
                }
            }
            let (d, route, buchi) = best.expect("at least one candidate");
            stats.route = route;
            stats.buchi_states = buchi;
            d
        }
    };
    debug_assert_eq!(dra.aps, aps);
    stats.unminimised_states = dra.n_states;
    Ok((super::merge::reduce(&minimise(&dra)), stats))
}

/// The general route: tableau, simulation reduction, determinisation (or
/// the Büchi automaton itself when deterministic), parity to Rabin; with
/// `complement`, the automaton of the complement of `root`'s language.
fn general(
    store: &Store,
    root: crate::ltl::nnf::NodeId,
    aps: &[String],
    limit: usize,
    complement: bool,
    simplify: bool,
) -> Result<(Dra, &'static str, usize), TranslateError> {
    let too_large = |stage| move |_| TranslateError::TooLarge { stage, limit };
    let tba = tableau::build(store, root, limit).map_err(too_large("tableau"))?;
    let tba = if simplify { tableau::reduce(&tba) } else { tba };
    let (mut dpa, route) = if tba.is_deterministic() {
        (safra::from_deterministic(&tba), "buchi")
    } else {
        let d = safra::determinise(&tba, limit).map_err(too_large("determinisation"))?;
        (d, "safra")
    };
    if complement {
        for p in dpa.prio.iter_mut() {
            *p += 1;
        }
    }
    let route = match (route, complement) {
        ("buchi", true) => "co-buchi",
        ("safra", true) => "safra-neg",
        (r, _) => r,
    };
    let dra = dpa.to_dra(aps.to_vec());
    Ok((dra, route, tba.n_states))
}

/// Cleans the pairs, merges equivalent states (partition refinement from
/// the acceptance signature) and numbers states in breadth-first order from
/// the initial state.
pub fn minimise(dra: &Dra) -> Dra {
    let n = dra.n_states;
    let l = dra.n_letters();
    // A state on no cycle is visited at most once: its marks never matter,
    // and clearing them lets it merge with unmarked states.
    let on_cycle = on_cycle(dra);
    let pairs: Vec<RabinPair> = dra
        .pairs
        .iter()
        .map(|p| RabinPair {
            fin: p
                .fin
                .iter()
                .copied()
                .filter(|&q| on_cycle[q as usize])
                .collect(),
            inf: p
                .inf
                .iter()
                .copied()
                .filter(|&q| on_cycle[q as usize])
                .collect(),
        })
        .collect();
    let pairs = clean_pairs(&pairs);
    // Initial partition: which sets each state belongs to.
    let mut sig_of: std::collections::HashMap<Vec<(bool, bool)>, u32> = Default::default();
    let init: Vec<u32> = (0..n as u32)
        .map(|q| {
            let sig: Vec<(bool, bool)> = pairs
                .iter()
                .map(|p| {
                    (
                        p.fin.binary_search(&q).is_ok(),
                        p.inf.binary_search(&q).is_ok(),
                    )
                })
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

/// Whether each state lies on a cycle (a non-trivial strongly connected
/// component, or a self-loop).
fn on_cycle(dra: &Dra) -> Vec<bool> {
    let l = dra.n_letters();
    let adj: Vec<Vec<u32>> = (0..dra.n_states)
        .map(|q| dra.delta[q * l..(q + 1) * l].to_vec())
        .collect();
    let comp = crate::util::scc::components(&adj);
    let mut size = vec![0usize; dra.n_states];
    for &c in &comp {
        size[c as usize] += 1;
    }
    (0..dra.n_states)
        .map(|q| size[comp[q] as usize] > 1 || adj[q].contains(&(q as u32)))
        .collect()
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
