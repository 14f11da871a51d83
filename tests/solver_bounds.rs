//! Solver bounds on models built in code, whose values are known
//! independently: Tiger (γ = 0.95), a two-door guessing problem at γ = 1
//! (value from a dynamic programme over the count difference), a fully
//! observable grid (value = MDP value iteration), a problem with no path to
//! success and one already satisfied.

mod common;

use common::tiger;

use std::sync::Arc;
use std::time::Duration;

use pomcheck::model::{Pomdp, SparseMatrix};
use pomcheck::solver::{
    self, Progress, SolverConfig, SolverError, SolverKind, StateBounds, StopReason,
};

/// The prize is behind the left (state 0) or right (1) door. Listening
/// hears the right side with probability `acc` but sets off an alarm (fail)
/// with probability `alarm`; opening the prize door reaches success (2),
/// which pays 1 and moves to done (3); the other door fails (4).
fn doors(acc: f64, alarm: f64) -> Pomdp {
    let n = 5;
    let (success, done, fail) = (2u32, 3u32, 4u32);
    let absorbing = |s: u32| -> Vec<(u32, f64)> {
        match s {
            2 => vec![(done, 1.0)],
            3 => vec![(done, 1.0)],
            _ => vec![(fail, 1.0)],
        }
    };
    let listen = SparseMatrix::from_rows(
        n,
        (0..n as u32).map(|s| {
            if s < 2 {
                let mut row = vec![(s, 1.0 - alarm)];
                if alarm > 0.0 {
                    row.push((fail, alarm));
                }
                row
            } else {
                absorbing(s)
            }
        }),
    );
    let open = |good: u32| {
        SparseMatrix::from_rows(
            n,
            (0..n as u32).map(move |s| {
                if s == good {
                    vec![(success, 1.0)]
                } else if s < 2 {
                    vec![(fail, 1.0)]
                } else {
                    absorbing(s)
                }
            }),
        )
    };
    let hear = SparseMatrix::from_rows(
        3,
        (0..n as u32).map(|s| match s {
            0 => vec![(0, acc), (1, 1.0 - acc)],
            1 => vec![(0, 1.0 - acc), (1, acc)],
            _ => vec![(2, 1.0)],
        }),
    );
    let blank = SparseMatrix::from_rows(3, (0..n).map(|_| vec![(2, 1.0)]));
    let reward: Vec<f64> = (0..n).map(|s| if s == 2 { 1.0 } else { 0.0 }).collect();
    Pomdp {
        states: ["left", "right", "success", "done", "fail"]
            .map(String::from)
            .to_vec(),
        actions: ["listen", "open-left", "open-right"]
            .map(String::from)
            .to_vec(),
        observations: ["hear-left", "hear-right", "none"]
            .map(String::from)
            .to_vec(),
        discount: 1.0,
        transitions: vec![listen, open(0), open(1)],
        observation_probs: vec![hear, blank.clone(), blank],
        rewards: vec![reward.clone(), reward.clone(), reward],
        initial: vec![(0, 0.5), (1, 0.5)],
        ..Pomdp::default()
    }
}

/// The doors' exact value: a dynamic programme over `d` = (#hear-left −
/// #hear-right), which determines the belief; independent of the solver.
fn doors_value(acc: f64, alarm: f64) -> f64 {
    let big = 80i64;
    let p_left = |d: i64| {
        let r = ((1.0 - acc) / acc).powi(d.unsigned_abs() as i32);
        if d >= 0 {
            1.0 / (1.0 + r)
        } else {
            r / (1.0 + r)
        }
    };
    let open = |d: i64| p_left(d).max(1.0 - p_left(d));
    let idx = |d: i64| (d + big) as usize;
    let mut v = vec![0.0f64; (2 * big + 1) as usize];
    for _ in 0..20_000 {
        let mut next = v.clone();
        for d in -big + 1..big {
            let pl = p_left(d);
            let hl = pl * acc + (1.0 - pl) * (1.0 - acc);
            let listen = (1.0 - alarm) * (hl * v[idx(d + 1)] + (1.0 - hl) * v[idx(d - 1)]);
            next[idx(d)] = open(d).max(listen);
        }
        next[0] = open(-big);
        next[idx(big)] = open(big);
        v = next;
    }
    v[idx(0)]
}

