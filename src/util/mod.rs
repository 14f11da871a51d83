//! The foundation layer: small pieces of logic that several rooms need and that must exist
//! once — graph search, interning under a budget, the floating-point error model.
//!
//! **Invariant:** depends on nothing else in the crate; everything may depend on it.

pub mod intern;
pub mod rounding;
pub mod scc;
