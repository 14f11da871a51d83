//! Lovejoy's grid bound on models whose values are known exactly: a fully
//! observable grid (every reachable belief is a vertex, so the grid bound is
//! the MDP value), door problems whose reachable beliefs lie on the grid at
//! resolution `m` (so the grid bound is the exact POMDP value, computed here
//! by enumerating the reachable beliefs), refinement where it must hold,
//! soundness against SARSOP's certified lower bounds on Tiger and random
//! models at γ = 1 and γ < 1, and the timeout during grid construction.

mod common;

use common::tiger;

use std::collections::HashMap;
use std::sync::Arc;
use std::time::Duration;

use pomcheck::model::load::load_model;
use pomcheck::model::{Pomdp, SparseMatrix};
use pomcheck::pipeline;
use pomcheck::product::ProductConfig;
use pomcheck::solver::lovejoy::Lovejoy;
use pomcheck::solver::{self, Solver, SolverConfig, SolverError, SolverKind, StateBounds};
use pomcheck::solver::{Progress, StopReason};
use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};

/// Settings that stop on a budget of backups, never on the clock (no
/// timeout): what a test asserting an outcome uses, so that it is the same
/// on a loaded machine.
fn budget(precision: f64, max_backups: u64) -> SolverConfig {
    SolverConfig {
        precision,
        max_backups: Some(max_backups),
        ..SolverConfig::default()
    }
}

/// The backup budget of [`lovejoy`] (see there).
const LOVEJOY_BUDGET: u64 = 1_000_000;

/// Runs Lovejoy at resolution `m` to its end (it stalls or converges by
/// itself) and returns it with its last progress, checking that the bounds
/// only tighten. No clock: the budget of 1,000,000 backups is about ten
/// times the most any run here needs (95,910, the 6,394-point grid of
/// `sweeps_longer_than_a_step_still_complete`; 69,647 for Tiger at m = 256).
fn lovejoy(pomdp: &Pomdp, bounds: &StateBounds, m: u32) -> (Lovejoy, Progress) {
    let mut s = Lovejoy::new(
        Arc::new(pomdp.clone()),
        bounds.clone(),
        budget(1e-12, LOVEJOY_BUDGET),
        m,
    )
    .expect("grid builds");
    let mut last = s.progress();
    loop {
        let p = s.step(Duration::from_millis(50));
        assert!(
            p.upper <= last.upper && p.lower >= last.lower,
            "{last:?} then {p:?}"
        );
        last = p;
        if last.stop.is_some() {
            break;
        }
    }
    assert!(
        matches!(last.stop, Some(StopReason::Stalled | StopReason::Converged)),
        "m {m}: {last:?}"
    );
    (s, last)
}

/// The optimal value at `b0` by enumeration: breadth-first over the beliefs
/// reachable from `b0` (a dense Bayes update written here, independent of
/// the solver's), then value iteration from 0 on that finite belief MDP,
/// which converges from below to the optimal value (rewards ≥ 0). Panics if
/// more than `cap` beliefs are reachable.
fn enumerated_value(pomdp: &Pomdp, cap: usize) -> f64 {
    let n = pomdp.n_states();
    let key = |b: &[f64]| -> Vec<i64> { b.iter().map(|p| (p * 1e9).round() as i64).collect() };
    let mut b0 = vec![0.0; n];
    for &(s, p) in &pomdp.initial {
        b0[s as usize] = p;
    }
    let mut beliefs = vec![b0.clone()];
    let mut index: HashMap<Vec<i64>, usize> = HashMap::from([(key(&b0), 0)]);
    // Per belief and action: reward and (probability, successor) pairs.
    type Action = (f64, Vec<(f64, usize)>);
    let mut edges: Vec<Vec<Action>> = Vec::new();
    let mut next = 0;
    while next < beliefs.len() {
        let b = beliefs[next].clone();
        let mut rows = Vec::new();
        for a in 0..pomdp.n_actions() {
            let reward: f64 = (0..n).map(|s| b[s] * pomdp.rewards[a][s]).sum();
            let mut joint = vec![vec![0.0; n]; pomdp.n_observations()];
            for (s, &bs) in b.iter().enumerate() {
                for (s2, p) in pomdp.transitions[a].row(s).iter() {
                    for (o, q) in pomdp.observation_probs[a].row(s2 as usize).iter() {
                        joint[o as usize][s2 as usize] += bs * p * q;
                    }
                }
            }
            let mut out = Vec::new();
            for j in joint {
                let po: f64 = j.iter().sum();
                if po <= 0.0 {
                    continue;
                }
                let post: Vec<f64> = j.iter().map(|x| x / po).collect();
                let k = key(&post);
                let id = match index.get(&k) {
                    Some(&id) => id,
                    None => {
                        assert!(beliefs.len() < cap, "more than {cap} reachable beliefs");
                        index.insert(k, beliefs.len());
                        beliefs.push(post);
                        beliefs.len() - 1
                    }
                };
                out.push((po, id));
            }
            rows.push((reward, out));
        }
        edges.push(rows);
        next += 1;
    }
    let mut v = vec![0.0f64; beliefs.len()];
    for _ in 0..100_000 {
        let mut change = 0.0f64;
        for i in 0..beliefs.len() {
            let x = edges[i]
                .iter()
                .map(|(r, out)| {
                    r + pomdp.discount * out.iter().map(|&(p, j)| p * v[j]).sum::<f64>()
                })
                .fold(f64::NEG_INFINITY, f64::max);
            change = change.max((x - v[i]).abs());
            v[i] = x;
        }
        if change < 1e-15 {
            break;
        }
    }
    v[0]
}

