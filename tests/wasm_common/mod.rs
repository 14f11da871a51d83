//! The wasm API tests, shared by `wasm_browser.rs` (main thread) and `wasm_worker.rs` (dedicated
//! worker): the same checks run in both places the page uses the core.

use wasm_bindgen_test::wasm_bindgen_test;

#[wasm_bindgen_test]
fn version_matches_the_crate() {
    assert_eq!(pomcheck::wasm::version(), env!("CARGO_PKG_VERSION"));
}
