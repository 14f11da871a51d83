//! Trials from the corner beliefs (SARSOP at discount 1). Every sawtooth
//! term starts from the corner values `c(s) ≥ V*(e_s)`; on the 3×3 grid
//! world no belief the search from `b0` reaches comes near a corner (every
//! observation is noisy), so without trials rooted at the corners they stay
//! at the initial MDP and FIB values. After a work budget the upper bound at
//! the loose corners must have fallen, and stay above the certified lower
//! bound there.

mod common;

use std::time::Duration;

use pomcheck::solver::{self, SolverConfig, SolverKind};

#[test]
fn corner_trials_lower_the_corner_values_and_stay_certified() {
    let (pomdp, bounds) = common::reachability_problem("gridworld:3", "!C U A & !C U B");
    let config = SolverConfig {
        precision: 1e-4,
        max_backups: Some(10_000),
        ..SolverConfig::default()
    };
    let fresh = solver::create(
        SolverKind::Sarsop,
        pomdp.clone(),
        bounds.clone(),
        config.clone(),
    )
    .unwrap();
    let mut run = solver::create(SolverKind::Sarsop, pomdp.clone(), bounds, config).unwrap();
    let progress = loop {
        let p = run.step(Duration::from_secs(3600));
        if p.stop.is_some() {
            break p;
        }
    };
    assert!(progress.lower <= progress.upper, "{progress:?}");
    let mut lowered = 0;
    let mut loose = 0;
    for s in 0..pomdp.n_states() as u32 {
        let e = [(s, 1.0)];
        let (before, after, lower) = (fresh.upper_at(&e), run.upper_at(&e), run.lower_at(&e));
        assert!(
            lower <= after && after <= before,
            "state {s}: lower {lower}, upper {after} (initially {before})"
        );
        if before - lower > 1e-3 {
            loose += 1;
            // Closed by at least a tenth of its initial gap.
            if before - after > 0.1 * (before - lower) {
                lowered += 1;
            }
        }
    }
    assert!(loose >= 10, "only {loose} corners were loose to begin with");
    assert!(
        2 * lowered >= loose,
        "{lowered} of {loose} loose corners were lowered"
    );
}