/// Upper bounds for a reachability model: 1, except 0 on `zero`.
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

/// Two doors, the prize behind left (0) or right (1) with probability 1/2
/// each. `listen` sets off an alarm (fail, 4) with probability `alarm` and
/// otherwise shows the prize with probability `q`, else nothing; opening
/// the prize door reaches success (2, reward 1, then done 3), the other
/// door fails. Every reachable belief has entries in {0, 1/2, 1}.
fn peek2(alarm: f64, q: f64, discount: f64) -> Pomdp {
    let n = 5;
    let (success, done, fail) = (2u32, 3u32, 4u32);
    let after = |s: u32| -> Vec<(u32, f64)> {
        match s {
            2 | 3 => vec![(done, 1.0)],
            _ => vec![(fail, 1.0)],
        }
    };
    let listen = SparseMatrix::from_rows(
        n,
        (0..n as u32).map(|s| {
            if s < 2 {
                vec![(s, 1.0 - alarm), (fail, alarm)]
            } else {
                after(s)
            }
        }),
    );
    let open = |good: u32| {
        SparseMatrix::from_rows(
            n,
            (0..n as u32).map(move |s| match s {
                _ if s == good => vec![(success, 1.0)],
                0 | 1 => vec![(fail, 1.0)],
                _ => after(s),
            }),
        )
    };
    // Observations: 0 shows left, 1 shows right, 2 nothing, 3 the alarm.
    let see = SparseMatrix::from_rows(
        4,
        (0..n as u32).map(|s| match s {
            0 => vec![(0, q), (2, 1.0 - q)],
            1 => vec![(1, q), (2, 1.0 - q)],
            4 => vec![(3, 1.0)],
            _ => vec![(2, 1.0)],
        }),
    );
    let blank = SparseMatrix::from_rows(4, (0..n).map(|_| vec![(2, 1.0)]));
    let reward: Vec<f64> = (0..n).map(|s| if s == 2 { 1.0 } else { 0.0 }).collect();
    Pomdp {
        states: ["left", "right", "success", "done", "fail"]
            .map(String::from)
            .to_vec(),
        actions: ["listen", "open-left", "open-right"]
            .map(String::from)
            .to_vec(),
        observations: ["left", "right", "nothing", "alarm"]
            .map(String::from)
            .to_vec(),
        discount,
        transitions: vec![listen, open(0), open(1)],
        observation_probs: vec![see, blank.clone(), blank],
        rewards: vec![reward.clone(), reward.clone(), reward],
        initial: vec![(0, 0.5), (1, 0.5)],
        ..Pomdp::default()
    }
}

