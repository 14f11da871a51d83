//! The product POMDP `P ⊗ R` of a model and a deterministic Rabin automaton,
//! its success states and the reachability problem it reduces `Pr^max(φ)` to.
//!
//! **Architecture invariant.** The only module that sees both a model and an
//! automaton.
