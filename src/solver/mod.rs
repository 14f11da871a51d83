//! POMDP solvers with certified bounds: SARSOP, QMDP, FIB and Lovejoy's grid.
//!
//! This is stage 5 of the pipeline: it receives a [`Pomdp`] (a classic
//! discounted reward model, or the product's reachability problem at
//! discount exactly 1) and optional sound per-state bounds, and returns
//! bounds `[lower, upper]` on the optimal value at the initial belief plus a
//! lower-bound policy of α-vectors. Everything printed downstream comes from
//! here, so every bound is sound by construction *and* outward-safe in
//! floating point: see [`lower`] (plans and their rounding error),
//! [`upper`] (monotone backups of sound upper bounds, sawtooth) and
//! [`rounding`] (the error model).
//!
//! **Architecture invariant.** A solver sees a [`Pomdp`] and optional sound
//! state bounds, never an automaton or a formula.
//!
//! **API.** [`create`] builds a solver of a [`SolverKind`] that owns its
//! problem (an [`Arc`]), so a front end (the Web Worker) can keep it alive
//! between [`Solver::step`] calls; each step runs for about its budget and
//! returns a [`Progress`] (plain data). [`solve`] runs one to the end.
//!
//! | solver | upper bound | lower bound | cost per step |
//! |---|---|---|---|
//! | [`sarsop::Sarsop`] | sawtooth over sampled beliefs | α-vector backups | one trial + backups |
//! | [`fixed::Fixed`] (QMDP, FIB) | QMDP / FIB vectors | blind policies | nothing after init |
//! | [`lovejoy::Lovejoy`] | Freudenthal grid VI | blind policies | one sweep |
//!
//! **Discount 1.** The reachability problems have γ = 1, rewards ≥ 0 and
//! values in `[0, 1]`. There the solvers need `bounds.upper` (the product's
//! sound MDP values): an upper bound cannot be obtained by iterating from
//! below. The lower bound starts from 0 (valid because rewards are
//! non-negative), never divides by `1 − γ`, and grows by backups.
//!
//! The rejected alternative, running a discounted solver at γ = 0.999 as the
//! paper's reference code did, gives neither bound for the real problem.

use std::fmt;
use std::str::FromStr;
use std::sync::Arc;
use std::time::Duration;

use crate::model::Pomdp;

pub mod alpha;
pub mod belief;
mod dyadic;
pub mod fixed;
mod fixpoint;
mod frontier;
mod graph_plan;
mod guide;
pub mod lovejoy;
pub mod lower;
mod memoryless;
pub mod policy_xml;
mod problem;
pub mod rounding;
mod run;
pub mod sarsop;
pub mod settle;
pub mod upper;

pub use alpha::{AlphaPolicy, AlphaVector};
pub use belief::{BeliefId, BeliefStore, Splitter};

/// Optional sound bounds on the value of each state (a belief concentrated
/// on it).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct StateBounds {
    /// `upper[s] ≥ V*(e_s)`, for instance the fully observable MDP's optimal
    /// values computed soundly. Required at discount 1.
    pub upper: Option<Vec<f64>>,
    /// `lower[s] ≤ upper[s]`; checked for consistency only. Per-state lower
    /// bounds (the MDP's, say) are *not* lower bounds on a belief's value,
    /// which needs one policy for all states, so they are never used as one.
    pub lower: Option<Vec<f64>>,
}

/// Why a solver stopped.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum StopReason {
    /// `upper − lower ≤ precision` at the initial belief.
    Converged,
    /// The configured timeout was reached.
    Timeout,
    /// The method cannot tighten its bounds any further.
    Stalled,
    /// [`Solver::stop`] was called.
    Stopped,
    /// [`SolverConfig::max_backups`] backups were done (at the first unit
    /// of work that reached it).
    MaxBackups,
    /// The solver's structures reached [`SolverConfig::memory`] (after
    /// dropping what it could); the bounds are those reached so far.
    Memory,
}

impl StopReason {
    /// A lower-case name (`converged`, `timeout`, `stalled`, `stopped`,
    /// `max-backups`, `memory`).
    pub fn name(self) -> &'static str {
        match self {
            StopReason::Converged => "converged",
            StopReason::Timeout => "timeout",
            StopReason::Stalled => "stalled",
            StopReason::Stopped => "stopped",
            StopReason::MaxBackups => "max-backups",
            StopReason::Memory => "memory",
        }
    }
}

