//! ω-automata: deterministic Rabin automata ([`Dra`]), the translation from
//! LTL ([`translate()`]) and the printers (HOA, DOT, a plain-data view).
//!
//! Constructions, one module each: [`progress`] (obligation formulas by
//! formula progression), [`tableau`] (LTL to Büchi), [`safra`] (Büchi to
//! parity), [`parity`] (parity simplification and conversion to state-based
//! Rabin), [`translate`](mod@translate) (the route and the final
//! minimisation), [`merge`] (verified merging of language-equivalent
//! states) on top of [`equiv`] (exact inclusion and equivalence).
//! Printers: [`hoa`], [`dot`], [`view`]. [`run`] decides acceptance of
//! lasso words (for tests and the front end).
//!
//! **Architecture invariant.** Depends on [`crate::ltl`] only; knows nothing
//! about models.

pub mod cover;
pub mod dot;
pub mod equiv;
pub mod hoa;
pub mod merge;
pub mod parity;
pub mod progress;
pub mod rabin;
pub mod run;
pub mod safra;
pub mod tableau;
pub mod translate;
pub mod view;

pub use rabin::{Dra, Letter, RabinPair, MAX_APS};
pub use translate::{
    translate, translate_with, translate_with_stats, Config, Stats, TranslateError,
};
