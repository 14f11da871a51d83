//! The wasm-bindgen adapter: the only code that knows JavaScript.
//!
//! A thin layer: it converts between JS values and the core's plain data
//! (serde via `serde-wasm-bindgen`) and calls the core. It never touches the
//! DOM; the page draws, the worker calls these functions.

use wasm_bindgen::prelude::*;

/// Installs the panic hook so a Rust panic reaches the console (and the
/// worker's error handler) with its message.
#[wasm_bindgen(start)]
pub fn start() {
    console_error_panic_hook::set_once();
}

/// The crate version, as the CLI's `--version` prints it.
#[wasm_bindgen]
pub fn version() -> String {
    crate::VERSION.to_string()
}
