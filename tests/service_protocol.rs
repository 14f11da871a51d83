//! The worker protocol answered natively by [`pomcheck::service::Session`]: the requests and
//! answers the wasm tests check in the browser, without one.
#![cfg(not(target_arch = "wasm32"))]

mod protocol_common;
