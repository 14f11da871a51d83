//! wasm-bindgen tests of the wasm API in a dedicated Web Worker (headless Chromium), where the page
//! runs the core.
#![cfg(target_arch = "wasm32")]

wasm_bindgen_test::wasm_bindgen_test_configure!(run_in_dedicated_worker);

mod protocol_common;