/// Three doors, the prize uniformly behind one (states 0–2). `peek-k` sets
/// off an alarm (fail, 5) with probability `alarm`, else tells whether the
/// prize is behind door `k`; `open-k` reaches success (3, reward 1, then
/// done 4) or fails. Reachable beliefs have entries in {0, 1/3, 1/2, 2/3, 1}:
/// all on the grid at m = 6, not at m = 3.
fn doors3(alarm: f64, discount: f64) -> Pomdp {
    let n = 6;
    let (success, done, fail) = (3u32, 4u32, 5u32);
    let after = |s: u32| -> Vec<(u32, f64)> {
        match s {
            3 | 4 => vec![(done, 1.0)],
            _ => vec![(fail, 1.0)],
        }
    };
    let mut transitions = Vec::new();
    let mut observations = Vec::new();
    // Observations: 0 here, 1 not here, 2 nothing.
    for k in 0..3u32 {
        transitions.push(SparseMatrix::from_rows(
            n,
            (0..n as u32).map(move |s| match s {
                _ if s == k => vec![(success, 1.0)],
                0..=2 => vec![(fail, 1.0)],
                _ => after(s),
            }),
        ));
        observations.push(SparseMatrix::from_rows(3, (0..n).map(|_| vec![(2, 1.0)])));
    }
    for k in 0..3u32 {
        transitions.push(SparseMatrix::from_rows(
            n,
            (0..n as u32).map(|s| {
                if s < 3 {
                    vec![(s, 1.0 - alarm), (fail, alarm)]
                } else {
                    after(s)
                }
            }),
        ));
        observations.push(SparseMatrix::from_rows(
            3,
            (0..n as u32).map(move |s| match s {
                _ if s == k => vec![(0, 1.0)],
                0..=2 => vec![(1, 1.0)],
                _ => vec![(2, 1.0)],
            }),
        ));
    }
    let reward: Vec<f64> = (0..n).map(|s| if s == 3 { 1.0 } else { 0.0 }).collect();
    Pomdp {
        states: (0..n).map(|s| format!("s{s}")).collect(),
        actions: ["open-0", "open-1", "open-2", "peek-0", "peek-1", "peek-2"]
            .map(String::from)
            .to_vec(),
        observations: ["here", "not-here", "nothing"].map(String::from).to_vec(),
        discount,
        transitions,
        observation_probs: observations,
        rewards: vec![reward; 6],
        initial: vec![(0, 1.0 / 3.0), (1, 1.0 / 3.0), (2, 1.0 / 3.0)],
        ..Pomdp::default()
    }
}

/// A 3×3 grid observed exactly (observation = next state): moves succeed
/// with probability 0.8 and slip sideways with 0.1 each, and break down
/// (fail) with probability 0.05 on top; the far corner succeeds, the centre
/// fails. `b0` is split between two cells.
fn observable_grid(discount: f64) -> Pomdp {
    let w = 3i32;
    let cells = (w * w) as u32;
    let (success, done, fail) = (cells, cells + 1, cells + 2);
    let n = (cells + 3) as usize;
    let (goal, pit) = (cells - 1, 4u32);
    let dirs = [(0, -1), (0, 1), (1, 0), (-1, 0)];
    let step = |s: u32, d: (i32, i32)| -> u32 {
        let (x, y) = ((s as i32) % w + d.0, (s as i32) / w + d.1);
        if x < 0 || y < 0 || x >= w || y >= w {
            s
        } else {
            (y * w + x) as u32
        }
    };
    let transitions = (0..4)
        .map(|k| {
            let d = dirs[k];
            let side = [dirs[(k + 2) % 4], dirs[(k + 3) % 4]];
            SparseMatrix::from_rows(
                n,
                (0..n as u32).map(|s| -> Vec<(u32, f64)> {
                    if s == goal {
                        vec![(success, 1.0)]
                    } else if s == pit || s == fail {
                        vec![(fail, 1.0)]
                    } else if s == success || s == done {
                        vec![(done, 1.0)]
                    } else {
                        vec![
                            (step(s, d), 0.8 * 0.95),
                            (step(s, side[0]), 0.1 * 0.95),
                            (step(s, side[1]), 0.1 * 0.95),
                            (fail, 0.05),
                        ]
                    }
                }),
            )
        })
        .collect();
    let reward: Vec<f64> = (0..n)
        .map(|s| if s as u32 == success { 1.0 } else { 0.0 })
        .collect();
    Pomdp {
        states: (0..n).map(|s| format!("s{s}")).collect(),
        actions: ["n", "s", "e", "w"].map(String::from).to_vec(),
        observations: (0..n).map(|s| format!("o{s}")).collect(),
        discount,
        transitions,
        observation_probs: vec![SparseMatrix::identity(n); 4],
        rewards: vec![reward; 4],
        initial: vec![(1, 0.5), (3, 0.5)],
        ..Pomdp::default()
    }
}

