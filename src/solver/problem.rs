//! What every solver does first: check the input and compute the initial
//! bounds (sound MDP values, QMDP, FIB, blind policies).
//!
//! Checking here, once, is what lets the solvers index without bounds
//! worries: a malformed model is a [`SolverError`], never a panic.

use std::sync::Arc;

use super::run::Clock;

use super::lower::{self, LowerBound};
use super::rounding::Magnitudes;
use super::settle;
use super::upper;
use super::{SolverConfig, SolverError, StateBounds};
use crate::model::Pomdp;

/// A checked problem with its initial bounds.
pub(crate) struct Prepared {
    /// The model solved: the one given, with its settled states revealed
    /// ([`super::settle`]; same states and values).
    pub pomdp: Arc<Pomdp>,
    /// The number of observations of the model given (the solved one may
    /// have one more, `settled`, that the policy never sees).
    pub observations: usize,
    pub config: SolverConfig,
    pub mags: Magnitudes,
    /// When the solver was created, and its deadline ([`Clock`]).
    pub clock: Clock,
    /// Sound state values: `corners[s] ≥ V*(e_s)`.
    pub corners: Vec<f64>,
    /// QMDP action values `Q[a][s]` from the state values.
    pub qmdp: Vec<Vec<f64>>,
    /// FIB action values (equal to `qmdp` when FIB was not asked for).
    pub fib: Vec<Vec<f64>>,
    /// The blind-policy vectors.
    pub lower: LowerBound,
}

/// How much initialisation to do.
#[derive(Clone, Copy, Debug)]
pub(crate) struct InitConfig {
    /// Whether to iterate FIB (else QMDP is the initial upper bound).
    pub fib: bool,
}

fn malformed(what: String) -> SolverError {
    SolverError::Malformed { what }
}