/// A snapshot of a solver's state: certified bounds at the initial belief
/// and counters. Bounds only tighten from one snapshot to the next.
#[derive(Clone, Debug, PartialEq)]
pub struct Progress {
    /// A certified lower bound on the optimal value at `b0`.
    pub lower: f64,
    /// A certified upper bound on the optimal value at `b0`.
    pub upper: f64,
    /// The number of α-vectors of the lower-bound policy.
    pub alpha_vectors: usize,
    /// The number of belief points the bounds are built on.
    pub belief_points: usize,
    /// Seconds since the solver was created (initialisation included).
    pub elapsed: f64,
    /// Backups performed so far.
    pub backups: u64,
    /// Why the solver stopped, `None` while it can go on.
    pub stop: Option<StopReason>,
}

impl Progress {
    /// `upper − lower`.
    pub fn gap(&self) -> f64 {
        self.upper - self.lower
    }
}

/// Which solver to run; parsed from `--solver` (`sarsop`, `qmdp`, `fib`,
/// `lovejoy`, `lovejoy:M`, `pbvi`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SolverKind {
    /// SARSOP (Kurniawati, Hsu and Lee, 2008).
    Sarsop,
    /// The QMDP upper bound (Littman, Cassandra and Kaelbling, 1995).
    Qmdp,
    /// The fast informed bound (Hauskrecht, 2000).
    Fib,
    /// Lovejoy's fixed grid (1991) at a resolution.
    Lovejoy {
        /// The grid resolution `m ≥ 1`: belief coordinates are multiples
        /// of `1/m`.
        resolution: u32,
    },
    /// Point-based value iteration (Pineau, Gordon and Thrun, 2003) on the
    /// beliefs reachable in a few steps: lower bound, FIB upper bound.
    Pbvi,
}

impl fmt::Display for SolverKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            SolverKind::Sarsop => write!(f, "sarsop"),
            SolverKind::Qmdp => write!(f, "qmdp"),
            SolverKind::Fib => write!(f, "fib"),
            SolverKind::Lovejoy { resolution } => write!(f, "lovejoy:{resolution}"),
            SolverKind::Pbvi => write!(f, "pbvi"),
        }
    }
}

impl FromStr for SolverKind {
    type Err = SolverError;

    fn from_str(s: &str) -> Result<SolverKind, SolverError> {
        let lower = s.trim().to_ascii_lowercase();
        let unknown = || SolverError::UnknownSolver {
            given: s.to_string(),
        };
        Ok(match lower.as_str() {
            "sarsop" => SolverKind::Sarsop,
            "qmdp" => SolverKind::Qmdp,
            "fib" => SolverKind::Fib,
            "pbvi" => SolverKind::Pbvi,
            "lovejoy" => SolverKind::Lovejoy { resolution: 2 },
            _ => {
                let rest = lower.strip_prefix("lovejoy").ok_or_else(unknown)?;
                let digits = rest.trim_start_matches([':', '=', '-']);
                let resolution: u32 = digits.parse().map_err(|_| unknown())?;
                if resolution == 0 {
                    return Err(SolverError::BadResolution { resolution });
                }
                SolverKind::Lovejoy { resolution }
            }
        })
    }
}

/// Solver settings; [`SolverConfig::default`] documents the defaults.
#[derive(Clone, Debug, PartialEq)]
pub struct SolverConfig {
    /// Stop when `upper − lower ≤ precision` at `b0` (default `1e-3`). Zero
    /// means "run until the timeout or the backup budget", one of which
    /// must then be set.
    pub precision: f64,
    /// Seconds from creation (initialisation included) after which the
    /// solver stops (default none).
    pub timeout: Option<f64>,
    /// Beliefs whose entries agree within this are merged (default `1e-12`).
    pub belief_tolerance: f64,
    /// The largest grid [`lovejoy::Lovejoy`] builds before it refuses
    /// (default 100,000 points; each costs |A| · |O| interpolations).
    pub max_grid_points: usize,
    /// Seed for the solvers' random choices (default 0; SARSOP uses it only at
    /// discount 1, for its exploring trials).
    pub seed: u64,
    /// Stop once this many backups are done (default none): a budget of
    /// work, not time, so a run stopped by it is the same on every machine
    /// (checked between units of work, so the count may overshoot by one
    /// trial's path).
    pub max_backups: Option<u64>,
    /// Whether the solvers give the settled states one observation of their
    /// own (default true): the value is the same, the bounds close faster
    /// ([`settle`]). Off only to measure what it does.
    pub reveal_settled: bool,
    /// Bytes the solver's growing structures may hold (default
    /// [`DEFAULT_MEMORY`]; `None`: no limit). Counted as they grow, by
    /// estimates that are upper bounds (never the process's RSS); the
    /// solver prunes first, then stops with [`StopReason::Memory`] and the
    /// bounds reached so far.
    pub memory: Option<u64>,
}

