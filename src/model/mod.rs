//! POMDP models: the sparse [`Pomdp`] type, its file formats, validation and
//! the paper's three domains.
//!
//! **Architecture invariant.** `model` knows nothing about LTL or automata:
//! labels are plain proposition names.

pub mod drn;
pub mod pomdp;
pub mod prism;
pub mod sparse;

pub use pomdp::{Distribution, Labels, Pomdp};
pub use sparse::{Row, SparseMatrix};