/// A 3×3 grid, fully observable (observation = next state): moves succeed
/// with probability 0.8, slip sideways with 0.1 each, and break down (fail)
/// with probability 0.05 on top; the goal is the far corner, a pit fails.
fn grid() -> (Pomdp, Vec<f64>) {
    let w = 3i32;
    let cells = (w * w) as u32;
    let (success, done, fail) = (cells, cells + 1, cells + 2);
    let n = (cells + 3) as usize;
    let goal = (w * w - 1) as u32;
    let pit = 4u32; // the centre
    let dirs = [(0, -1), (0, 1), (1, 0), (-1, 0)];
    let step = |s: u32, d: (i32, i32)| -> u32 {
        let (x, y) = ((s as i32) % w, (s as i32) / w);
        let (nx, ny) = (x + d.0, y + d.1);
        if nx < 0 || ny < 0 || nx >= w || ny >= w {
            s
        } else {
            (ny * w + nx) as u32
        }
    };
    let mut transitions = Vec::new();
    for (k, &d) in dirs.iter().enumerate() {
        let side = [dirs[(k + 2) % 4], dirs[(k + 3) % 4]];
        let rows = (0..n as u32).map(|s| -> Vec<(u32, f64)> {
            if s == goal {
                vec![(success, 1.0)]
            } else if s == pit || s == fail {
                vec![(fail, 1.0)]
            } else if s == success || s == done {
                vec![(done, 1.0)]
            } else {
                let keep = 0.95;
                vec![
                    (step(s, d), 0.8 * keep),
                    (step(s, side[0]), 0.1 * keep),
                    (step(s, side[1]), 0.1 * keep),
                    (fail, 1.0 - keep),
                ]
            }
        });
        transitions.push(SparseMatrix::from_rows(n, rows));
    }
    let observe = SparseMatrix::identity(n);
    let reward: Vec<f64> = (0..n)
        .map(|s| if s as u32 == success { 1.0 } else { 0.0 })
        .collect();
    let pomdp = Pomdp {
        states: (0..n).map(|s| format!("s{s}")).collect(),
        actions: ["n", "s", "e", "w"].map(String::from).to_vec(),
        observations: (0..n).map(|s| format!("o{s}")).collect(),
        discount: 1.0,
        transitions: transitions.clone(),
        observation_probs: vec![observe; 4],
        rewards: vec![reward.clone(); 4],
        initial: vec![(0, 1.0)],
        ..Pomdp::default()
    };
    // Independent MDP value iteration (contraction 0.95 off the absorbing
    // states), run to round-off.
    let mut v = vec![0.0f64; n];
    for _ in 0..5000 {
        v = (0..n)
            .map(|s| {
                (0..4)
                    .map(|a| reward[s] + transitions[a].row(s).dot(&v))
                    .fold(f64::NEG_INFINITY, f64::max)
            })
            .collect();
    }
    (pomdp, v)
}

fn reach_upper(pomdp: &Pomdp, zero: &[u32]) -> StateBounds {
    StateBounds {
        upper: Some(
            (0..pomdp.n_states() as u32)
                .map(|s| if zero.contains(&s) { 0.0 } else { 1.0 })
                .collect(),
        ),
        lower: None,
    }
}

fn config(precision: f64, timeout: f64) -> SolverConfig {
    SolverConfig {
        precision,
        timeout: Some(timeout),
        ..SolverConfig::default()
    }
}

/// Settings that stop on a budget of work, never on the clock: what a test
/// asserting convergence uses, so that it passes on a loaded machine too.
fn budget(precision: f64, max_backups: u64) -> SolverConfig {
    SolverConfig {
        precision,
        max_backups: Some(max_backups),
        ..SolverConfig::default()
    }
}

/// Steps a solver in short slices, checking at every step that the bounds
/// bracket `truth` and only tighten; returns the last progress.
fn run_checked(
    kind: SolverKind,
    pomdp: Pomdp,
    bounds: StateBounds,
    cfg: SolverConfig,
    truth: f64,
    tol: f64,
) -> Progress {
    let mut s = solver::create(kind, Arc::new(pomdp), bounds, cfg).expect("solver builds");
    let mut last = s.progress();
    assert!(
        last.lower <= truth + tol && truth - tol <= last.upper,
        "{kind}: initial {last:?} vs {truth}"
    );
    for _ in 0..100_000 {
        let p = s.step(Duration::from_millis(20));
        assert!(
            p.lower <= truth + tol && truth <= p.upper + tol,
            "{kind}: {p:?} does not bracket {truth}"
        );
        assert!(
            p.lower >= last.lower && p.upper <= last.upper,
            "{kind}: bounds loosened: {last:?} then {p:?}"
        );
        assert!(p.lower <= p.upper);
        last = p;
        if last.stop.is_some() {
            break;
        }
    }
    assert!(last.stop.is_some(), "{kind} never stopped");
    let policy = s.policy();
    assert!(!policy.vectors.is_empty());
    last
}