/// The default of [`SolverConfig::memory`]: 1 GiB in a wasm32 tab (whose
/// whole heap is at most 4 GiB, in practice 2), 4 GiB natively.
pub const DEFAULT_MEMORY: u64 = if cfg!(target_arch = "wasm32") {
    1 << 30
} else {
    4 << 30
};

/// The default of [`SolverConfig::max_grid_points`].
pub const DEFAULT_MAX_GRID_POINTS: usize = 100_000;

impl Default for SolverConfig {
    fn default() -> SolverConfig {
        SolverConfig {
            precision: 1e-3,
            timeout: None,
            belief_tolerance: 1e-12,
            max_grid_points: DEFAULT_MAX_GRID_POINTS,
            seed: 0,
            max_backups: None,
            reveal_settled: true,
            memory: Some(DEFAULT_MEMORY),
        }
    }
}

/// Why a solver could not be created.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum SolverError {
    /// The discount is not in `(0, 1]`.
    #[error("discount {discount} is not in (0, 1]")]
    BadDiscount {
        /// The model's discount.
        discount: f64,
    },
    /// Discount 1 without `bounds.upper`.
    #[error("discount 1 needs sound state upper bounds")]
    MissingUpper,
    /// Discount 1 with a negative reward.
    #[error(
        "discount 1 needs non-negative rewards, but R(state {state}, action {action}) = {reward}"
    )]
    NegativeReward {
        /// The state index.
        state: usize,
        /// The action index.
        action: usize,
        /// The reward.
        reward: f64,
    },
    /// A state-bound vector of the wrong length.
    #[error("state {which} bounds have {given} entries but the model has {states} states")]
    BoundsLength {
        /// `upper` or `lower`.
        which: &'static str,
        /// Entries given.
        given: usize,
        /// `|S|`.
        states: usize,
    },
    /// A state bound that is not finite, or inconsistent.
    #[error("state bound of state {state} is invalid: {reason}")]
    BadBound {
        /// The state index.
        state: usize,
        /// What is wrong.
        reason: String,
    },
    /// A precision that is negative or not a number.
    #[error("precision {precision} is not a non-negative number")]
    BadPrecision {
        /// The precision given.
        precision: f64,
    },
    /// Precision 0 without a timeout or a backup budget would never stop.
    #[error("precision 0 needs a timeout (or a backup budget)")]
    ZeroPrecisionNeedsTimeout,
    /// A timeout that is negative or not a number.
    #[error("timeout {timeout} is not a non-negative number of seconds")]
    BadTimeout {
        /// The timeout given.
        timeout: f64,
    },
    /// The model's arrays are inconsistent or empty.
    #[error("malformed model: {what}")]
    Malformed {
        /// What is wrong.
        what: String,
    },
    /// An unknown `--solver` name.
    #[error("unknown solver `{given}` (expected sarsop, qmdp, fib, pbvi, lovejoy or lovejoy:M)")]
    UnknownSolver {
        /// The name given.
        given: String,
    },
    /// Lovejoy resolution 0.
    #[error("lovejoy resolution must be at least 1, got {resolution}")]
    BadResolution {
        /// The resolution given.
        resolution: u32,
    },
    /// The Lovejoy grid exceeds the configured limit.
    #[error("lovejoy grid at resolution {resolution} needs more than {limit} points (the grid limit: --max-grid-points on the command line)")]
    GridTooLarge {
        /// The resolution.
        resolution: u32,
        /// The limit that was hit.
        limit: usize,
    },
}

