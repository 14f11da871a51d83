//! What every solver shares: the step loop, the stop rules, the best
//! certified root bounds and the progress snapshot.
//!
//! **Where it fits.** Each method ([`super::sarsop`], [`super::fixed`],
//! [`super::lovejoy`]) implements the small [`Method`] trait: a
//! deterministic unit of work (one SARSOP trial with its backups and
//! upkeep, one PBVI sweep, a fixed chunk of a Lovejoy sweep), its current
//! certified root bounds and its counters. [`Run`] wraps a method and is the
//! [`Solver`] the front ends step; nothing else implements [`Solver`].
//!
//! **Runs that reproduce.** The clock is read only here, and only *between*
//! units of work: a slice (a CLI step of 250 ms, the browser's 1 ms then
//! 40 ms slices) ends at a unit boundary, and a method never looks at the
//! time. So the sequence of units, hence the bounds, the policy and the
//! number of backups after `k` units, does not depend on how the work was
//! sliced nor on the machine's speed; a deadline decides only *when* the run
//! stops. [`SolverConfig::max_backups`] is a stop rule on work instead of
//! time: a run stopped by it is the same on every machine.
//!
//! **Soundness.** The bounds printed are the best certified root bounds the
//! method reported (so they only tighten); `lower ≤ upper` is asserted in
//! debug builds, never clamped.
//!
//! **Cost.** One `Instant::now()` and one root refresh per unit of work.
//!
//! *Alternative rejected*: checking the clock inside trials and sweeps (what
//! each solver did before): it keeps a step closer to its budget, but where
//! the check fires changes what is computed, so the same link gave different
//! bounds in the browser.

use std::time::Duration;

use web_time::Instant;

use super::problem::Prepared;
use super::{AlphaPolicy, Progress, Solver, StopReason};

/// The one clock of the solvers: when a solver was created, its deadline,
/// and seconds for reports. Nothing outside this module reads the time
/// (`Instant::now`), so nothing a method computes can depend on it.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Clock {
    start: Instant,
    deadline: Option<Instant>,
}

impl Clock {
    /// Starts now, with a deadline `timeout` seconds on.
    pub fn start(timeout: Option<f64>) -> Clock {
        let start = Instant::now();
        Clock {
            start,
            deadline: timeout.map(|t| start + Duration::from_secs_f64(t.clamp(0.0, 1e9))),
        }
    }

    /// Seconds since the start (for reports only).
    pub fn seconds(&self) -> f64 {
        self.start.elapsed().as_secs_f64()
    }

    /// Whether the deadline has passed. Read by one computation outside the
    /// step loop: Lovejoy's grid construction, which runs when the solver
    /// is created, before the first unit of work, and stops at the
    /// deadline every 256 points (so where a grid cut by the timeout
    /// stops depends on the machine; a complete grid does not).
    pub fn expired(&self) -> bool {
        self.deadline.is_some_and(|d| Instant::now() >= d)
    }

    /// A stopwatch started now (for reports only, such as Lovejoy's build
    /// time; never consulted by a computation).
    pub fn stopwatch() -> Clock {
        Clock::start(None)
    }
}

/// What one unit of work reported.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Work {
    /// More work can tighten the bounds.
    Continue,
    /// The method cannot tighten its bounds any further.
    Stalled,
}

/// Counters of a method, for [`Progress`].
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub(crate) struct Counters {
    /// α-vectors of the lower-bound policy.
    pub alpha_vectors: usize,
    /// Belief points the bounds rest on.
    pub belief_points: usize,
    /// Backups so far.
    pub backups: u64,
}

/// A solving method stepped by [`Run`]; see the module doc.
pub(crate) trait Method: Send {
    /// The checked problem (its creation time, deadline and settings).
    fn prepared(&self) -> &Prepared;
    /// The certified root bounds `(lower, upper)` now (may refresh caches).
    fn root(&mut self) -> (f64, f64);
    /// One deterministic unit of work; never reads the clock.
    fn work(&mut self) -> Work;
    /// The counters now.
    fn counters(&self) -> Counters;
    /// The lower-bound policy (never empty).
    fn policy(&self) -> AlphaPolicy;
    /// A certified upper bound at `b`.
    fn upper_at(&self, b: &[(u32, f64)]) -> f64;
    /// A certified lower bound at `b`.
    fn lower_at(&self, b: &[(u32, f64)]) -> f64;
    /// One deterministic unit of the work that ends a run (SARSOP: a last
    /// graph-plan pass, whose family makes the exported plan compact);
    /// returns whether it is done. Never reads the clock.
    fn wrap_up(&mut self) -> bool {
        true
    }
    /// Bytes held by what the method grows (an upper estimate, cheap).
    fn bytes(&self) -> usize {
        0
    }
    /// Frees what can be rebuilt or dropped without loosening a bound
    /// (caches, dominated vectors), when the memory budget is near.
    fn shrink(&mut self) {}
}

/// The stop rules of a run, from [`SolverConfig`].
#[derive(Clone, Copy, Debug)]
struct Limits {
    precision: f64,
    /// When the main work stops (the deadline less the wrap-up's share).
    work_until: Option<Instant>,
    /// When the wrap-up stops, done or not.
    deadline: Option<Instant>,
    max_backups: Option<u64>,
    /// Bytes the method may hold.
    memory: Option<u64>,
}

/// The share of the timeout kept for the wrap-up, and its most.
const WRAP_UP: (f64, f64) = (0.1, 3.0);

