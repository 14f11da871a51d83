//! Interning under a budget: keys to dense ids in the order they are first seen, refusing
//! cleanly past a number of keys or an estimate of the bytes they stand for.
//!
//! **Where it fits.** Every breadth-first exploration of a reachable state space — the product
//! `S × Q` ([`crate::product`]), a controller's Markov chain on `(s, q, n)` ([`crate::chain`]) —
//! numbers its states as it meets them and must stop with an error, not run out of memory, when
//! the space is too large (a wasm32 tab has at most 4 GiB, and dies rather than fails an
//! allocation). [`Meter`] is the one place where such a limit is checked; [`Interner`] adds the
//! map from keys to ids most explorations need.
//!
//! The bytes are the caller's conservative estimate of what a state will cost (its rows, its
//! share of the analyses), charged as states and edges are added, so the check happens before
//! the memory is used. Cost: one hash lookup per key.

use std::collections::HashMap;
use std::hash::Hash;

/// The most keys and estimated bytes an exploration may hold.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Budget {
    /// The most keys (never more than `u32::MAX − 1`: ids are `u32`).
    pub max_items: usize,
    /// The most estimated bytes.
    pub max_bytes: u64,
}

/// Which limit of a [`Budget`] a new key or charge would exceed.
#[derive(Clone, Copy, Debug, PartialEq, Eq, thiserror::Error)]
pub enum Exceeded {
    /// Too many keys.
    #[error("more than {limit} states")]
    Items {
        /// [`Budget::max_items`].
        limit: usize,
    },
    /// Too many bytes.
    #[error("more than {limit} bytes (estimated {estimated})")]
    Bytes {
        /// The estimate with the refused charge (a lower bound on the need).
        estimated: u64,
        /// [`Budget::max_bytes`].
        limit: u64,
    },
}

/// Keys and bytes counted against a [`Budget`].
#[derive(Clone, Debug)]
pub struct Meter {
    items: usize,
    bytes: u64,
    budget: Budget,
}

impl Meter {
    /// A meter that starts with `bytes` already charged (what the exploration holds before its
    /// first state).
    pub fn new(budget: Budget, bytes: u64) -> Meter {
        Meter {
            items: 0,
            bytes,
            budget,
        }
    }

    /// Admits one more key costing `bytes`, or says which limit it would exceed (nothing is
    /// counted then).
    pub fn admit(&mut self, bytes: u64) -> Result<(), Exceeded> {
        if self.items >= self.budget.max_items || self.items >= u32::MAX as usize - 1 {
            return Err(Exceeded::Items {
                limit: self.budget.max_items,
            });
        }
        self.charge(bytes)?;
        self.items += 1;
        Ok(())
    }

    /// Charges `bytes` more (edges, rows) without a new key.
    pub fn charge(&mut self, bytes: u64) -> Result<(), Exceeded> {
        let estimated = self.bytes.saturating_add(bytes);
        if estimated > self.budget.max_bytes {
            return Err(Exceeded::Bytes {
                estimated,
                limit: self.budget.max_bytes,
            });
        }
        self.bytes = estimated;
        Ok(())
    }

    /// The keys admitted.
    pub fn items(&self) -> usize {
        self.items
    }

    /// The bytes charged.
    pub fn bytes(&self) -> u64 {
        self.bytes
    }
}

/// Keys to dense `u32` ids, in order of first sight, within a [`Budget`].
#[derive(Clone, Debug)]
pub struct Interner<K> {
    index: HashMap<K, u32>,
    keys: Vec<K>,
    meter: Meter,
    cost: u64,
}

impl<K: Hash + Eq + Clone> Interner<K> {
    /// An empty interner whose keys cost `cost` bytes each.
    pub fn new(budget: Budget, cost: u64) -> Interner<K> {
        Interner {
            index: HashMap::new(),
            keys: Vec::new(),
            meter: Meter::new(budget, 0),
            cost,
        }
    }

    /// The id of `key`, added if new.
    pub fn intern(&mut self, key: K) -> Result<u32, Exceeded> {
        if let Some(&id) = self.index.get(&key) {
            return Ok(id);
        }
        self.meter.admit(self.cost)?;
        let id = self.keys.len() as u32;
        self.index.insert(key.clone(), id);
        self.keys.push(key);
        Ok(id)
    }

    /// The id of `key`, if it was interned.
    pub fn get(&self, key: &K) -> Option<u32> {
        self.index.get(key).copied()
    }

    /// Charges `bytes` more against the budget (see [`Meter::charge`]).
    pub fn charge(&mut self, bytes: u64) -> Result<(), Exceeded> {
        self.meter.charge(bytes)
    }

    /// The keys, by id.
    pub fn keys(&self) -> &[K] {
        &self.keys
    }

    /// The number of keys.
    pub fn len(&self) -> usize {
        self.keys.len()
    }

    /// Whether no key was interned.
    pub fn is_empty(&self) -> bool {
        self.keys.is_empty()
    }

    /// The map and the keys by id.
    pub fn into_parts(self) -> (HashMap<K, u32>, Vec<K>) {
        (self.index, self.keys)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ids_in_order_of_first_sight_and_both_limits() {
        let budget = Budget {
            max_items: 3,
            max_bytes: 100,
        };
        let mut i: Interner<(u32, u32)> = Interner::new(budget, 10);
        assert_eq!(i.intern((5, 1)), Ok(0));
        assert_eq!(i.intern((2, 2)), Ok(1));
        assert_eq!(i.intern((5, 1)), Ok(0));
        assert_eq!(i.intern((0, 0)), Ok(2));
        assert_eq!(i.intern((9, 9)), Err(Exceeded::Items { limit: 3 }));
        assert_eq!(i.get(&(9, 9)), None);
        assert_eq!(
            i.charge(71),
            Err(Exceeded::Bytes {
                estimated: 101,
                limit: 100
            })
        );
        assert_eq!(i.charge(70), Ok(()));
        assert_eq!(i.keys(), &[(5, 1), (2, 2), (0, 0)]);
        let mut m = Meter::new(budget, 95);
        assert_eq!(
            m.admit(6),
            Err(Exceeded::Bytes {
                estimated: 101,
                limit: 100
            })
        );
        assert_eq!((m.items(), m.bytes()), (0, 95));
    }
}
