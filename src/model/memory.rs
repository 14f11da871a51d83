//! Memory estimates, checked by loaders and generators before they allocate.
//!
//! A model file can declare `states: 4000000000` in one line, and a domain
//! spec can ask for a grid whose state space does not fit in a browser tab.
//! Every loader and generator therefore computes [`estimate_bytes`] from the
//! model's shape as soon as it knows it, and refuses with a [`MemoryError`]
//! (carrying the estimate and the limit) instead of letting the allocator
//! abort the process. The default limit, [`DEFAULT_LIMIT_BYTES`] (2 GiB),
//! is what a 32-bit WebAssembly memory can hold in practice.
//!
//! The estimate is a simple upper-side count of what a [`crate::model::Pomdp`]
//! stores: per stored probability 12 bytes (a `u32` column and an `f64`
//! value) plus the per-row offsets, the dense reward table and the names.
//! Loaders add the scratch space they need on top. Cost: O(1).
//! The alternative rejected, catching allocation failure, is not possible on
//! stable Rust for `Vec` growth (it aborts).

use thiserror::Error;

/// The default memory limit: 2 GiB, what fits a browser tab.
pub const DEFAULT_LIMIT_BYTES: u64 = 2 << 30;

/// The sizes that determine a model's memory footprint.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct ModelShape {
    /// `|S|`.
    pub states: u64,
    /// `|A|`.
    pub actions: u64,
    /// `|O|`.
    pub observations: u64,
    /// Stored transition probabilities over all actions.
    pub transition_nonzeros: u64,
    /// Stored observation probabilities over all actions.
    pub observation_nonzeros: u64,
}

/// A memory limit in bytes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct MemoryLimit {
    /// The largest estimate accepted, in bytes.
    pub bytes: u64,
}

impl Default for MemoryLimit {
    /// [`DEFAULT_LIMIT_BYTES`].
    fn default() -> MemoryLimit {
        MemoryLimit {
            bytes: DEFAULT_LIMIT_BYTES,
        }
    }
}

/// A model refused because its estimated size exceeds the limit.
#[derive(Clone, Debug, Error, PartialEq, Eq)]
#[error(
    "model needs about {} MiB ({estimate} bytes), over the memory limit of {} MiB ({limit} bytes)",
    estimate >> 20,
    limit >> 20
)]
pub struct MemoryError {
    /// The estimate in bytes.
    pub estimate: u64,
    /// The limit in bytes.
    pub limit: u64,
}

/// Estimated bytes a [`crate::model::Pomdp`] of this shape occupies.
///
/// Saturating: an absurd shape gives `u64::MAX`, never an overflow.
pub fn estimate_bytes(shape: &ModelShape) -> u64 {
    let entry = 12u64; // u32 column + f64 value
    let offsets = 8u64; // one usize per row
    let rows = shape.actions.saturating_mul(shape.states);
    let nonzeros = shape
        .transition_nonzeros
        .saturating_add(shape.observation_nonzeros);
    let names = shape
        .states
        .saturating_add(shape.actions)
        .saturating_add(shape.observations)
        .saturating_mul(32);
    nonzeros
        .saturating_mul(entry)
        .saturating_add(rows.saturating_mul(2 * offsets + 8)) // two CSR offsets + reward
        .saturating_add(shape.states.saturating_mul(12)) // initial belief
        .saturating_add(names)
}

impl MemoryLimit {
    /// Refuses a shape whose [`estimate_bytes`] exceeds the limit.
    pub fn check(&self, shape: &ModelShape) -> Result<(), MemoryError> {
        self.check_bytes(estimate_bytes(shape))
    }

    /// Refuses an estimate (in bytes) above the limit.
    pub fn check_bytes(&self, estimate: u64) -> Result<(), MemoryError> {
        if estimate > self.bytes {
            Err(MemoryError {
                estimate,
                limit: self.bytes,
            })
        } else {
            Ok(())
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn huge_shapes_are_refused_with_the_estimate() {
        let shape = ModelShape {
            states: 4_000_000_000,
            actions: 4,
            observations: 2,
            transition_nonzeros: 16_000_000_000,
            observation_nonzeros: 0,
        };
        let err = MemoryLimit::default().check(&shape).unwrap_err();
        assert_eq!(err.estimate, estimate_bytes(&shape));
        assert!(err.estimate > DEFAULT_LIMIT_BYTES);
        assert!(err.to_string().contains("memory limit"));
    }

    #[test]
    fn small_shapes_pass_and_estimates_saturate() {
        let shape = ModelShape {
            states: 201,
            actions: 8,
            observations: 3,
            transition_nonzeros: 1608,
            observation_nonzeros: 1608,
        };
        assert!(MemoryLimit::default().check(&shape).is_ok());
        let absurd = ModelShape {
            states: u64::MAX,
            actions: u64::MAX,
            ..ModelShape::default()
        };
        assert_eq!(estimate_bytes(&absurd), u64::MAX);
    }
}
