//! The cheap solvers: QMDP and FIB upper bounds, and PBVI's lower bound.
//!
//! QMDP (Littman, Cassandra and Kaelbling, ICML 1995) and FIB (Hauskrecht,
//! JAIR 2000) are computed once, when the solver is created (see
//! [`super::upper`] for why they are sound at any discount); their lower
//! bound is the blind policies' ([`super::lower::blind`]). A step has
//! nothing left to do, so the first one reports [`StopReason::Stalled`](super::StopReason::Stalled)
//! (or `Converged` when the gap is already small).
//!
//! PBVI (Pineau, Gordon and Thrun, IJCAI 2003) keeps a fixed belief set,
//! here the beliefs reachable from `b0` in breadth-first order, and backs
//! up the α-vectors at every point of it, once per sweep; when a sweep
//! stops improving the root, the set doubles (the next beliefs of the
//! breadth-first order). Its upper bound is FIB's. Cost per sweep:
//! `|B| · |A| · (split + |Γ| · |b|)`; it is a baseline for SARSOP, which
//! chooses its beliefs with the bounds instead of in breadth-first order.

use std::collections::VecDeque;
use std::sync::Arc;

use super::belief::{BeliefId, BeliefStore, Splitter};
use super::lower::LowerBound;
use super::problem::{self, InitConfig, Prepared};
use super::run::{Counters, Method, Work};
use super::upper::action_values_at;
use super::{AlphaPolicy, SolverConfig, SolverError, StateBounds};
use crate::model::Pomdp;

/// Which bound a [`Fixed`] solver computes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Bound {
    /// QMDP upper bound.
    Qmdp,
    /// FIB upper bound.
    Fib,
    /// FIB upper bound and PBVI lower bound.
    Pbvi,
}

/// QMDP, FIB or PBVI; see the module doc.
pub struct Fixed {
    prep: Prepared,
    bound: Bound,
    upper_vectors: Vec<Vec<f64>>,
    lower: LowerBound,
    backups: u64,
    pbvi: Option<Pbvi>,
}

struct Pbvi {
    store: BeliefStore,
    frontier: VecDeque<BeliefId>,
    /// Beliefs in the set (a prefix of the store's breadth-first order).
    size: usize,
    splitter: Splitter,
    scratch: Vec<f64>,
    choice: Vec<usize>,
    last_root: f64,
    /// The next belief of the sweep in progress.
    cursor: usize,
}

impl Fixed {
    /// Computes the bound (and, for PBVI, the first belief set).
    pub fn new(
        pomdp: Arc<Pomdp>,
        bounds: StateBounds,
        config: SolverConfig,
        bound: Bound,
    ) -> Result<Fixed, SolverError> {
        let fib = bound != Bound::Qmdp;
        let prep = problem::prepare(pomdp, bounds, config, InitConfig { fib })?;
        let upper_vectors = if fib {
            prep.fib.clone()
        } else {
            prep.qmdp.clone()
        };
        let lower = prep.lower.clone();
        let pbvi = (bound == Bound::Pbvi).then(|| {
            let mut store = BeliefStore::new(prep.config.belief_tolerance);
            let (root, _) = store.intern(&prep.pomdp.initial);
            Pbvi {
                store,
                frontier: VecDeque::from([root]),
                size: 0,
                splitter: Splitter::new(&prep.pomdp),
                scratch: vec![0.0; prep.pomdp.n_states()],
                choice: vec![0; prep.pomdp.n_observations()],
                last_root: f64::NEG_INFINITY,
                cursor: 0,
            }
        });
        let mut s = Fixed {
            prep,
            bound,
            upper_vectors,
            lower,
            backups: 0,
            pbvi,
        };
        if let Some(p) = &mut s.pbvi {
            grow(p, &s.prep.pomdp, 16);
        }
        Ok(s)
    }

    /// Which bound this solver computes.
    pub fn bound(&self) -> Bound {
        self.bound
    }

    fn root_bounds(&self) -> (f64, f64) {
        let b0 = &self.prep.pomdp.initial;
        let l = self
            .lower
            .vectors()
            .iter()
            .map(|v| self.lower.certified(v.id, b0))
            .fold(f64::NEG_INFINITY, f64::max);
        (l, action_values_at(&self.upper_vectors, b0))
    }

