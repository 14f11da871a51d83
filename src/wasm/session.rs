//! The session behind the worker: the pipeline's values between requests.

use super::protocol::{ErrorReply, Request};
use serde::Serialize;
use wasm_bindgen::prelude::*;

/// One page's state in the core: the loaded model and the running or finished check.
#[wasm_bindgen]
#[derive(Default)]
pub struct Session {}

#[wasm_bindgen]
impl Session {
    /// An empty session.
    #[wasm_bindgen(constructor)]
    pub fn new() -> Session {
        Session::default()
    }

    /// Answers one protocol request (`{kind, ...}`); throws an `ErrorReply` object on failure.
    pub fn handle(&mut self, request: JsValue) -> Result<JsValue, JsValue> {
        let request: Request = serde_wasm_bindgen::from_value(request)
            .map_err(|e| to_js(&ErrorReply::new("protocol", format!("malformed request: {e}"))))?;
        self.answer(request).map_err(|e| to_js(&e))
    }
}

impl Session {
    fn answer(&mut self, request: Request) -> Result<JsValue, ErrorReply> {
        match request {
            Request::Version => Ok(to_js(&crate::VERSION)),
            Request::DebugPanic => {
                super::debug_panic();
                unreachable!()
            }
            other => Err(ErrorReply::new("protocol", format!("not available yet: {other:?}"))),
        }
    }
}

fn to_js<T: Serialize + ?Sized>(value: &T) -> JsValue {
    value
        .serialize(&serde_wasm_bindgen::Serializer::json_compatible())
        .unwrap_or(JsValue::NULL)
}
