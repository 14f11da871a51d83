//! The page's service: the worker protocol and the session that answers it, as plain Rust.
//!
//! **Where it fits.** The web worker posts requests (`{id, kind, ...fields}`) and gets answers;
//! [`protocol`] types every message (serde, tagged by `kind`), [`Session`] holds the values
//! between requests (the loaded model, the prepared problem of the last formula, the running
//! [`crate::pipeline::Check`], the controller shown) and answers, and [`rollout`] shapes
//! simulated episodes for the page's drawings. The work itself is the pipeline's: a check is the
//! same [`crate::pipeline::Check`] the command line loops, so the two cannot drift.
//!
//! Nothing here knows JavaScript: the wasm adapter (`src/wasm`, on `wasm32` only) converts
//! between JS values and these types and is a few dozen lines; the same session runs natively
//! in the tests (`tests/service_protocol.rs`), without a browser.
//!
//! *Alternative rejected*: the session inside the wasm adapter (what it was): every protocol
//! test then needed a browser, and the adapter held pipeline logic of its own.

mod grading;
pub mod outward;
pub mod play;
pub mod protocol;
pub mod rollout;
mod session;

pub use protocol::{ErrorReply, Reply, Request};
pub use session::{step_reply, Session};