#[test]
fn tiger_brackets_its_optimum() {
    // The original SARSOP's final bounds at 1e-3: [19.3711, 19.3721].
    let p = run_checked(
        SolverKind::Sarsop,
        tiger(),
        StateBounds::default(),
        budget(1e-2, 200_000),
        19.3716,
        6e-4,
    );
    assert_eq!(p.stop, Some(StopReason::Converged), "{p:?}");
    assert!(p.gap() <= 1e-2);
    assert!(
        p.lower <= 19.3711 + 1e-9 && p.upper >= 19.3721 - 1e-2,
        "{p:?}"
    );
}

#[test]
fn tiger_upper_bounds_are_ordered() {
    let pomdp = tiger();
    let b0 = pomdp.initial.clone();
    // No timeout anywhere: QMDP and FIB are only created (their iterations
    // are then never cut by the clock), SARSOP converges after 533 backups.
    let qmdp = solver::create(
        SolverKind::Qmdp,
        Arc::new(pomdp.clone()),
        StateBounds::default(),
        budget(1e-2, 5_000),
    )
    .unwrap();
    let fib = solver::create(
        SolverKind::Fib,
        Arc::new(pomdp.clone()),
        StateBounds::default(),
        budget(1e-2, 5_000),
    )
    .unwrap();
    let sarsop = solver::solve(
        SolverKind::Sarsop,
        Arc::new(pomdp),
        StateBounds::default(),
        budget(1e-2, 5_000),
    )
    .unwrap();
    let (q, f, s) = (qmdp.upper_at(&b0), fib.upper_at(&b0), sarsop.progress.upper);
    assert!(
        q >= f - 1e-9 && f >= s - 1e-9 && s >= 19.3711,
        "qmdp {q}, fib {f}, sarsop {s}"
    );
    // The textbook figures: QMDP ≈ 0.5·(10 + γ·V) well above FIB's.
    assert!(q > s + 1.0, "qmdp {q} should be loose on Tiger");
}

#[test]
fn doors_at_discount_one_converge_to_the_dp_value() {
    for &(acc, alarm) in &[(0.85, 0.1), (0.7, 0.02)] {
        let truth = doors_value(acc, alarm);
        assert!(truth > 0.5 && truth < 1.0, "{truth}");
        let pomdp = doors(acc, alarm);
        let bounds = reach_upper(&pomdp, &[3, 4]);
        // Converges after 8 (acc 0.85) and 116 (acc 0.7) backups.
        let p = run_checked(
            SolverKind::Sarsop,
            pomdp.clone(),
            bounds.clone(),
            budget(1e-4, 1_000),
            truth,
            1e-9,
        );
        assert_eq!(
            p.stop,
            Some(StopReason::Converged),
            "acc {acc}: {p:?} vs {truth}"
        );
        // QMDP ≥ FIB ≥ SARSOP upper ≥ truth at the initial belief.
        let b0 = pomdp.initial.clone();
        let q = solver::create(
            SolverKind::Qmdp,
            Arc::new(pomdp.clone()),
            bounds.clone(),
            budget(1e-4, 1_000),
        )
        .unwrap();
        let f = solver::create(
            SolverKind::Fib,
            Arc::new(pomdp),
            bounds,
            budget(1e-4, 1_000),
        )
        .unwrap();
        let (q, f) = (q.upper_at(&b0), f.upper_at(&b0));
        assert!(
            q >= f - 1e-12 && f >= p.upper - 1e-12 && p.upper >= truth,
            "{q} {f} {}",
            p.upper
        );
    }
}

#[test]
fn fully_observable_grid_has_the_mdp_value() {
    let (pomdp, v) = grid();
    let truth = v[0];
    assert!(truth > 0.3 && truth < 1.0, "{truth}");
    let bounds = reach_upper(&pomdp, &[10, 11]);
    // Converges after 59 backups.
    let p = run_checked(
        SolverKind::Sarsop,
        pomdp,
        bounds,
        budget(1e-6, 1_000),
        truth,
        1e-9,
    );
    assert_eq!(p.stop, Some(StopReason::Converged), "{p:?} vs {truth}");
}

