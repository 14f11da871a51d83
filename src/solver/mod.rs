//! POMDP solvers with bounds: SARSOP, QMDP, FIB, Lovejoy's grid.
//!
//! **Architecture invariant.** A solver sees a [`crate::model::Pomdp`] and
//! optional sound state bounds, never an automaton or a formula.
