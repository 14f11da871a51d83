//! Linear temporal logic: formulas, Spot-syntax parser and printer,
//! simplification, semantics on lasso words and random formulas.
//!
//! **Architecture invariant.** Knows nothing about automata or models.