    /// Continues the PBVI sweep over the belief set for at most
    /// [`SWEEP_CHUNK`] beliefs (a count, so where a unit of work ends never
    /// depends on the clock); at the end of a sweep that did not raise the
    /// root, the set grows.
    fn sweep(&mut self) {
        let Some(p) = &mut self.pbvi else { return };
        let pomdp = self.prep.pomdp.clone();
        let end = p.size.min(p.cursor + SWEEP_CHUNK);
        for i in p.cursor..end {
            let b = p.store.get(BeliefId(i as u32)).to_vec();
            let own = best(&self.lower, &b).0;
            let (mut best_a, mut best_q, mut best_choice) = (0u32, f64::NEG_INFINITY, Vec::new());
            for a in 0..pomdp.n_actions() as u32 {
                p.choice.fill(own);
                let reward: f64 = b
                    .iter()
                    .map(|&(s, x)| x * pomdp.rewards[a as usize][s as usize])
                    .sum();
                let mut future = 0.0;
                let count = p.splitter.split(&pomdp, &b, a).len();
                for k in 0..count {
                    let out = p.splitter.outcomes()[k];
                    let (j, v) = best(&self.lower, p.splitter.posterior(&out));
                    p.choice[out.observation as usize] = j;
                    future += out.probability * v;
                }
                let q = reward + pomdp.discount * future;
                if q > best_q {
                    (best_a, best_q, best_choice) = (a, q, p.choice.clone());
                }
            }
            self.backups += 1;
            let current = best(&self.lower, &b).1;
            if best_q > current + 1e-12 * (1.0 + current.abs()) {
                let (values, err) = self.lower.backup(
                    &pomdp,
                    &self.prep.mags,
                    best_a,
                    &best_choice,
                    None,
                    &mut p.scratch,
                );
                let own = best(&self.lower, &b).0;
                self.lower
                    .push_backup(best_a, values, err, &best_choice, Some(own));
            }
        }
        p.cursor = end;
        if end < p.size {
            return;
        }
        p.cursor = 0;
        let root = best(&self.lower, &pomdp.initial).1;
        if root <= p.last_root + 1e-9 * (1.0 + root.abs()) {
            let target = (p.size * 2).max(16);
            grow(p, &pomdp, target);
        }
        p.last_root = root;
    }
}

/// Extends the belief set in breadth-first order to `target` beliefs.
fn grow(p: &mut Pbvi, pomdp: &Pomdp, target: usize) {
    while p.size < target {
        let Some(id) = p.frontier.pop_front() else {
            break;
        };
        p.size = p.size.max(id.0 as usize + 1);
        let b = p.store.get(id).to_vec();
        for a in 0..pomdp.n_actions() as u32 {
            let count = p.splitter.split(pomdp, &b, a).len();
            for k in 0..count {
                let out = p.splitter.outcomes()[k];
                let (child, new) = p.store.intern(p.splitter.posterior(&out));
                if new {
                    p.frontier.push_back(child);
                }
            }
        }
    }
}

/// The position of the best vector at `b`, and its value there.
fn best(lower: &LowerBound, b: &[(u32, f64)]) -> (usize, f64) {
    let (id, x) = lower.best_since(b, 0, None);
    (lower.position(id).unwrap_or(0), x)
}

/// Beliefs one unit of PBVI work backs up.
const SWEEP_CHUNK: usize = 64;

impl Method for Fixed {
    fn prepared(&self) -> &Prepared {
        &self.prep
    }

    fn root(&mut self) -> (f64, f64) {
        self.root_bounds()
    }

    fn work(&mut self) -> Work {
        let Some(p) = &self.pbvi else {
            return Work::Stalled;
        };
        if p.cursor == 0 && p.frontier.is_empty() && p.last_root.is_finite() && {
            let root = best(&self.lower, &self.prep.pomdp.initial).1;
            root <= p.last_root
        } {
            return Work::Stalled;
        }
        self.sweep();
        Work::Continue
    }

    fn counters(&self) -> Counters {
        Counters {
            alpha_vectors: self.lower.len(),
            belief_points: match &self.pbvi {
                Some(p) => p.size,
                None => self.prep.pomdp.n_states(),
            },
            backups: self.backups,
        }
    }

    fn policy(&self) -> AlphaPolicy {
        self.lower.policy()
    }

    fn upper_at(&self, b: &[(u32, f64)]) -> f64 {
        action_values_at(&self.upper_vectors, b)
    }

    fn lower_at(&self, b: &[(u32, f64)]) -> f64 {
        self.lower
            .vectors()
            .iter()
            .map(|v| self.lower.certified(v.id, b))
            .fold(f64::NEG_INFINITY, f64::max)
    }
}