/// Checks array shapes, the discount, rewards and the state bounds.
pub(crate) fn check(
    pomdp: &Pomdp,
    bounds: &StateBounds,
    config: &SolverConfig,
) -> Result<(), SolverError> {
    let (n, n_a, n_o) = (pomdp.n_states(), pomdp.n_actions(), pomdp.n_observations());
    let g = pomdp.discount;
    if !(g > 0.0 && g <= 1.0) {
        return Err(SolverError::BadDiscount { discount: g });
    }
    if config.precision.is_nan() || config.precision < 0.0 || config.precision.is_infinite() {
        return Err(SolverError::BadPrecision {
            precision: config.precision,
        });
    }
    if let Some(t) = config.timeout {
        if t.is_nan() || t < 0.0 {
            return Err(SolverError::BadTimeout { timeout: t });
        }
    }
    if config.precision == 0.0 && config.timeout.is_none() && config.max_backups.is_none() {
        return Err(SolverError::ZeroPrecisionNeedsTimeout);
    }
    if n == 0 || n_a == 0 || n_o == 0 {
        return Err(malformed(format!(
            "{n} states, {n_a} actions, {n_o} observations (each must be at least 1)"
        )));
    }
    if pomdp.transitions.len() != n_a
        || pomdp.observation_probs.len() != n_a
        || pomdp.rewards.len() != n_a
    {
        return Err(malformed(format!(
            "{n_a} actions but {} transition, {} observation and {} reward tables",
            pomdp.transitions.len(),
            pomdp.observation_probs.len(),
            pomdp.rewards.len()
        )));
    }
    for a in 0..n_a {
        let (t, o) = (&pomdp.transitions[a], &pomdp.observation_probs[a]);
        if t.n_rows() != n || t.n_cols() != n {
            return Err(malformed(format!(
                "transitions of action {a} are {}×{}, expected {n}×{n}",
                t.n_rows(),
                t.n_cols()
            )));
        }
        if o.n_rows() != n || o.n_cols() != n_o {
            return Err(malformed(format!(
                "observations of action {a} are {}×{}, expected {n}×{n_o}",
                o.n_rows(),
                o.n_cols()
            )));
        }
        for (s, row) in t.rows().enumerate() {
            if row.cols.iter().any(|&c| c as usize >= n)
                || row.vals.iter().any(|&v| !(v >= 0.0 && v.is_finite()))
            {
                return Err(malformed(format!(
                    "transition row of state {s}, action {a} has a bad entry"
                )));
            }
        }
        for (s, row) in o.rows().enumerate() {
            if row.cols.iter().any(|&c| c as usize >= n_o)
                || row.vals.iter().any(|&v| !(v >= 0.0 && v.is_finite()))
            {
                return Err(malformed(format!(
                    "observation row of state {s}, action {a} has a bad entry"
                )));
            }
        }
        if pomdp.rewards[a].len() != n {
            return Err(malformed(format!(
                "rewards of action {a} have {} entries, expected {n}",
                pomdp.rewards[a].len()
            )));
        }
        for (s, &r) in pomdp.rewards[a].iter().enumerate() {
            if !r.is_finite() {
                return Err(malformed(format!("reward of state {s}, action {a} is {r}")));
            }
            if g == 1.0 && r < 0.0 {
                return Err(SolverError::NegativeReward {
                    state: s,
                    action: a,
                    reward: r,
                });
            }
        }
    }
    let mass: f64 = pomdp.initial.iter().map(|e| e.1).sum();
    if pomdp.initial.is_empty()
        || pomdp
            .initial
            .iter()
            .any(|&(s, p)| s as usize >= n || !(p > 0.0 && p.is_finite()))
        || pomdp.initial.windows(2).any(|w| w[0].0 >= w[1].0)
        || (mass - 1.0).abs() > 1e-6
    {
        return Err(malformed(format!(
            "the initial belief is not a sorted distribution over the states (sum {mass})"
        )));
    }
    for (which, v) in [("upper", &bounds.upper), ("lower", &bounds.lower)] {
        if let Some(v) = v {
            if v.len() != n {
                return Err(SolverError::BoundsLength {
                    which,
                    given: v.len(),
                    states: n,
                });
            }
            if let Some(s) = v.iter().position(|x| !x.is_finite()) {
                return Err(SolverError::BadBound {
                    state: s,
                    reason: format!("{which} bound {} is not finite", v[s]),
                });
            }
        }
    }
    if g == 1.0 {
        let up = bounds.upper.as_ref().ok_or(SolverError::MissingUpper)?;
        if let Some(s) = up.iter().position(|&x| x < 0.0) {
            return Err(SolverError::BadBound {
                state: s,
                reason: format!(
                    "upper bound {} is below 0, the least value at discount 1",
                    up[s]
                ),
            });
        }
    }
    if let (Some(u), Some(l)) = (&bounds.upper, &bounds.lower) {
        if let Some(s) = (0..n).find(|&s| l[s] > u[s]) {
            return Err(SolverError::BadBound {
                state: s,
                reason: format!("lower bound {} exceeds upper bound {}", l[s], u[s]),
            });
        }
    }
    Ok(())
}

/// The tolerance to which initial bounds and plans are iterated: a
/// thousandth of the precision, but never looser than 1e-7 (they are the
/// values every new belief starts from, and at `--precision 1e-3` a 1e-6
/// start cost `gridworld:10` its target). Work caps bound the cost.
pub(crate) fn init_tolerance(precision: f64) -> f64 {
    (precision.min(1e-4) * 1e-3).max(1e-12)
}

