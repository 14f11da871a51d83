//! The certified fixpoint upper bound at discount 1 on a belief MDP with end
//! components: a ring of positions over a hidden bit, where moving on and
//! waiting loop through the same beliefs forever and only a guess ends the
//! run. The true value is exactly 1/2 (nothing ever reveals the bit), while
//! every backup from above keeps the initial bound 1: the `wait` and `next`
//! loops give `U(b) = U(b)`.

use std::sync::Arc;

use pomcheck::model::{Pomdp, SparseMatrix};
use pomcheck::solver::{self, SolverConfig, SolverKind, StateBounds, StopReason};

/// Positions `0..len` on a ring times a hidden bit (state `2p + bit`), then
/// `done` (`2 len`) and `fail` (`2 len + 1`). Actions: `wait`, `next` (one
/// position on), `guess-0`, `guess-1` (pays 1 and ends in `done` when the
/// guess is the bit, else ends in `fail`). One observation: nothing is seen.
/// Every probability is 1, so each belief update is exact.
fn ring(len: u32) -> Pomdp {
    let n = 2 * len as usize + 2;
    let (done, fail) = (2 * len, 2 * len + 1);
    let row = |a: usize, s: u32| -> Vec<(u32, f64)> {
        if s >= done {
            return vec![(s, 1.0)];
        }
        let (p, bit) = (s / 2, s % 2);
        match a {
            0 => vec![(s, 1.0)],
            1 => vec![(2 * ((p + 1) % len) + bit, 1.0)],
            _ if (a as u32 - 2) == bit => vec![(done, 1.0)],
            _ => vec![(fail, 1.0)],
        }
    };
    let transitions = (0..4)
        .map(|a| SparseMatrix::from_rows(n, (0..n as u32).map(|s| row(a, s))))
        .collect();
    let obs = SparseMatrix::from_rows(1, (0..n).map(|_| vec![(0, 1.0)]));
    let mut rewards = vec![vec![0.0; n]; 4];
    for p in 0..len as usize {
        rewards[2][2 * p] = 1.0;
        rewards[3][2 * p + 1] = 1.0;
    }
    Pomdp {
        states: (0..n).map(|s| format!("s{s}")).collect(),
        actions: ["wait", "next", "guess-0", "guess-1"]
            .map(String::from)
            .to_vec(),
        observations: vec!["none".into()],
        discount: 1.0,
        transitions,
        observation_probs: vec![obs; 4],
        rewards,
        initial: vec![(0, 0.5), (1, 0.5)],
        ..Pomdp::default()
    }
}

/// The fully observable values: 1 where the bit is still to be guessed.
fn bounds(pomdp: &Pomdp) -> StateBounds {
    let n = pomdp.n_states();
    let mut upper = vec![1.0; n];
    upper[n - 2] = 0.0;
    upper[n - 1] = 0.0;
    StateBounds {
        upper: Some(upper),
        lower: None,
    }
}

fn config(max_backups: u64) -> SolverConfig {
    SolverConfig {
        precision: 1e-6,
        max_backups: Some(max_backups),
        ..SolverConfig::default()
    }
}

#[test]
fn the_fixpoint_leaves_the_end_component_that_backups_cannot() {
    let pomdp = Arc::new(ring(3));
    // Plain bounds stay at 1 on the loop: FIB (a fixpoint of backups from
    // above) and SARSOP after its first trial, before any fixpoint pass.
    let fib = solver::create(SolverKind::Fib, pomdp.clone(), bounds(&pomdp), config(1)).unwrap();
    let stuck = fib.upper_at(&pomdp.initial);
    assert!(stuck >= 1.0 - 1e-12, "FIB {stuck}");
    let first = solver::solve(SolverKind::Sarsop, pomdp.clone(), bounds(&pomdp), config(1))
        .unwrap()
        .progress;
    assert_eq!(first.stop, Some(StopReason::MaxBackups), "{first:?}");
    assert!(first.upper >= 1.0 - 1e-12, "{first:?}");
    // With the fixpoint pass: below the stuck value, above the truth 1/2.
    let sol = solver::solve(
        SolverKind::Sarsop,
        pomdp.clone(),
        bounds(&pomdp),
        config(100_000),
    )
    .unwrap();
    let p = sol.progress;
    assert_eq!(p.stop, Some(StopReason::Converged), "{p:?}");
    assert!(p.upper < stuck - 0.4, "{p:?}");
    assert!(p.upper >= 0.5 && p.lower <= 0.5, "{p:?}");
    assert!(p.upper - 0.5 <= 1e-6, "{p:?}");
}

#[test]
fn a_merged_loop_that_is_not_exact_is_not_collapsed() {
    // Waiting now moves a hidden 2^-60 of the mass from bit 0 to bit 1 each
    // step (the row (1, 2^-60), normalised): the stored belief does not
    // change in floating point, yet the true one drifts to bit 1, and after enough waiting guessing 1 is
    // right almost surely (value 1). The loop is not exact, so no fixpoint
    // may treat it as one: the bound stays sound (near 1).
    let mut pomdp = ring(1);
    let drift = 2f64.powi(-60);
    pomdp.transitions[0] = SparseMatrix::from_rows(
        4,
        vec![
            vec![(0, 1.0 - drift), (1, drift)],
            vec![(1, 1.0)],
            vec![(2, 1.0)],
            vec![(3, 1.0)],
        ],
    );
    let pomdp = Arc::new(pomdp);
    let p = solver::solve(
        SolverKind::Sarsop,
        pomdp.clone(),
        bounds(&pomdp),
        config(20_000),
    )
    .unwrap()
    .progress;
    assert!(p.upper >= 1.0 - 1e-9, "{p:?}");
}