/// FIB's bound at `b0`, its iterations not cut by any clock.
fn fib_at_b0(pomdp: &Pomdp, bounds: &StateBounds) -> f64 {
    let f = solver::create(
        SolverKind::Fib,
        Arc::new(pomdp.clone()),
        bounds.clone(),
        budget(1e-12, LOVEJOY_BUDGET),
    )
    .unwrap();
    f.upper_at(&pomdp.initial)
}

#[test]
fn fully_observable_grid_gives_the_mdp_value_at_every_resolution() {
    for discount in [1.0, 0.9] {
        let pomdp = observable_grid(discount);
        let truth = enumerated_value(&pomdp, 100);
        assert!(truth > 0.3 && truth < 1.0, "{truth}");
        let bounds = reach_upper(&pomdp, &[10, 11]);
        for m in [1, 2, 3, 5] {
            let (s, p) = lovejoy(&pomdp, &bounds, m);
            assert!(
                p.upper >= truth && p.upper <= truth + 1e-9,
                "γ {discount} m {m}: {p:?} vs {truth}"
            );
            // The backup at b0 reads the grid at the successors, which are
            // vertices: it alone must give the value.
            let parts = s.parts();
            assert!(
                (parts.backup - truth).abs() <= 1e-9,
                "γ {discount} m {m}: {parts:?} vs {truth}"
            );
            assert!(p.lower <= truth);
        }
    }
}

#[test]
fn peek_doors_on_the_grid_give_the_exact_value() {
    let (alarm, q) = (0.1f64, 0.3f64);
    let by_hand = ((1.0 - alarm) * q / (1.0 - (1.0 - alarm) * (1.0 - q))).max(0.5);
    let pomdp = peek2(alarm, q, 1.0);
    let truth = enumerated_value(&pomdp, 100);
    assert!((truth - by_hand).abs() < 1e-12, "{truth} vs {by_hand}");
    let bounds = reach_upper(&pomdp, &[3, 4]);
    let fib = fib_at_b0(&pomdp, &bounds);
    // FIB is loose here (it acts as if the door were known after `nothing`).
    assert!(fib > truth + 0.1, "fib {fib} vs {truth}");
    // m = 1: b0 is not a grid point, the bound is FIB's 0.9 (a backup of the
    // corner interpolation).
    let (_, p1) = lovejoy(&pomdp, &bounds, 1);
    assert!(p1.upper >= truth + 0.1, "{p1:?}");
    for m in [2, 4, 6] {
        let (s, p) = lovejoy(&pomdp, &bounds, m);
        assert!(
            p.upper >= truth && p.upper <= truth + 1e-9,
            "m {m}: {p:?} vs {truth} (fib {fib})"
        );
        assert!(s.complete() && s.parts().improved > 0);
        // b0 is a grid point: the interpolated bound there is its value.
        let at = s.upper_at(&pomdp.initial);
        assert!(
            at >= truth && at <= truth + 1e-9,
            "m {m}: upper_at {at} vs {truth}"
        );
        // Refinement: the grid at 2m contains the grid at m, and here both
        // are exact; the coarse m = 1 grid is above.
        assert!(p.upper <= p1.upper);
    }
}

#[test]
fn three_doors_need_sixths() {
    for discount in [1.0, 0.95] {
        let pomdp = doors3(0.1, discount);
        let truth = enumerated_value(&pomdp, 200);
        if discount == 1.0 {
            // Peek: 0.9 · (1/3 + 2/3 · 0.9), the half beliefs peek once more.
            assert!((truth - 0.84).abs() < 1e-12, "{truth}");
        }
        let bounds = reach_upper(&pomdp, &[4, 5]);
        let fib = fib_at_b0(&pomdp, &bounds);
        assert!(fib > truth + 0.05, "γ {discount}: fib {fib} vs {truth}");
        let (s6, p6) = lovejoy(&pomdp, &bounds, 6);
        assert!(
            p6.upper >= truth && p6.upper <= truth + 1e-9,
            "γ {discount} m 6: {p6:?} vs {truth}"
        );
        assert!(s6.complete());
        for m in [1, 2, 3, 4, 5] {
            let (_, p) = lovejoy(&pomdp, &bounds, m);
            assert!(p.upper >= truth, "γ {discount} m {m}: {p:?} vs {truth}");
            assert!(p.lower <= truth, "γ {discount} m {m}: {p:?} vs {truth}");
            if m == 3 || m == 2 || m == 1 {
                // The grid at 6 contains the grids at 1, 2 and 3 and is
                // exact (up to its rounding margins, which grow with m).
                assert!(p6.upper <= p.upper + 1e-9, "m {m}: {p:?} vs m 6: {p6:?}");
            }
        }
    }
}

