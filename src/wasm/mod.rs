//! The wasm-bindgen adapter: the only code that knows JavaScript.
//!
//! A thin layer: [`Session`] holds the pipeline's values between requests (model, automaton,
//! product, solver) and answers the worker protocol of [`protocol`], converting between JS values
//! and the core's plain data with `serde-wasm-bindgen`. It never touches the DOM; the page draws,
//! the worker (`www/worker.js`) calls [`Session::handle`].
//!
//! Cost: one (de)serialisation per request; the solver runs in slices of the page's choosing, so
//! the worker can post progress and see `stop` between them.

mod check;
pub mod protocol;
mod rollout;
mod session;

pub use session::Session;

use wasm_bindgen::prelude::*;

/// Installs the panic hook: a Rust panic reaches the console with its message (through
/// `console_error_panic_hook`) and is stored in the global `__pomcheck_panic`, where the worker
/// reads it to tell the page what went wrong before it is replaced by a fresh worker.
#[wasm_bindgen(start)]
pub fn start() {
    std::panic::set_hook(Box::new(|info| {
        let message = info.to_string();
        let _ = js_sys::Reflect::set(
            &js_sys::global(),
            &JsValue::from_str("__pomcheck_panic"),
            &JsValue::from_str(&message),
        );
        console_error_panic_hook::hook(info);
    }));
}

/// The crate version, as the CLI's `--version` prints it.
#[wasm_bindgen]
pub fn version() -> String {
    crate::VERSION.to_string()
}

/// Test hook: panics on purpose. The end-to-end tests use it (through the `debug_panic` request)
/// to check that a crash is reported on the page and the next check runs in a fresh worker.
#[wasm_bindgen]
pub fn debug_panic() {
    panic!("debug_panic: a deliberate panic (test hook)");
}
