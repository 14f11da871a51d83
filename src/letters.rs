//! How a model's labels become the automaton's letters, and when the automaton reads them.
//!
//! **Where it fits.** A model labels states (and PRISM models state–action pairs) with
//! proposition names ([`crate::model`] knows nothing about automata); an automaton reads
//! letters, bitmasks over its propositions ([`crate::automaton`] knows nothing about models).
//! Every place that runs the automaton along the model — the product ([`crate::product`]), the
//! belief supports ([`crate::support`]), the controllers' Markov chains ([`crate::chain`]), the
//! simulations ([`crate::policy`]) and the page's rollouts — builds its [`Letters`] here and
//! steps the automaton through [`Letters::start`] and [`Letters::after`]. So the labelling
//! convention lives in one place, and a plan made on the product meets the same automaton
//! states everywhere else.
//!
//! **The convention** (the paper's): a state reads its own letter on entry, `(s, q) --a-->
//! (s', δ(q, L(s')))`, initial `(s, δ(q0, L(s)))`; where some proposition is a state–action
//! label, the letter of the move is read when leaving instead, `δ(q, L(s) ∪ L(s, a))`.
//!
//! Cost: one pass over the labels; a letter is a word per state (and per state–action pair when
//! needed).

use crate::automaton::{Dra, Letter, MAX_APS};
use crate::model::Pomdp;

/// Why the letters of a list of propositions cannot be read on a model.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
pub enum LettersError {
    /// A proposition is not a label of the model.
    #[error("proposition `{name}` is not a label of the model ({})", known_labels(.known))]
    UnknownProposition {
        /// The proposition.
        name: String,
        /// The model's labels, sorted, so the message can say what exists.
        known: Vec<String>,
    },
    /// A state–action label where only state labels may be read (the pure reachability
    /// shortcut: the caller must use the automaton product instead).
    #[error("proposition `{name}` is a state-action label: the pure reachability shortcut does not apply")]
    StateActionProposition {
        /// The proposition.
        name: String,
    },
    /// More propositions than a letter can hold.
    #[error("{given} propositions, at most {limit} are supported")]
    TooManyPropositions {
        /// The number given.
        given: usize,
        /// The limit.
        limit: usize,
    },
}

/// "its labels: a, b" or "it has no labels", for [`LettersError::UnknownProposition`].
fn known_labels(known: &[String]) -> String {
    if known.is_empty() {
        "it has no labels".to_string()
    } else {
        format!("its labels: {}", known.join(", "))
    }
}

/// Which kinds of labels a letter may read.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum LabelKinds {
    /// State and state–action labels (the automaton product).
    Both,
    /// State labels only (the pure reachability shortcut).
    StateOnly,
}

/// The letter of every state and state–action pair over a list of
/// propositions.
#[derive(Clone, Debug)]
pub struct Letters {
    /// `L(s)` as a bitmask.
    pub state: Vec<Letter>,
    /// `L(s, a)` at `s · |A| + a`, when some proposition is a state–action
    /// label.
    pub state_action: Option<Vec<Letter>>,
    n_actions: usize,
}

impl Letters {
    /// The letters of `aps` (the automaton's propositions, bit `i` for `aps[i]`) on `pomdp`.
    /// Every proposition must be a label of the model; with [`LabelKinds::StateOnly`], a
    /// state label.
    pub fn new(pomdp: &Pomdp, aps: &[String], kinds: LabelKinds) -> Result<Letters, LettersError> {
        if aps.len() > MAX_APS {
            return Err(LettersError::TooManyPropositions {
                given: aps.len(),
                limit: MAX_APS,
            });
        }
        let (n, n_actions) = (pomdp.n_states(), pomdp.n_actions());
        let mut state = vec![0 as Letter; n];
        let mut state_action: Option<Vec<Letter>> = None;
        for (i, name) in aps.iter().enumerate() {
            let bit = 1 << i;
            let sa = pomdp.labels.state_action.get(name);
            if sa.is_some() && kinds == LabelKinds::StateOnly {
                return Err(LettersError::StateActionProposition { name: name.clone() });
            }
            let st = pomdp.labels.state.get(name);
            if st.is_none() && sa.is_none() {
                return Err(LettersError::UnknownProposition {
                    name: name.clone(),
                    known: pomdp.labels.names().into_iter().map(String::from).collect(),
                });
            }
            for &s in st.into_iter().flatten() {
                state[s as usize] |= bit;
            }
            if let Some(pairs) = sa {
                let table = state_action.get_or_insert_with(|| vec![0; n * n_actions]);
                for &(s, a) in pairs {
                    table[s as usize * n_actions + a as usize] |= bit;
                }
            }
        }
        Ok(Letters {
            state,
            state_action,
            n_actions,
        })
    }

    /// Whether a product state reads its own letter on entry: when no
    /// proposition is a state–action label (the module doc of
    /// [`crate::product`]).
    pub fn on_entry(&self) -> bool {
        self.state_action.is_none()
    }

    /// The automaton state of a run that starts in `s`: `δ(q0, L(s))` when
    /// states read their letter on entry, `q0` otherwise. With
    /// [`Letters::after`] this is the one place the convention lives: the
    /// product, the supports, their planning problem, the chains and the
    /// simulations all step the automaton through these two, so a plan made
    /// on one meets the same automaton states in the others.
    pub fn start(&self, dra: &Dra, s: u32) -> u32 {
        if self.on_entry() {
            dra.step(dra.initial, self.state[s as usize])
        } else {
            dra.initial
        }
    }

    /// The automaton state after the move `s --a--> t` from `q`:
    /// `δ(q, L(t))` on entry, `δ(q, L(s) ∪ L(s, a))` otherwise.
    pub fn after(&self, dra: &Dra, q: u32, s: u32, a: u32, t: u32) -> u32 {
        if self.on_entry() {
            dra.step(q, self.state[t as usize])
        } else {
            dra.step(q, self.read(s, a))
        }
    }

    /// `L(s) ∪ L(s, a)`.
    pub fn read(&self, s: u32, a: u32) -> Letter {
        let l = self.state[s as usize];
        match &self.state_action {
            Some(t) => l | t[s as usize * self.n_actions + a as usize],
            None => l,
        }
    }
}