#[test]
fn no_path_to_success_is_zero_at_once() {
    // Both doors fail: the product's MDP values are 0 outside success/done.
    let mut pomdp = doors(0.85, 0.1);
    let fail_both = SparseMatrix::from_rows(
        5,
        (0..5u32).map(|s| match s {
            0 | 1 | 4 => vec![(4, 1.0)],
            _ => vec![(3, 1.0)],
        }),
    );
    pomdp.transitions[1] = fail_both.clone();
    pomdp.transitions[2] = fail_both;
    let bounds = StateBounds {
        upper: Some(vec![0.0, 0.0, 1.0, 0.0, 0.0]),
        lower: None,
    };
    for kind in [
        SolverKind::Sarsop,
        SolverKind::Qmdp,
        SolverKind::Fib,
        SolverKind::Lovejoy { resolution: 3 },
    ] {
        let p = run_checked(
            kind,
            pomdp.clone(),
            bounds.clone(),
            budget(1e-6, 100_000),
            0.0,
            1e-12,
        );
        assert_eq!(p.stop, Some(StopReason::Converged), "{kind}: {p:?}");
        assert!(p.upper <= 1e-9 && p.lower <= 0.0, "{kind}: {p:?}");
    }
}

#[test]
fn already_satisfied_is_one() {
    let mut pomdp = doors(0.85, 0.1);
    pomdp.initial = vec![(2, 1.0)];
    let bounds = reach_upper(&pomdp, &[3, 4]);
    // Each converges at once (0 backups).
    for kind in [SolverKind::Sarsop, SolverKind::Fib, SolverKind::Pbvi] {
        let p = run_checked(
            kind,
            pomdp.clone(),
            bounds.clone(),
            budget(1e-6, 1_000),
            1.0,
            1e-12,
        );
        assert_eq!(p.stop, Some(StopReason::Converged), "{kind}: {p:?}");
        assert!(p.lower >= 1.0 - 1e-9, "{kind}: {p:?}");
    }
}

#[test]
fn other_solvers_bracket_known_values() {
    let truth = doors_value(0.85, 0.1);
    let pomdp = doors(0.85, 0.1);
    let bounds = reach_upper(&pomdp, &[3, 4]);
    // Each stalls by itself (after at most 3,808 backups, PBVI on Tiger);
    // the budget only guarantees an end without reading the clock.
    for kind in [
        SolverKind::Lovejoy { resolution: 4 },
        SolverKind::Pbvi,
        SolverKind::Qmdp,
    ] {
        run_checked(
            kind,
            pomdp.clone(),
            bounds.clone(),
            budget(1e-6, 50_000),
            truth,
            1e-12,
        );
    }
    for kind in [
        SolverKind::Lovejoy { resolution: 8 },
        SolverKind::Pbvi,
        SolverKind::Fib,
    ] {
        run_checked(
            kind,
            tiger(),
            StateBounds::default(),
            budget(1e-3, 50_000),
            19.3716,
            6e-4,
        );
    }
}

