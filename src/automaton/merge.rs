//! Merging language-equivalent states of a deterministic Rabin automaton,
//! each merge verified exactly: the last step of the translation.
//!
//! Moore-style minimisation ([`super::translate::minimise`]) only merges
//! states whose runs carry the same marks step by step. Deterministic
//! ω-automata often have more redundancy: two states with the same language
//! whose marks differ (typically the "obligation pending" and "obligation
//! discharged" copies Safra's construction creates). Merging such states is
//! not always correct — it changes which states a run visits infinitely
//! often — so every merge is checked: redirect the transitions into `q` to
//! `r` and keep the result only if it is language-equivalent to the
//! automaton before the merge ([`super::equiv::equivalent`], an exact
//! decision procedure). Merged states just become unreachable; each pass
//! over the candidates ends with a minimisation, and passes repeat while
//! they merge something. Candidate pairs are the states that agree on a
//! fixed sample of lasso words read from them (a necessary condition for
//! equivalent languages, and a cheap filter); the merges tried are bounded
//! by [`MAX_ATTEMPTS`]. The sample is drawn with a fixed seed, so the
//! result is deterministic.
//!
//! Cost: each attempt builds the product of two nearly identical automata
//! (about `|Q|` states times the letters). The alternative rejected:
//! language-equivalence quotients without verification, which are unsound
//! for ω-automata in general.

use super::equiv::equivalent;
use super::rabin::{Dra, Letter};
use super::translate::minimise;
use rand::rngs::SmallRng;
use rand::{Rng, SeedableRng};

/// The most merges [`reduce`] tries.
pub const MAX_ATTEMPTS: usize = 2000;

/// Lasso words per state in the candidate filter.
const SAMPLES: usize = 48;

/// `dra` with language-equivalent states merged where that preserves the
/// language (verified), minimised.
pub fn reduce(dra: &Dra) -> Dra {
    let mut d = dra.clone();
    let samples = lasso_sample(d.n_letters());
    let mut attempts = 0;
    // Passes over all candidate pairs; merged states are only redirected
    // (they become unreachable, indices stay stable) until the pass ends.
    loop {
        let sig: Vec<Vec<bool>> = (0..d.n_states as u32)
            .map(|q| signature(&d, q, &samples))
            .collect();
        let mut dead = vec![false; d.n_states];
        let mut merged_any = false;
        'pass: for q in (1..d.n_states as u32).rev() {
            for r in 0..q {
                if dead[r as usize] || sig[q as usize] != sig[r as usize] {
                    continue;
                }
                if attempts >= MAX_ATTEMPTS {
                    break 'pass;
                }
                attempts += 1;
                let merged = redirect(&d, q, r);
                if equivalent(&merged, &d) {
                    d = merged;
                    dead[q as usize] = true;
                    merged_any = true;
                    break;
                }
            }
        }
        d = minimise(&d);
        if !merged_any || attempts >= MAX_ATTEMPTS {
            return d;
        }
    }
}

/// `dra` with every transition into `from` sent to `to` instead.
fn redirect(dra: &Dra, from: u32, to: u32) -> Dra {
    let mut d = dra.clone();
    for t in d.delta.iter_mut() {
        if *t == from {
            *t = to;
        }
    }
    if d.initial == from {
        d.initial = to;
    }
    d
}

type Lasso = (Vec<Letter>, Vec<Letter>);

fn lasso_sample(letters: usize) -> Vec<Lasso> {
    let mut rng = SmallRng::seed_from_u64(0x5afe);
    let l = letters as Letter;
    (0..SAMPLES)
        .map(|_| {
            let pu = rng.random_range(0..6);
            let pv = rng.random_range(1..6);
            let u = (0..pu).map(|_| rng.random_range(0..l)).collect();
            let v = (0..pv).map(|_| rng.random_range(0..l)).collect();
            (u, v)
        })
        .collect()
}

/// Acceptance of the sample words read from `q`.
fn signature(dra: &Dra, q: u32, samples: &[Lasso]) -> Vec<bool> {
    samples
        .iter()
        .map(|(u, v)| dra.accepts_infinity_set(&dra.infinity_set_from(q, u, v)))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::automaton::RabinPair;

    /// Over one proposition `a` (letters 0 = `!a`, 1 = `a`), with `inf` the
    /// states of the single pair's `Inf` set.
    fn dra(delta: Vec<u32>, inf: Vec<u32>) -> Dra {
        Dra {
            aps: vec!["a".into()],
            n_states: delta.len() / 2,
            initial: 0,
            delta,
            pairs: vec![RabinPair { fin: vec![], inf }],
        }
    }

    #[test]
    fn equivalent_states_with_different_marks_merge() {
        // Every run comes back to the marked state 0, so both states accept
        // every word; Moore minimisation keeps them apart (different marks).
        let d = dra(vec![0, 1, 0, 0], vec![0]);
        assert_eq!(minimise(&d).n_states, 2);
        let r = reduce(&d);
        assert_eq!(r.n_states, 1);
        assert!(equivalent(&r, &d));
    }

    #[test]
    fn a_merge_that_changes_the_language_is_refused() {
        // G F a: state 1 (just read `a`) is marked. Both states accept the
        // same words, yet redirecting either into the other changes the
        // language, and the check says so.
        let d = dra(vec![0, 1, 0, 1], vec![1]);
        let r = reduce(&d);
        assert_eq!(r.n_states, 2);
        assert!(equivalent(&r, &d));
    }
}
