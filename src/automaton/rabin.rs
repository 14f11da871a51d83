//! Deterministic Rabin automata: the data type the translator produces and the
//! product consumes.
//!
//! Letters are sets of atomic propositions encoded as bitmasks: bit `i` of a
//! [`Letter`] is set when `aps[i]` holds. The transition function is a dense
//! table over all `2^|AP|` letters, so the automaton is complete and
//! deterministic by construction.
//!
//! Acceptance is **state-based** Rabin: a run `q0 q1 …` is accepted when for
//! some pair `(Fin L, Inf K)` it visits `L` finitely often and `K` infinitely
//! often. (A parity condition is one such list of pairs.)

/// A set of atomic propositions as a bitmask over [`Dra::aps`].
pub type Letter = u32;

/// The most atomic propositions an automaton may have (the table has
/// `2^MAX_APS` columns per state).
pub const MAX_APS: usize = 16;

/// One Rabin pair `(Fin L, Inf K)` over automaton states.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct RabinPair {
    /// `L`: states to visit only finitely often, sorted.
    pub fin: Vec<u32>,
    /// `K`: states of which some must be visited infinitely often, sorted.
    pub inf: Vec<u32>,
}

/// A complete deterministic Rabin automaton with state-based acceptance.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Dra {
    /// Atomic propositions; bit `i` of a letter stands for `aps[i]`.
    pub aps: Vec<String>,
    /// The number of states.
    pub n_states: usize,
    /// The initial state.
    pub initial: u32,
    /// `delta[q * 2^|aps| + letter]` is the successor of `q` on `letter`.
    pub delta: Vec<u32>,
    /// The acceptance condition: accepted when some pair is satisfied.
    pub pairs: Vec<RabinPair>,
}

impl Dra {
    /// The number of letters, `2^|aps|`.
    pub fn n_letters(&self) -> usize {
        1usize << self.aps.len()
    }

    /// The successor of `q` on `letter`.
    pub fn step(&self, q: u32, letter: Letter) -> u32 {
        self.delta[q as usize * self.n_letters() + letter as usize]
    }

    /// The index of proposition `name` in [`Dra::aps`].
    pub fn ap_index(&self, name: &str) -> Option<usize> {
        self.aps.iter().position(|a| a == name)
    }
}
