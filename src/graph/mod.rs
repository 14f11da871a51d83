//! Graph analyses of the product's underlying MDP: strongly connected
//! components, maximal end components, `Prob0`/`Prob1`.
//!
//! **Architecture invariant.** Sees transition structure only, never labels,
//! automata or observations.
