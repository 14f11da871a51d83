//! The whole pipeline as one call: model + formula → product → solver → bounds and policy.
//!
//! `cli check`, the web worker and the benchmark runner all go through here, so they cannot
//! disagree on what a check is.
