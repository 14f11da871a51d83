//! End-to-end checks through `pipeline::check`: known values bracketed, and
//! bad input answered clearly (never a hang or a panic).

use pomcheck::model::load::load_model;
use pomcheck::model::Pomdp;
use pomcheck::pipeline::{check, CheckConfig, PipelineError};
use pomcheck::product::fixtures::fully_observable_gamble;

fn config(precision: f64, timeout: f64) -> CheckConfig {
    CheckConfig {
        precision,
        timeout: Some(timeout),
        ..CheckConfig::default()
    }
}

/// Settings that stop on a budget of backups, never on the clock (no
/// timeout): what a test asserting convergence (or comparing two runs) uses,
/// so that the outcome is the same on a loaded machine. Each budget below is
/// several times the backups the run needs (measured, in its comment).
fn budget(precision: f64, max_backups: u64) -> CheckConfig {
    CheckConfig {
        precision,
        max_backups: Some(max_backups),
        ..CheckConfig::default()
    }
}

#[test]
fn grid_globally_not_c_is_one_over_101() {
    let m = load_model("gridworld:10").unwrap();
    // Converges at once (0 backups).
    let r = check(&m, "G !C", &budget(1e-2, 1_000)).unwrap();
    let v = 1.0 / 101.0;
    assert!(r.lower <= v && v <= r.upper, "[{}, {}]", r.lower, r.upper);
    assert!(r.gap <= 1e-6, "gap {}", r.gap);
    assert!(r.converged);
    assert!(!r.shortcut);
}

#[test]
fn rocksample_globally_not_bad_is_one() {
    let m = load_model("rocksample:4:2").unwrap();
    // Converges at once (0 backups).
    let r = check(&m, "G !bad", &budget(1e-3, 1_000)).unwrap();
    assert!(r.lower >= 1.0 - 1e-9, "lower {}", r.lower);
    assert!(r.upper >= r.lower);
}

#[test]
fn fully_observable_value_is_the_mdp_value() {
    let m = fully_observable_gamble();
    // Converges after 2 backups.
    let r = check(&m, "F goal", &budget(1e-6, 1_000)).unwrap();
    assert!(
        r.lower <= 0.6 + 1e-9 && 0.6 <= r.upper + 1e-9,
        "[{}, {}]",
        r.lower,
        r.upper
    );
    assert!(r.gap <= 1e-6, "gap {}", r.gap);
    assert!((r.mdp_upper - 0.6).abs() < 1e-6);
    assert!(r.shortcut);
}

#[test]
fn grid_phi1_brackets_and_stays_below_the_mdp_value() {
    let m = load_model("gridworld:10").unwrap();
    // Converges to 5e-2 after 130 backups.
    let r = check(&m, "!C U A & !C U B", &budget(5e-2, 1_000)).unwrap();
    // 0.955498 is the fully observable value (domains.md), an upper bound.
    assert!(r.upper <= 0.955498 + 1e-6, "upper {}", r.upper);
    assert!(r.lower <= r.upper && r.lower > 0.0);
    assert!(r.automaton_states > 0 && r.product_states > 0 && r.success_states > 0);
}

/// The gamble fixture with every transition into `goal` redirected to
/// `trap`: `goal` is labelled but unreachable (no path to success).
fn unreachable_goal() -> Pomdp {
    let mut m = fully_observable_gamble();
    for t in &mut m.transitions {
        let rows: Vec<Vec<(u32, f64)>> = (0..t.n_rows())
            .map(|s| {
                let row: Vec<(u32, f64)> = t.row(s).iter().collect();
                if s == 2 {
                    row
                } else {
                    row.into_iter()
                        .map(|(c, p)| (if c == 2 { 3 } else { c }, p))
                        .collect()
                }
            })
            .collect();
        let mut merged = pomcheck::model::SparseMatrix::with_cols(t.n_cols());
        for mut row in rows {
            row.sort_by_key(|e| e.0);
            let mut out: Vec<(u32, f64)> = Vec::new();
            for (c, p) in row {
                match out.last_mut() {
                    Some(last) if last.0 == c => last.1 += p,
                    _ => out.push((c, p)),
                }
            }
            merged.push_row(&mut out);
        }
        *t = merged;
    }
    m
}