#[test]
fn tiger_grid_bounds_stay_above_sarsop_and_approach_it() {
    let pomdp = tiger();
    let bounds = StateBounds::default();
    // Converges after 608 backups.
    let sarsop = solver::solve(
        SolverKind::Sarsop,
        Arc::new(pomdp.clone()),
        bounds.clone(),
        budget(1e-3, 10_000),
    )
    .unwrap()
    .progress;
    assert_eq!(sarsop.stop, Some(StopReason::Converged), "{sarsop:?}");
    let mut last = f64::INFINITY;
    for m in [1, 2, 4, 8, 16, 32, 64, 128, 256] {
        let (_, p) = lovejoy(&pomdp, &bounds, m);
        assert!(p.upper >= sarsop.lower, "m {m}: {p:?} vs sarsop {sarsop:?}");
        assert!(p.lower <= sarsop.upper);
        last = p.upper;
    }
    // A fine grid on a one-dimensional belief space is nearly exact.
    assert!(
        last <= sarsop.upper + 0.01,
        "m 256: {last} vs sarsop {sarsop:?}"
    );
}

/// A random POMDP with `n` states: at γ = 1 a reachability model (state
/// `n − 2` succeeds, reward 1, then `n − 1` is absorbing), else random
/// rewards in [0, 1].
fn random_pomdp(rng: &mut StdRng, n: usize, n_a: usize, n_o: usize, discount: f64) -> Pomdp {
    let reach = discount == 1.0;
    let (success, done) = (n as u32 - 2, n as u32 - 1);
    let row = |rng: &mut StdRng, width: usize| -> Vec<(u32, f64)> {
        let mut w: Vec<f64> = (0..width)
            .map(|_| rng.random_range(0.0..1.0f64).powi(3))
            .collect();
        let t: f64 = w.iter().sum::<f64>().max(1e-9);
        w.iter_mut().for_each(|x| *x /= t);
        w.iter()
            .enumerate()
            .filter(|e| *e.1 > 0.0)
            .map(|(i, &x)| (i as u32, x))
            .collect()
    };
    let mut transitions = Vec::new();
    let mut observations = Vec::new();
    for _ in 0..n_a {
        transitions.push(SparseMatrix::from_rows(
            n,
            (0..n as u32)
                .map(|s| {
                    if reach && s >= success {
                        vec![(done, 1.0)]
                    } else if reach {
                        row(rng, n - 1)
                    } else {
                        row(rng, n)
                    }
                })
                .collect::<Vec<_>>(),
        ));
        observations.push(SparseMatrix::from_rows(
            n_o,
            (0..n).map(|_| row(rng, n_o)).collect::<Vec<_>>(),
        ));
    }
    let rewards = (0..n_a)
        .map(|_| {
            (0..n)
                .map(|s| {
                    if reach {
                        if s as u32 == success {
                            1.0
                        } else {
                            0.0
                        }
                    } else {
                        rng.random_range(0.0..1.0)
                    }
                })
                .collect()
        })
        .collect();
    let initial = row(rng, if reach { n - 2 } else { n });
    Pomdp {
        states: (0..n).map(|s| format!("s{s}")).collect(),
        actions: (0..n_a).map(|a| format!("a{a}")).collect(),
        observations: (0..n_o).map(|o| format!("o{o}")).collect(),
        discount,
        transitions,
        observation_probs: observations,
        rewards,
        initial,
        ..Pomdp::default()
    }
}