/// Checks the input and computes the initial bounds.
pub(crate) fn prepare(
    pomdp: Arc<Pomdp>,
    bounds: StateBounds,
    config: SolverConfig,
    init: InitConfig,
) -> Result<Prepared, SolverError> {
    let clock = Clock::start(config.timeout);
    check(&pomdp, &bounds, &config)?;
    let observations = pomdp.n_observations();
    let revealed = config
        .reveal_settled
        .then(|| settle::reveal(&pomdp))
        .flatten();
    let pomdp = revealed.map_or(pomdp, Arc::new);
    // Initialisation is capped by work, never by the clock, so that it
    // computes the same bounds on every machine (see `super::run`).
    let caps = WorkCaps::of(&pomdp);
    let mut mags = Magnitudes::of(&pomdp);
    let g = pomdp.discount;
    let tol = init_tolerance(config.precision);
    let mut corners = if g < 1.0 {
        let scale = (mags.reward / (1.0 - g)).max(1.0);
        let vi_tol = (config.precision * 1e-2 * (1.0 - g)).max(1e-13 * scale);
        upper::mdp_values(&pomdp, &mags, vi_tol, caps.mdp_sweeps)
    } else {
        bounds
            .upper
            .clone()
            .expect("checked: discount 1 has upper bounds")
    };
    if g < 1.0 {
        if let Some(u) = &bounds.upper {
            for (c, &x) in corners.iter_mut().zip(u) {
                *c = c.min(x);
            }
        }
    }
    mags.value = mags
        .value
        .max(corners.iter().fold(0.0f64, |m, x| m.max(x.abs())));
    let qmdp = upper::qmdp(&pomdp, &mags, &corners);
    let fib = if init.fib {
        upper::fib(&pomdp, &mags, qmdp.clone(), tol, caps.fib_sweeps)
    } else {
        qmdp.clone()
    };
    for (s, c) in corners.iter_mut().enumerate() {
        let best = fib.iter().map(|q| q[s]).fold(f64::NEG_INFINITY, f64::max);
        *c = c.min(best);
    }
    let layout = Arc::new(lower::Layout::of(&pomdp));
    let lower = lower::blind(&pomdp, &mags, tol, caps.blind_sweeps).with_layout(layout);
    let qmax = fib
        .iter()
        .chain(&qmdp)
        .flatten()
        .fold(0.0f64, |m, x| m.max(x.abs()));
    let amax = lower.vectors().iter().fold(0.0f64, |m, v| m.max(v.amax));
    let floor = if g < 1.0 {
        let min_r = pomdp
            .rewards
            .iter()
            .flatten()
            .fold(0.0f64, |m, &r| m.min(r));
        min_r.abs() / (1.0 - g)
    } else {
        0.0
    };
    mags.value = mags.value.max(qmax).max(amax).max(floor);
    Ok(Prepared {
        pomdp,
        observations,
        config,
        mags,
        clock,
        corners,
        qmdp,
        fib,
        lower,
    })
}

/// Iteration caps of the initial bounds, from the model's size: about
/// 2·10⁹ elementary operations per bound at most, whatever the machine.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) struct WorkCaps {
    /// MDP value iteration sweeps (γ < 1).
    pub mdp_sweeps: usize,
    /// FIB sweeps.
    pub fib_sweeps: usize,
    /// Blind-policy sweeps.
    pub blind_sweeps: usize,
    /// Sweeps of the discount-1 guidance.
    pub guide_sweeps: usize,
}

impl WorkCaps {
    /// The caps for `pomdp`.
    pub fn of(pomdp: &Pomdp) -> WorkCaps {
        const WORK: f64 = 2e9;
        let nnz_t: usize = pomdp.transitions.iter().map(|t| t.nnz()).sum();
        let mut fib_work = 0usize;
        for (t, o) in pomdp.transitions.iter().zip(&pomdp.observation_probs) {
            for row in t.rows() {
                for (s2, _) in row.iter() {
                    fib_work += o.row(s2 as usize).len() * pomdp.n_actions();
                }
            }
        }
        let cap = |work: usize, most: usize| -> usize {
            ((WORK / work.max(1) as f64) as usize).clamp(10, most)
        };
        WorkCaps {
            mdp_sweeps: cap(nnz_t, 100_000),
            fib_sweeps: cap(fib_work, 1000),
            blind_sweeps: cap(nnz_t, 100_000),
            guide_sweeps: cap(nnz_t, 20_000),
        }
    }
}