#[test]
fn no_path_to_success_is_zero_at_once() {
    let m = unreachable_goal();
    let r = check(&m, "F goal", &budget(1e-3, 1_000)).unwrap();
    assert!(
        r.lower <= 0.0 + 1e-12 && r.upper <= 1e-12,
        "[{}, {}]",
        r.lower,
        r.upper
    );
    assert!(r.converged);
    // "At once" in work, not wall time: the solver does no backup at all.
    assert_eq!(r.backups, 0, "{r:?}");
}

#[test]
fn false_and_true_everywhere() {
    let m = load_model("gridworld:3").unwrap();
    for f in ["false", "F (A & C)", "G false"] {
        // Converges at once (0 backups).
        let r = check(&m, f, &budget(1e-3, 1_000)).unwrap();
        assert!(r.upper <= 1e-12, "{f}: [{}, {}]", r.lower, r.upper);
        assert!(r.converged, "{f}");
    }
    for f in ["true", "G true", "F true", "A | !A"] {
        let r = check(&m, f, &budget(1e-3, 1_000)).unwrap();
        assert!(r.lower >= 1.0 - 1e-9, "{f}: [{}, {}]", r.lower, r.upper);
        assert!(r.converged, "{f}");
    }
}

#[test]
fn zero_precision_needs_a_timeout_and_then_runs_to_it() {
    let m = load_model("gridworld:3").unwrap();
    let no_timeout = CheckConfig {
        precision: 0.0,
        ..CheckConfig::default()
    };
    let e = check(&m, "!C U A & !C U B", &no_timeout).unwrap_err();
    assert!(matches!(e, PipelineError::Solver(_)), "{e}");
    assert!(e.to_string().contains("precision 0 needs a timeout"));
    // With a timeout it runs to the timeout (900 to 1,500 backups in 0.5 s
    // here, depending on the load): whatever the machine, precision 0 is
    // never reached, so the timeout is what stops it.
    let r = check(&m, "!C U A & !C U B", &config(0.0, 0.5)).unwrap();
    assert!(r.lower <= r.upper);
    assert_eq!(r.stop, "timeout", "{r:?}");
    // With a budget of backups instead, it runs to the budget.
    let r = check(&m, "!C U A & !C U B", &budget(0.0, 500)).unwrap();
    assert!(r.lower <= r.upper);
    assert_eq!(r.stop, "max-backups", "{r:?}");
    assert!(r.backups >= 500, "{r:?}");
}

#[test]
fn timeout_zero_gives_sound_bounds_at_once() {
    let m = load_model("gridworld:10").unwrap();
    let r = check(&m, "!C U A & !C U B", &config(1e-3, 0.0)).unwrap();
    assert!(r.lower <= r.upper && r.upper <= 0.955498 + 1e-6);
    assert!(!r.converged);
    assert_eq!(r.backups, 0, "{r:?}");
}

#[test]
fn bad_settings_are_errors() {
    let m = load_model("gridworld:3").unwrap();
    for c in [
        CheckConfig {
            discount: Some(1.5),
            ..config(1e-3, 1.0)
        },
        CheckConfig {
            discount: Some(0.0),
            ..config(1e-3, 1.0)
        },
        config(-1.0, 1.0),
        config(f64::NAN, 1.0),
        config(1e-3, -1.0),
    ] {
        assert!(check(&m, "F A", &c).is_err(), "{c:?}");
    }
    let e = check(&m, "F nowhere", &config(1e-3, 1.0)).unwrap_err();
    assert!(e.to_string().contains("nowhere"), "{e}");
    let e = check(&m, "F (A", &config(1e-3, 1.0)).unwrap_err();
    assert!(matches!(e, PipelineError::Formula { .. }), "{e}");
}

#[test]
fn a_discounted_run_is_below_the_undiscounted_upper_bound() {
    let m = load_model("gridworld:3").unwrap();
    let f = "!C U A & !C U B";
    // Neither run converges to 1e-3 in reasonable time (gaps of about 1e-2
    // after 10 s); a budget of 2,000 backups each makes them the same on
    // every machine (the uppers differ by about 0.14 at any budget).
    let undiscounted = check(&m, f, &budget(1e-3, 2_000)).unwrap();
    let c = CheckConfig {
        discount: Some(0.95),
        ..budget(1e-3, 2_000)
    };
    let discounted = check(&m, f, &c).unwrap();
    assert_eq!(discounted.discount, 0.95);
    assert!(discounted.lower <= undiscounted.upper + 1e-9);
    assert!(discounted.upper <= undiscounted.upper + 1e-9);
}
