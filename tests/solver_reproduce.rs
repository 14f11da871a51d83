//! Runs that reproduce: the same problem, settings and seed give the same
//! bounds, policy and number of backups however the work is sliced (one big
//! step, the CLI's 250 ms steps, the browser's 1 ms then 40 ms slices, a
//! slice per unit of work) and whatever the machine's speed. A work budget
//! (`max_backups`) stops every variant at the same point.

mod common;

use common::reachability_problem as problem;

use std::sync::Arc;
use std::time::Duration;

use pomcheck::model::load::load_model;
use pomcheck::pipeline;
use pomcheck::solver::{self, AlphaPolicy, Progress, SolverConfig, SolverKind, StateBounds};

/// Steps a solver with the slice budgets `slices` (cycled) until it stops.
fn run(
    kind: SolverKind,
    pomdp: &Arc<pomcheck::model::Pomdp>,
    bounds: &StateBounds,
    config: &SolverConfig,
    slices: &[Duration],
) -> (Progress, AlphaPolicy, usize) {
    let mut s = solver::create(kind, pomdp.clone(), bounds.clone(), config.clone()).unwrap();
    let mut steps = 0;
    loop {
        let p = s.step(slices[steps % slices.len()]);
        steps += 1;
        if p.stop.is_some() {
            return (p, s.policy(), steps);
        }
    }
}

/// Everything but the elapsed time.
fn key(p: &Progress) -> (f64, f64, usize, usize, u64, Option<solver::StopReason>) {
    (
        p.lower,
        p.upper,
        p.alpha_vectors,
        p.belief_points,
        p.backups,
        p.stop,
    )
}

fn assert_same_run(kind: SolverKind, spec: &str, formula: &str, max_backups: u64) {
    let (pomdp, bounds) = problem(spec, formula);
    let config = SolverConfig {
        precision: 1e-9,
        max_backups: Some(max_backups),
        seed: 7,
        ..SolverConfig::default()
    };
    let ms = Duration::from_millis;
    let whole = run(kind, &pomdp, &bounds, &config, &[Duration::from_secs(3600)]);
    let page = run(kind, &pomdp, &bounds, &config, &[ms(1), ms(40)]);
    let tiny = run(kind, &pomdp, &bounds, &config, &[Duration::ZERO]);
    let cli = run(kind, &pomdp, &bounds, &config, &[ms(250)]);
    assert_eq!(
        whole.0.stop,
        Some(solver::StopReason::MaxBackups),
        "{:?}",
        whole.0
    );
    assert!(
        tiny.2 > 2,
        "zero-length slices still end at unit boundaries: {} steps",
        tiny.2
    );
    for other in [&page, &tiny, &cli] {
        assert_eq!(key(&whole.0), key(&other.0), "{spec}");
        assert_eq!(whole.1, other.1, "{spec}: the same policy");
    }
}

#[test]
fn sarsop_runs_do_not_depend_on_slicing() {
    assert_same_run(SolverKind::Sarsop, "gridworld:3", "!C U A & !C U B", 3000);
    assert_same_run(SolverKind::Sarsop, "drone:5", "!det U b", 4000);
}

#[test]
fn pbvi_and_lovejoy_runs_do_not_depend_on_slicing() {
    assert_same_run(SolverKind::Pbvi, "gridworld:3", "!C U A & !C U B", 300);
    assert_same_run(
        SolverKind::Lovejoy { resolution: 2 },
        "gridworld:3",
        "!C U A & !C U B",
        2000,
    );
}

#[test]
fn a_backup_budget_through_the_pipeline_is_reproducible() {
    let model = load_model("gridworld:3").unwrap();
    let config = pipeline::CheckConfig {
        precision: 0.0,
        max_backups: Some(2000),
        ..pipeline::CheckConfig::default()
    };
    let a = pipeline::check(&model, "!C U A & !C U B", &config).unwrap();
    let b = pipeline::check(&model, "!C U A & !C U B", &config).unwrap();
    assert_eq!(a.stop, "max-backups");
    assert_eq!((a.lower, a.upper, a.backups), (b.lower, b.upper, b.backups));
    assert!(a.backups >= 2000 && a.lower <= a.upper);
}

/// Creating SARSOP at discount 1 is short: the memoryless plan's evaluation
/// (3 s on `gridworld:10` at precision 1e-9 when it ran inside `create`)
/// goes on over the first units of work, so a deadline or a stop cuts it
/// like any other unit. On `gridworld:10` its chain has too many pairs for
/// the direct solve, so the sweeps take several units; on `gridworld:6` one
/// direct solve, whose family is in the set before any trial.
#[test]
fn the_memoryless_plan_is_evaluated_in_units_of_work() {
    let config = SolverConfig {
        precision: 1e-9,
        seed: 7,
        ..SolverConfig::default()
    };
    let create = |spec| {
        let (pomdp, bounds) = problem(spec, "!C U A & !C U B");
        solver::create(SolverKind::Sarsop, pomdp, bounds, config.clone()).unwrap()
    };
    let mut s = create("gridworld:10");
    let mut units = 0;
    loop {
        let p = s.step(Duration::ZERO);
        units += 1;
        assert!(p.stop.is_none(), "{p:?}");
        if p.backups > 0 {
            break;
        }
    }
    assert!(units > 2, "{units} units before the first backup");
    let mut s = create("gridworld:6");
    let created = s.progress();
    let first = s.step(Duration::ZERO);
    assert_eq!(first.backups, 0, "the first unit is the evaluation");
    assert!(
        first.alpha_vectors > created.alpha_vectors,
        "{created:?} then {first:?}"
    );
}
