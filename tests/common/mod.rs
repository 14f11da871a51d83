//! Helpers shared by the integration tests.
#![allow(dead_code)]

use std::path::PathBuf;

/// A file of the workplace's shared folder (`../shared` beside the repository): the classic
/// benchmarks and the reference material. Falls back to `/work/shared` for worktrees elsewhere.
pub fn shared(relative: &str) -> PathBuf {
    let beside = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../shared")
        .join(relative);
    if beside.exists() {
        beside
    } else {
        PathBuf::from("/work/shared").join(relative)
    }
}

/// The contents of [`shared`]`(relative)`, panicking with the path when it cannot be read.
pub fn read_shared(relative: &str) -> String {
    let path = shared(relative);
    std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("cannot read {}: {e}", path.display()))
}
