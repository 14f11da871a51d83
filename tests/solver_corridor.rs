//! SARSOP at discount 1 with a flat initial upper bound: a corridor whose
//! goal needs many steps east and one observation-dependent action, where
//! the first action (`west`) leaves the initial belief unchanged.
//!
//! This is the shape on which an upper-bound-only search stalls at a lower
//! bound of 0 (every action ties at the ceiling, the first one is a no-op,
//! and the trial may not revisit its own belief). Blind policies are worth 0
//! here, so the lower bound can only come from the search.

use std::sync::Arc;

use pomcheck::model::{Pomdp, SparseMatrix};
use pomcheck::solver::{self, SolverConfig, SolverKind, StateBounds, StopReason};

/// Positions `0..len` times a hidden bit (state `2p + bit`), then `done`
/// (`2 len`) and `fail` (`2 len + 1`). Actions: `west`, `open-0`, `open-1`,
/// `east`. The bit is observed exactly on arriving at position 1; opening
/// door `bit` at the last position pays 1 and ends in `done`, the other
/// door ends in `fail`; opening elsewhere does nothing.
fn corridor(len: u32) -> Pomdp {
    let n = 2 * len as usize + 2;
    let (done, fail) = (2 * len, 2 * len + 1);
    let last = len - 1;
    let row = |a: usize, s: u32| -> Vec<(u32, f64)> {
        if s >= done {
            return vec![(s, 1.0)];
        }
        let (p, bit) = (s / 2, s % 2);
        let to = |q: u32| vec![(2 * q + bit, 1.0)];
        match a {
            0 => to(p.saturating_sub(1)),
            1 | 2 if p == last => {
                if (a as u32 - 1) == bit {
                    vec![(done, 1.0)]
                } else {
                    vec![(fail, 1.0)]
                }
            }
            1 | 2 => to(p),
            _ => to((p + 1).min(last)),
        }
    };
    let transitions = (0..4)
        .map(|a| SparseMatrix::from_rows(n, (0..n as u32).map(|s| row(a, s))))
        .collect();
    let obs = SparseMatrix::from_rows(
        3,
        (0..n as u32).map(|s| {
            if s < done && s / 2 == 1 {
                vec![(1 + s % 2, 1.0)]
            } else {
                vec![(0, 1.0)]
            }
        }),
    );
    let mut rewards = vec![vec![0.0; n]; 4];
    rewards[1][2 * last as usize] = 1.0;
    rewards[2][2 * last as usize + 1] = 1.0;
    Pomdp {
        states: (0..n).map(|s| format!("s{s}")).collect(),
        actions: ["west", "open-0", "open-1", "east"]
            .map(String::from)
            .to_vec(),
        observations: ["none", "bit-0", "bit-1"].map(String::from).to_vec(),
        discount: 1.0,
        transitions,
        observation_probs: vec![obs; 4],
        rewards,
        initial: vec![(0, 0.5), (1, 0.5)],
        ..Pomdp::default()
    }
}

#[test]
fn flat_upper_bound_and_a_no_op_first_action_still_converge() {
    let len = 24;
    let pomdp = corridor(len);
    let n = pomdp.n_states();
    // Sound and flat: 1 everywhere but the two absorbing states.
    let mut upper = vec![1.0; n];
    upper[n - 2] = 0.0;
    upper[n - 1] = 0.0;
    let bounds = StateBounds {
        upper: Some(upper),
        lower: None,
    };
    let config = SolverConfig {
        precision: 1e-3,
        max_backups: Some(1_000_000),
        ..SolverConfig::default()
    };
    // Blind policies are worth 0 at b0: the search must find the plan.
    let fib = solver::create(
        SolverKind::Fib,
        Arc::new(pomdp.clone()),
        bounds.clone(),
        config.clone(),
    )
    .unwrap();
    assert!(fib.lower_at(&pomdp.initial) <= 1e-12);
    let sol = solver::solve(SolverKind::Sarsop, Arc::new(pomdp), bounds, config).unwrap();
    let p = sol.progress;
    // The optimum is 1 (walk east, read the bit at position 1, open its
    // door), so a converged run has lower ≥ 1 − 1e-3.
    assert_eq!(p.stop, Some(StopReason::Converged), "{p:?}");
    assert!(
        p.lower >= 1.0 - 1e-3 - 1e-12 && p.upper >= 1.0 - 1e-12,
        "{p:?}"
    );
}
