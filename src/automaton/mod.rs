//! ω-automata: deterministic Rabin automata ([`Dra`]) and the translation
//! from LTL.
//!
//! **Architecture invariant.** Depends on [`crate::ltl`] only; knows nothing
//! about models.

pub mod rabin;

pub use rabin::{Dra, Letter, RabinPair, MAX_APS};