#[test]
fn random_models_grid_bounds_stay_above_sarsop() {
    let mut rng = StdRng::seed_from_u64(11);
    for trial in 0..8 {
        let discount = if trial % 2 == 0 { 1.0 } else { 0.9 };
        let pomdp = random_pomdp(&mut rng, 5, 2, 2, discount);
        let n = pomdp.n_states() as u32;
        let bounds = if discount == 1.0 {
            reach_upper(&pomdp, &[n - 1])
        } else {
            StateBounds::default()
        };
        // Converges after at most 24,204 backups (trial 3).
        let sarsop = solver::solve(
            SolverKind::Sarsop,
            Arc::new(pomdp.clone()),
            bounds.clone(),
            budget(1e-4, 250_000),
        )
        .unwrap()
        .progress;
        for m in 1..=6 {
            let (_, p) = lovejoy(&pomdp, &bounds, m);
            assert!(
                p.upper >= sarsop.lower && p.lower <= sarsop.upper,
                "trial {trial} γ {discount} m {m}: {p:?} vs sarsop {sarsop:?}"
            );
        }
    }
}

#[test]
fn construction_honours_the_timeout_and_the_cap() {
    let m = load_model("gridworld:3").unwrap();
    let prepared = pipeline::prepare(&m, "!C U A & !C U B", &ProductConfig::default()).unwrap();
    let problem = &prepared.problem;
    let bounds = StateBounds {
        upper: Some(problem.state_upper.clone()),
        lower: Some(problem.state_lower.clone()),
    };
    let pomdp = Arc::new(problem.pomdp.clone());
    let timeout = 0.5;
    let cfg = SolverConfig {
        precision: 1e-9,
        timeout: Some(timeout),
        max_grid_points: 100_000_000,
        ..SolverConfig::default()
    };
    let start = std::time::Instant::now();
    let mut s = Lovejoy::new(pomdp.clone(), bounds.clone(), cfg, 8).expect("builds a partial grid");
    let p = s.step(Duration::from_millis(100));
    let took = start.elapsed().as_secs_f64();
    // Generous: the construction checks the clock every 256 points, and the
    // machine may be loaded; what matters is that it stops, soundly.
    assert!(took < timeout + 10.0, "construction took {took} s");
    assert!(
        !s.complete(),
        "the full grid at m = 8 cannot be built in {timeout} s"
    );
    assert_eq!(p.stop, Some(StopReason::Timeout), "{p:?}");
    let fib = fib_at_b0(&problem.pomdp, &bounds);
    assert!(p.upper <= fib && p.lower <= p.upper, "{p:?} vs fib {fib}");
    let cap = SolverConfig {
        max_grid_points: 1000,
        ..SolverConfig::default()
    };
    assert!(matches!(
        Lovejoy::new(pomdp, bounds, cap, 3),
        Err(SolverError::GridTooLarge {
            resolution: 3,
            limit: 1000
        })
    ));
}

#[test]
fn sweeps_longer_than_a_step_still_complete() {
    let m = load_model("gridworld:3").unwrap();
    let prepared = pipeline::prepare(&m, "!C U A & !C U B", &ProductConfig::default()).unwrap();
    let problem = &prepared.problem;
    let bounds = StateBounds {
        upper: Some(problem.state_upper.clone()),
        lower: Some(problem.state_lower.clone()),
    };
    let (whole, p_whole) = lovejoy(&problem.pomdp, &bounds, 3);
    assert_eq!(p_whole.stop, Some(StopReason::Stalled));
    // Steps of 200 µs cut every sweep of the 6394 points many times over:
    // each must resume where the last one stopped.
    let mut s = Lovejoy::new(
        Arc::new(problem.pomdp.clone()),
        bounds,
        budget(1e-12, LOVEJOY_BUDGET),
        3,
    )
    .unwrap();
    let p = loop {
        let p = s.step(Duration::from_micros(200));
        if p.stop.is_some() {
            break p;
        }
    };
    assert_eq!(p.stop, Some(StopReason::Stalled), "{p:?}");
    let (a, b) = (s.parts(), whole.parts());
    assert!(a.sweeps >= 5, "{a:?}");
    assert!(
        (a.backup - b.backup).abs() < 1e-9 && (a.interpolation - b.interpolation).abs() < 1e-9,
        "sliced {a:?} vs whole {b:?}"
    );
}