/// A solver that runs in slices.
///
/// Every kind is a `run::Run` around its method: a slice ends at the
/// first boundary between units of work (SARSOP trials, sweeps) after its
/// budget, so what is computed never depends on how the work was sliced.
pub trait Solver: Send {
    /// Works in whole units until `budget` has passed (the clock is read
    /// only between units, so a step does at least one), then returns the
    /// current progress. Once `stop` is set, returns at once.
    fn step(&mut self, budget: Duration) -> Progress;
    /// The current progress, without working.
    fn progress(&self) -> Progress;
    /// Asks the solver to stop: later steps return at once with
    /// [`StopReason::Stopped`] (unless it had already stopped otherwise).
    fn stop(&mut self);
    /// The lower-bound policy (never empty).
    fn policy(&self) -> AlphaPolicy;
    /// A certified upper bound on the optimal value at belief `b`.
    fn upper_at(&self, b: &[(u32, f64)]) -> f64;
    /// A certified lower bound at belief `b` (the policy's value minus its
    /// rounding error).
    fn lower_at(&self, b: &[(u32, f64)]) -> f64;
}

/// Creates a solver of `kind` for `pomdp`; initialisation (MDP values, FIB,
/// blind policies) happens here and counts towards the timeout.
pub fn create(
    kind: SolverKind,
    pomdp: Arc<Pomdp>,
    bounds: StateBounds,
    config: SolverConfig,
) -> Result<Box<dyn Solver>, SolverError> {
    let fixed = |bound| fixed::Fixed::new(pomdp.clone(), bounds.clone(), config.clone(), bound);
    Ok(match kind {
        SolverKind::Sarsop => wrap(sarsop::Sarsop::new(pomdp, bounds, config)?),
        SolverKind::Qmdp => wrap(fixed(fixed::Bound::Qmdp)?),
        SolverKind::Fib => wrap(fixed(fixed::Bound::Fib)?),
        SolverKind::Pbvi => wrap(fixed(fixed::Bound::Pbvi)?),
        SolverKind::Lovejoy { resolution } => {
            Box::new(lovejoy::Lovejoy::new(pomdp, bounds, config, resolution)?)
        }
    })
}

/// A method in the shared step loop, started at its own creation time.
fn wrap<M: run::Method + 'static>(method: M) -> Box<dyn Solver> {
    Box::new(run::Run::new(method))
}

/// What [`solve`] returns.
#[derive(Clone, Debug)]
pub struct Solution {
    /// The final progress (its `stop` is set).
    pub progress: Progress,
    /// The lower-bound policy.
    pub policy: AlphaPolicy,
}

/// Steps `solver` in slices of `slice` until it stops; its final progress.
pub fn run_to_end(solver: &mut dyn Solver, slice: Duration) -> Progress {
    loop {
        let progress = solver.step(slice);
        if progress.stop.is_some() {
            return progress;
        }
    }
}

/// Creates a solver and steps it until it stops.
pub fn solve(
    kind: SolverKind,
    pomdp: Arc<Pomdp>,
    bounds: StateBounds,
    config: SolverConfig,
) -> Result<Solution, SolverError> {
    let mut solver = create(kind, pomdp, bounds, config)?;
    let progress = run_to_end(solver.as_mut(), Duration::from_millis(200));
    Ok(Solution {
        progress,
        policy: solver.policy(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn solver_names_parse() {
        assert_eq!("sarsop".parse::<SolverKind>(), Ok(SolverKind::Sarsop));
        assert_eq!("QMDP".parse::<SolverKind>(), Ok(SolverKind::Qmdp));
        assert_eq!(
            "lovejoy:5".parse::<SolverKind>(),
            Ok(SolverKind::Lovejoy { resolution: 5 })
        );
        assert_eq!(
            "lovejoy".parse::<SolverKind>(),
            Ok(SolverKind::Lovejoy { resolution: 2 })
        );
        assert!(matches!(
            "lovejoy:0".parse::<SolverKind>(),
            Err(SolverError::BadResolution { .. })
        ));
        assert!(matches!(
            "hsvi".parse::<SolverKind>(),
            Err(SolverError::UnknownSolver { .. })
        ));
        let k = SolverKind::Lovejoy { resolution: 3 };
        assert_eq!(k.to_string().parse::<SolverKind>(), Ok(k));
    }
}
