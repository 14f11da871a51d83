//! The wasm-bindgen adapter: the only code that knows JavaScript.
//!
//! A thin layer over [`crate::service`]: [`Session::handle`] converts the worker's request object
//! into a [`Request`] with `serde-wasm-bindgen`, lets the service session answer it, and converts
//! the [`Reply`] (or the [`ErrorReply`]) back. It never touches the DOM; the page draws, the
//! worker (`www/worker.js`) calls [`Session::handle`] and steps checks in slices.
//!
//! Cost: one (de)serialisation per request.

use serde::Serialize;
use wasm_bindgen::prelude::*;

use crate::service::{self, ErrorReply, Reply, Request};

/// One page's state in the core (the worker keeps one per session).
#[wasm_bindgen]
#[derive(Default)]
pub struct Session {
    inner: service::Session,
}

#[wasm_bindgen]
impl Session {
    /// An empty session.
    #[wasm_bindgen(constructor)]
    pub fn new() -> Session {
        Session::default()
    }

    /// Answers one protocol request (`{kind, ...}`); throws an `ErrorReply` object on failure.
    pub fn handle(&mut self, request: JsValue) -> Result<JsValue, JsValue> {
        let request: Request = serde_wasm_bindgen::from_value(request).map_err(|e| {
            to_js(&ErrorReply::new(
                "protocol",
                format!("malformed request: {e}"),
            ))
        })?;
        match self.inner.answer(request) {
            Ok(Reply::Null) => Ok(JsValue::NULL),
            Ok(reply) => Ok(to_js(&reply)),
            Err(e) => Err(to_js(&e)),
        }
    }
}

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

fn to_js<T: Serialize + ?Sized>(value: &T) -> JsValue {
    value
        .serialize(&serde_wasm_bindgen::Serializer::json_compatible())
        .unwrap_or(JsValue::NULL)
}
