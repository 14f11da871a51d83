//! The wasm API tests, shared by `wasm_browser.rs` (main thread) and `wasm_worker.rs` (dedicated
//! worker): the same checks run in both places the page uses the core.

use pomcheck::wasm::Session;
use serde_json::{json, Value};
use wasm_bindgen::JsValue;
use wasm_bindgen_test::wasm_bindgen_test;

/// Sends `request` (a JSON value) to the session: `Ok(answer)` or `Err(error reply)`.
fn ask(session: &mut Session, request: Value) -> Result<Value, Value> {
    let serializer = serde_wasm_bindgen::Serializer::json_compatible();
    let js = serde::Serialize::serialize(&request, &serializer).unwrap();
    let back = |v: JsValue| -> Value { serde_wasm_bindgen::from_value(v).unwrap_or(Value::Null) };
    session.handle(js).map(back).map_err(back)
}

#[wasm_bindgen_test]
fn version_matches_the_crate() {
    assert_eq!(pomcheck::wasm::version(), env!("CARGO_PKG_VERSION"));
    let mut s = Session::new();
    assert_eq!(ask(&mut s, json!({"kind": "version", "id": 7})).unwrap(), json!(env!("CARGO_PKG_VERSION")));
}

#[wasm_bindgen_test]
fn a_malformed_request_is_a_protocol_error() {
    let mut s = Session::new();
    for bad in [json!({"kind": "no_such_request"}), json!({"no_kind": 1}), json!(42), json!({"kind": "step"}), json!({"kind": "parse_formula", "text": 3})] {
        let err = ask(&mut s, bad.clone()).expect_err(&format!("{bad} was accepted"));
        assert_eq!(err["stage"], "protocol", "{bad}: {err}");
        assert!(err["message"].as_str().unwrap().starts_with("malformed request"), "{err}");
    }
}
