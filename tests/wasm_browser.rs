//! wasm-bindgen tests of the wasm API on a page's main thread (headless Chromium).
#![cfg(target_arch = "wasm32")]

wasm_bindgen_test::wasm_bindgen_test_configure!(run_in_browser);

mod protocol_common;
