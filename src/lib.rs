//! # Pomcheck: quantitative LTL model checking for POMDPs
//!
//! Given a partially observable Markov decision process whose states carry
//! atomic-proposition labels and an LTL formula φ over those labels, Pomcheck
//! computes a belief-state policy and certified bounds `[lower, upper]` on
//! `Pr^max(b0 ⊨ φ)`, following Bouton, Tumova and Kochenderfer, *Point-Based
//! Methods for Model Checking in Partially Observable Markov Decision
//! Processes* (AAAI 2020).
//!
//! ## The pipeline, and where each stage lives
//!
//! 1. [`ltl`]: parse φ (Spot's syntax) into a [`ltl::Formula`].
//! 2. [`automaton`]: translate φ into a complete deterministic Rabin automaton
//!    ([`automaton::Dra`]).
//! 3. [`model`]: the sparse [`model::Pomdp`], its file formats and the paper's
//!    three domains.
//! 4. [`product`]: the product POMDP `S × Q`, its maximal end components
//!    ([`graph`]), the success states and the reachability problem at
//!    discount 1, with sound fully observable MDP values.
//! 5. [`solver`]: SARSOP (lower and upper bounds), QMDP, FIB and Lovejoy's grid.
//! 6. [`policy`]: α-vector policies, belief updates and Monte Carlo estimates.
//! 7. [`chain`], [`support`], [`search`], [`bound`]: bounds on φ itself where the
//!    proxy is not exact — controllers evaluated exactly, found by plan, belief
//!    supports or search, and an upper bound by backups on φ's own value.
//!
//! [`pipeline`] runs all of it as one call.
//!
//! The front ends are adapters: `cli` (native only) and `wasm` (only on
//! `wasm32`). They are the only modules that know JSON files, the terminal or
//! JavaScript; everything else is plain Rust data and pure functions.
#![deny(missing_docs)]

pub mod automaton;
pub mod bound;
pub mod chain;
pub mod controller;
pub mod graph;
pub mod letters;
pub mod ltl;
pub mod model;
pub mod pipeline;
pub mod policy;
pub mod product;
pub mod props;
pub mod search;
pub mod service;
pub mod solver;
pub mod support;
pub mod util;

#[cfg(not(target_arch = "wasm32"))]
pub mod cli;

#[cfg(target_arch = "wasm32")]
pub mod wasm;

/// The version of this crate, as `pomcheck --version` prints it.
pub const VERSION: &str = env!("CARGO_PKG_VERSION");
