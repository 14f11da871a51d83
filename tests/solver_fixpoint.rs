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

/// A retry loop through a belief that floating point cannot store exactly
/// (refuel-06 in miniature). `go` from the start `S` (state 0) reaches `A`
/// (0.7) or `B` (0.3); `mix` sends `A` to `C` (0.6) or `D` (0.4) and `B` to
/// `C` (0.2) or `D` (0.8), so the belief is (0.48, 0.52) over `C, D`,
/// unseen; `back` returns to `S` from anywhere. At `C, D`: `left` wins at `C`,
/// and at `D` returns to `S` or fails, half each; `right` the mirror image.
/// Rewardless loops `S → AB → CD → S` make an end component, so backups from
/// above stay at the fully observable value 1. The best policy retries
/// with `right`: `V = 0.52 + 0.24 V`, so `V = 0.52 / 0.76`.
fn retry(pa: f64, p1: f64, p2: f64) -> Pomdp {
    // States: S 0, A 1, B 2, C 3, D 4, done 5, fail 6.
    let (s, a, b, c, d, done, fail) = (0u32, 1u32, 2u32, 3u32, 4u32, 5u32, 6u32);
    let n = 7;
    let row = |act: usize, x: u32| -> Vec<(u32, f64)> {
        if x == done || x == fail {
            return vec![(x, 1.0)];
        }
        match (act, x) {
            (0, x) if x == s => vec![(a, pa), (b, 1.0 - pa)],
            (1, x) if x == a => vec![(c, p1), (d, 1.0 - p1)],
            (1, x) if x == b => vec![(c, p2), (d, 1.0 - p2)],
            (2, _) => vec![(s, 1.0)],
            (3, x) if x == c => vec![(done, 1.0)],
            (3, x) if x == d => vec![(s, 0.5), (fail, 0.5)],
            (4, x) if x == d => vec![(done, 1.0)],
            (4, x) if x == c => vec![(s, 0.5), (fail, 0.5)],
            _ => vec![(x, 1.0)],
        }
    };
    let transitions = (0..5)
        .map(|act| SparseMatrix::from_rows(n, (0..n as u32).map(|x| row(act, x))))
        .collect();
    // Observations: 0 at S, 1 elsewhere (A..D unseen), 2 at the end.
    let obs = SparseMatrix::from_rows(
        3,
        (0..n as u32).map(|x| match x {
            0 => vec![(0, 1.0)],
            5 | 6 => vec![(2, 1.0)],
            _ => vec![(1, 1.0)],
        }),
    );
    let mut rewards = vec![vec![0.0; n]; 5];
    rewards[3][c as usize] = 1.0;
    rewards[4][d as usize] = 1.0;
    Pomdp {
        states: ["S", "A", "B", "C", "D", "done", "fail"]
            .map(String::from)
            .to_vec(),
        actions: ["go", "mix", "back", "left", "right"]
            .map(String::from)
            .to_vec(),
        observations: ["start", "unseen", "end"].map(String::from).to_vec(),
        discount: 1.0,
        transitions,
        observation_probs: vec![obs; 5],
        rewards,
        initial: vec![(0, 1.0)],
        ..Pomdp::default()
    }
}

#[test]
fn a_loop_through_an_inexact_belief_that_returns_to_a_known_one_is_solved() {
    for (pa, p1, p2) in [
        (0.7, 0.6, 0.2),
        (0.9, 0.35, 0.65),
        (0.6, 0.55, 0.15),
        (0.7, 0.3, 0.1),
    ] {
        let pomdp = Arc::new(retry(pa, p1, p2));
        let mut upper = vec![1.0; 7];
        upper[5] = 0.0;
        upper[6] = 0.0;
        let bounds = StateBounds {
            upper: Some(upper),
            lower: None,
        };
        let p = solver::solve(SolverKind::Sarsop, pomdp, bounds, config(200_000))
            .unwrap()
            .progress;
        let (c, d) = (
            pa * p1 + (1.0 - pa) * p2,
            pa * (1.0 - p1) + (1.0 - pa) * (1.0 - p2),
        );
        let truth = (c / (1.0 - d / 2.0)).max(d / (1.0 - c / 2.0));
        eprintln!("{pa} {p1} {p2}: {p:?} truth {truth}");
        assert!(p.lower <= truth + 1e-9 && truth <= p.upper + 1e-9, "{p:?}");
        assert_eq!(p.stop, Some(StopReason::Converged), "{p:?}");
        assert!(p.upper - p.lower <= 1e-6, "{p:?}");
    }
}

/// The ring of [`ring`] with a non-dyadic hidden bit, (0.1, 0.9) as stored
/// in floating point, and a clock that says nothing: after every action
/// `tick` is seen with 0.37 and `tock` with 0.63, whatever the state. Each
/// posterior points the same way as its parent, but its exact weights are
/// the parent's times 0.37 or 0.63: 53 more bits a step, so along a ring of
/// 40 positions the exact beliefs outgrow any fixed size long before the
/// loop closes. They used to fall back to the stored floating-point belief
/// there, which is a unit or so off in the last place, so the loop through
/// it was not exact and the bound stuck at 1 (this test, before the
/// exact weights had their common factor taken out). The true value is
/// 0.9, the mass on bit 1: nothing ever reveals the bit.
fn ticking_ring(len: u32) -> Pomdp {
    let mut pomdp = ring(len);
    let n = pomdp.n_states();
    let obs = SparseMatrix::from_rows(2, (0..n).map(|_| vec![(0, 0.37), (1, 0.63)]));
    pomdp.observations = vec!["tick".into(), "tock".into()];
    pomdp.observation_probs = vec![obs; 4];
    pomdp.initial = vec![(0, 0.1), (1, 0.9)];
    pomdp
}

#[test]
fn a_loop_of_non_dyadic_beliefs_whose_weights_grow_closes_at_its_value() {
    let pomdp = Arc::new(ticking_ring(40));
    let p = solver::solve(
        SolverKind::Sarsop,
        pomdp.clone(),
        bounds(&pomdp),
        config(100_000),
    )
    .unwrap()
    .progress;
    let value = pomdp.initial[1].1;
    assert!(p.lower <= value && p.upper >= value - 1e-12, "{p:?}");
    assert_eq!(p.stop, Some(StopReason::Converged), "{p:?}");
    assert!(p.upper - value <= 1e-6, "{p:?}");
}