/// Where a run is.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Phase {
    Working,
    /// Stopped for the reason; the wrap-up is under way.
    WrappingUp(StopReason),
    Done(StopReason),
}

/// A method with the shared step loop; the [`Solver`] of every kind.
pub(crate) struct Run<M> {
    method: M,
    start: Instant,
    limits: Limits,
    best_lower: f64,
    best_upper: f64,
    stalled: bool,
    phase: Phase,
}

impl<M: Method> Run<M> {
    /// Wraps `method` with the stop rules of its settings.
    pub fn new(method: M) -> Self {
        let prep = method.prepared();
        let work_until = prep.clock.deadline.map(|d| {
            let t = prep.config.timeout.unwrap_or(0.0);
            let share = (t * WRAP_UP.0).min(WRAP_UP.1);
            d.checked_sub(Duration::from_secs_f64(share)).unwrap_or(d)
        });
        let (start, limits) = (
            prep.clock.start,
            Limits {
                precision: prep.config.precision,
                work_until,
                deadline: prep.clock.deadline,
                max_backups: prep.config.max_backups,
                memory: prep.config.memory,
            },
        );
        let mut run = Run {
            method,
            start,
            limits,
            best_lower: f64::NEG_INFINITY,
            best_upper: f64::INFINITY,
            stalled: false,
            phase: Phase::Working,
        };
        run.update_root();
        run
    }

    /// The wrapped method.
    pub fn method(&self) -> &M {
        &self.method
    }

    fn update_root(&mut self) {
        let (l, u) = self.method.root();
        self.best_lower = self.best_lower.max(l);
        self.best_upper = self.best_upper.min(u);
        debug_assert!(
            self.best_lower <= self.best_upper,
            "lower bound {} above upper bound {}",
            self.best_lower,
            self.best_upper
        );
    }

    /// Why the run must stop now, if it must: precision first, then the
    /// work budget, a stall, the deadline.
    fn must_stop(&mut self) -> Option<StopReason> {
        if self.best_upper - self.best_lower <= self.limits.precision {
            Some(StopReason::Converged)
        } else if self
            .limits
            .max_backups
            .is_some_and(|n| self.method.counters().backups >= n)
        {
            Some(StopReason::MaxBackups)
        } else if self.stalled {
            Some(StopReason::Stalled)
        } else if self.limits.work_until.is_some_and(|d| Instant::now() >= d) {
            Some(StopReason::Timeout)
        } else if self.over_memory() {
            Some(StopReason::Memory)
        } else {
            None
        }
    }

    /// Whether the method holds more than the budget, after shrinking.
    fn over_memory(&mut self) -> bool {
        let Some(budget) = self.limits.memory else {
            return false;
        };
        if self.method.bytes() as u64 <= budget {
            return false;
        }
        self.method.shrink();
        self.method.bytes() as u64 > budget
    }

    /// The stop reason, once the run has stopped.
    fn stopped(&self) -> Option<StopReason> {
        match self.phase {
            Phase::Done(r) => Some(r),
            _ => None,
        }
    }
}

/// The phase after the main work stopped for `reason`: the wrap-up, but
/// for a run that converged (its plan meets the precision already; the
/// wrap-up's last graph-plan pass re-evaluated it, 94% of grid [10,10] φ1's
/// run) or is over its memory budget (no room).
fn after(reason: StopReason) -> Phase {
    match reason {
        StopReason::Memory | StopReason::Converged => Phase::Done(reason),
        _ => Phase::WrappingUp(reason),
    }
}

impl<M: Method> Solver for Run<M> {
    fn step(&mut self, budget: Duration) -> Progress {
        let until = Instant::now() + budget;
        loop {
            self.update_root();
            match self.phase {
                Phase::Done(_) => break,
                Phase::Working => {
                    if let Some(reason) = self.must_stop() {
                        self.phase = after(reason);
                        continue;
                    }
                    if self.method.work() == Work::Stalled {
                        self.stalled = true;
                    }
                }
                Phase::WrappingUp(reason) => {
                    let late = self.limits.deadline.is_some_and(|d| Instant::now() >= d);
                    if late || self.method.wrap_up() {
                        self.update_root();
                        self.phase = Phase::Done(reason);
                        break;
                    }
                }
            }
            if Instant::now() >= until {
                self.update_root();
                if self.phase == Phase::Working {
                    if let Some(reason) = self.must_stop() {
                        self.phase = after(reason);
                    }
                }
                break;
            }
        }
        self.progress()
    }

    fn progress(&self) -> Progress {
        let c = self.method.counters();
        Progress {
            lower: self.best_lower,
            upper: self.best_upper,
            alpha_vectors: c.alpha_vectors,
            belief_points: c.belief_points,
            elapsed: self.start.elapsed().as_secs_f64(),
            backups: c.backups,
            stop: self.stopped(),
        }
    }

    fn stop(&mut self) {
        if !matches!(self.phase, Phase::Done(_)) {
            self.phase = Phase::Done(StopReason::Stopped);
        }
    }

    fn policy(&self) -> AlphaPolicy {
        // The solved model may have one more observation than the one given
        // (`settled`, see `super::settle`); the given model never emits it.
        let mut policy = self.method.policy();
        let observations = self.method.prepared().observations;
        for next in policy.successors.iter_mut().flatten() {
            next.truncate(observations);
        }
        policy
    }

    fn upper_at(&self, b: &[(u32, f64)]) -> f64 {
        self.method.upper_at(b)
    }

    fn lower_at(&self, b: &[(u32, f64)]) -> f64 {
        self.method.lower_at(b)
    }
}
