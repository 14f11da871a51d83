//! POMDP models: the sparse [`Pomdp`] type, its file formats, validation and
//! the paper's three domains.
//!
//! Code map:
//! - [`pomdp`], [`sparse`]: the data (CSR rows, labels).
//! - [`validate`](mod@validate): the invariants every later stage relies on.
//! - [`memory`]: size estimates checked before anything large is allocated.
//! - [`cassandra`], [`json`]: the `.pomdp` and JSON formats.
//! - [`labels`]: label sidecars and `--label` flags for `.pomdp` models.
//! - [`disabled`]: the actions that lead to PRISM's sink for disabled
//!   actions, and whether the agent always sees which they are.
//! - [`domains`]: generators for the paper's grid world, RockSample and drone
//!   surveillance, and their drawing layouts.
//! - [`load`]: one entry point from a spec (`rocksample:5:3`) or a path.
//!
//! **Architecture invariant.** `model` knows nothing about LTL or automata:
//! labels are plain proposition names.

pub mod cassandra;
pub mod disabled;
pub mod domains;
pub mod drn;
pub mod json;
pub mod labels;
pub mod load;
pub mod memory;
pub mod pomdp;
pub mod prism;
pub mod sparse;
pub mod validate;

pub use disabled::DisabledActions;
pub use pomdp::{Distribution, Labels, Pomdp};
pub use sparse::{Row, SparseMatrix};
pub use validate::{check_atoms, validate, ModelError, RowKind, Warning};