#[test]
fn bad_input_is_an_error_or_an_honest_answer() {
    let create = |p: Pomdp, b: StateBounds, c: SolverConfig| {
        solver::create(SolverKind::Sarsop, Arc::new(p), b, c).err()
    };
    // Precision 0 without a timeout would never stop.
    let c = SolverConfig {
        precision: 0.0,
        ..SolverConfig::default()
    };
    assert_eq!(
        create(tiger(), StateBounds::default(), c),
        Some(SolverError::ZeroPrecisionNeedsTimeout)
    );
    // Discount above 1.
    let mut bad = tiger();
    bad.discount = 1.5;
    assert_eq!(
        create(bad, StateBounds::default(), SolverConfig::default()),
        Some(SolverError::BadDiscount { discount: 1.5 })
    );
    // Discount 1 without upper bounds, or with a negative reward.
    let d = doors(0.85, 0.1);
    assert_eq!(
        create(d.clone(), StateBounds::default(), SolverConfig::default()),
        Some(SolverError::MissingUpper)
    );
    let mut neg = d.clone();
    neg.rewards[0][0] = -1.0;
    assert!(matches!(
        create(neg, reach_upper(&d, &[]), SolverConfig::default()),
        Some(SolverError::NegativeReward {
            state: 0,
            action: 0,
            ..
        })
    ));
    // Wrong bound lengths and shapes.
    let short = StateBounds {
        upper: Some(vec![1.0]),
        lower: None,
    };
    assert!(matches!(
        create(d.clone(), short, SolverConfig::default()),
        Some(SolverError::BoundsLength { .. })
    ));
    let mut broken = tiger();
    broken.rewards.pop();
    assert!(matches!(
        create(broken, StateBounds::default(), SolverConfig::default()),
        Some(SolverError::Malformed { .. })
    ));
    // Too large a grid is refused.
    let c = SolverConfig {
        max_grid_points: 3,
        ..SolverConfig::default()
    };
    assert!(matches!(
        solver::create(
            SolverKind::Lovejoy { resolution: 8 },
            Arc::new(tiger()),
            StateBounds::default(),
            c
        )
        .err(),
        Some(SolverError::GridTooLarge { .. })
    ));
    // Timeout 0: the initial bounds, at once, still valid.
    let p = run_checked(
        SolverKind::Sarsop,
        tiger(),
        StateBounds::default(),
        config(1e-3, 0.0),
        19.3716,
        6e-4,
    );
    assert_eq!(p.stop, Some(StopReason::Timeout));
    assert_eq!(p.backups, 0, "{p:?}");
    // Precision 0 with a backup budget runs to the budget.
    let p = run_checked(
        SolverKind::Sarsop,
        tiger(),
        StateBounds::default(),
        budget(0.0, 20_000),
        19.3716,
        6e-4,
    );
    // It either runs to the budget or stops when rounding margins are all
    // that is left of the gap (about 2e-9 on Tiger: margin / (1 − γ)).
    assert!(
        matches!(p.stop, Some(StopReason::MaxBackups | StopReason::Stalled)),
        "{p:?}"
    );
    assert!(p.gap() < 1e-8, "{p:?}");
}

#[test]
fn stop_is_honoured() {
    let mut s = solver::create(
        SolverKind::Sarsop,
        Arc::new(tiger()),
        StateBounds::default(),
        config(0.0, 60.0),
    )
    .unwrap();
    s.stop();
    let p = s.step(Duration::from_secs(10));
    assert_eq!(p.stop, Some(StopReason::Stopped));
    assert_eq!(p.backups, 0, "a stopped solver does no work: {p:?}");
}

#[test]
fn a_zero_budget_step_does_one_unit_of_work() {
    // The clock is read only between units of work (SARSOP trials, and at
    // discount 1 first the chunks of the memoryless plan's evaluation), so
    // a step with no budget does exactly one: it advances, and never stops
    // by itself before its budget says so.
    let (pomdp, _) = grid();
    let bounds = reach_upper(&pomdp, &[10, 11]);
    for (p, b) in [(tiger(), StateBounds::default()), (pomdp, bounds)] {
        let mut s =
            solver::create(SolverKind::Sarsop, Arc::new(p), b, budget(0.0, 1_000_000)).unwrap();
        let mut first = 0;
        while s.progress().backups == 0 {
            let p = s.step(Duration::ZERO);
            assert!(p.stop.is_none(), "{p:?}");
            first += 1;
            assert!(first < 100, "the evaluation's chunks end: {p:?}");
        }
        let mut last = s.progress().backups;
        for _ in 0..5 {
            let p = s.step(Duration::ZERO);
            assert!(p.backups > last && p.stop.is_none(), "{p:?}");
            last = p.backups;
        }
    }
}

#[test]
fn a_memory_budget_reached_stops_with_sound_bounds() {
    // A budget below what the solver holds at once: it prunes, then stops
    // with the reason `memory` and the bounds it has, which still bracket
    // the value (checked at every step by `run_checked`), and no panic.
    let (acc, alarm) = (0.7, 0.02);
    let truth = doors_value(acc, alarm);
    let pomdp = doors(acc, alarm);
    let bounds = reach_upper(&pomdp, &[3, 4]);
    let cfg = SolverConfig {
        memory: Some(1),
        ..budget(1e-4, 1_000)
    };
    let p = run_checked(SolverKind::Sarsop, pomdp, bounds, cfg, truth, 1e-9);
    assert_eq!(p.stop, Some(StopReason::Memory), "{p:?}");
}
