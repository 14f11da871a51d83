//! A check as an object that is stepped: the one path from a prepared problem to a report that
//! both front ends run.
//!
//! **Where it fits.** [`super::prepare`] builds the reachability problem of a formula on a model
//! (cached by the caller: the worker keeps the last one, `bench` builds each once). A [`Check`]
//! owns the solver on that problem and goes through three stages, one [`Check::step`] at a time:
//!
//! 1. [`Stage::Solving`]: the solver's own steps ([`crate::solver::Solver::step`]), until it
//!    stops (precision, work budget, timeout, stall, memory, or [`Check::stop`]);
//! 2. [`Stage::Certifying`]: the certified lower bound on φ itself ([`super::certify`](fn@super::certify)), one
//!    bounded unit of work;
//! 3. [`Stage::Done`]: the [`CheckReport`] is ready.
//!
//! The command line loops [`Check::step`] with 250 ms budgets and prints the progress it
//! returns; the web worker steps it in 1 ms then 40 ms slices and posts the same progress. Both
//! therefore solve the same problem with the same settings and the same rules, and — since the
//! solver reads the clock only between units of work and the certificate's limits are work
//! limits — give the same bounds, backups, controller and stop reason for the same work budget
//! ([`CheckConfig::max_backups`]), by construction rather than by care.
//!
//! **Time.** [`CheckConfig::timeout`] bounds the whole check from the creation of the
//! [`Check`]: a formula whose reachability proxy is exact needs no certificate, so its solver
//! gets all of it; otherwise the solver gets [`SOLVER_SHARE`] of it and the certificate the rest
//! (with whatever the solver left unused). The certificate's planner never runs past the check's
//! deadline.
//!
//! *Alternative rejected*: one blocking call per front end that builds its own solver and
//! certificate (what the worker did before): every setting — the planner's time limit, the
//! shortcut, the bounds passed — then existed twice and drifted.

use std::sync::Arc;
use std::time::Duration;

use web_time::Instant;

use super::certify::{certify, Certificate};
use super::{validate, CheckConfig, CheckReport, Checked, PipelineError, Prepared};
use crate::model::Pomdp;
use crate::solver::{self, AlphaPolicy, Progress, Solver, SolverConfig, StateBounds};

/// Seconds the certificate may run past the check's deadline (its cheap
/// candidates, and the unit of work under way when the deadline passes).
const CERTIFY_GRACE: f64 = 1.0;

/// The share of [`CheckConfig::timeout`] the solver gets when the proxy is not exact and a
/// certificate must follow it (the certificate has the rest).
pub const SOLVER_SHARE: f64 = 0.75;

/// Where a [`Check`] is.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Stage {
    /// The solver is working on the reachability problem.
    Solving,
    /// The solver has stopped; the certificate comes next.
    Certifying,
    /// Everything is done: [`Check::report`] is ready.
    Done,
}

impl Stage {
    /// A lower-case name (`solving`, `certifying`, `done`).
    pub fn name(self) -> &'static str {
        match self {
            Stage::Solving => "solving",
            Stage::Certifying => "certifying",
            Stage::Done => "done",
        }
    }
}

/// What a [`Check::step`] reports (plain data).
#[derive(Clone, Debug, PartialEq)]
pub struct CheckProgress {
    /// The stage after the step.
    pub stage: Stage,
    /// The solver's progress on the reachability problem (its bounds are the proxy's).
    pub solver: Progress,
    /// Seconds since the check was created.
    pub elapsed: f64,
}

impl CheckProgress {
    /// Whether the check is over.
    pub fn done(&self) -> bool {
        self.stage == Stage::Done
    }
}

/// The solver's final progress and its time.
#[derive(Clone, Debug)]
struct Solved {
    progress: Progress,
    seconds: f64,
}

/// One check, stepped; see the module doc.
pub struct Check {
    prepared: Arc<Prepared>,
    config: CheckConfig,
    /// The POMDP the solver sees (the problem's, at the overriding discount if any).
    pomdp: Arc<Pomdp>,
    solver: Box<dyn Solver>,
    start: Instant,
    deadline: Option<Instant>,
    stage: Stage,
    solved: Option<Solved>,
    certificate: Option<Certificate>,
    /// The lower-bound policy, once the solver has stopped (the certificate's input).
    policy: Option<AlphaPolicy>,
    report: Option<CheckReport>,
}

impl Check {
    /// Creates the solver on `prepared` with `config` (the settings are checked first; the
    /// solver's initialisation counts towards the timeout).
    pub fn new(prepared: Arc<Prepared>, config: &CheckConfig) -> Result<Check, PipelineError> {
        validate(config)?;
        let start = Instant::now();
        let problem = &prepared.problem;
        let pomdp = match config.discount {
            Some(g) if g != problem.pomdp.discount => {
                let mut p = problem.pomdp.clone();
                p.discount = g;
                Arc::new(p)
            }
            _ => prepared.pomdp.clone(),
        };
        let needs_certificate = pomdp.discount >= 1.0 && !prepared.proxy_exact();
        let bounds = StateBounds {
            upper: Some(problem.state_upper.clone()),
            lower: Some(problem.state_lower.clone()),
        };
        let solver_config = SolverConfig {
            timeout: config.timeout.map(|t| {
                if needs_certificate {
                    t * SOLVER_SHARE
                } else {
                    t
                }
            }),
            ..config.solver_config()
        };
        let solver = solver::create(config.solver, pomdp.clone(), bounds, solver_config)?;
        Ok(Check {
            deadline: config.timeout.map(|t| start + Duration::from_secs_f64(t)),
            prepared,
            config: config.clone(),
            pomdp,
            solver,
            start,
            stage: Stage::Solving,
            solved: None,
            certificate: None,
            policy: None,
            report: None,
        })
    }

    /// Works for about `budget` (the solver: whole units of work until the budget has passed;
    /// the certificate: its one unit), then reports where the check is.
    pub fn step(&mut self, budget: Duration) -> CheckProgress {
        match self.stage {
            Stage::Solving => {
                let p = self.solver.step(budget);
                if p.stop.is_some() {
                    self.solved = Some(Solved {
                        seconds: self.start.elapsed().as_secs_f64(),
                        progress: p,
                    });
                    self.stage = Stage::Certifying;
                }
            }
            Stage::Certifying => {
                self.run_certificate();
                self.stage = Stage::Done;
            }
            Stage::Done => {}
        }
        self.progress()
    }

    /// Steps until the check is over.
    pub fn run_to_end(&mut self, slice: Duration) -> CheckProgress {
        loop {
            let p = self.step(slice);
            if p.done() {
                return p;
            }
        }
    }

    /// Asks the solver to stop: the next step ends the solving stage (the certificate still
    /// follows, on the plan found so far). No effect after the solving stage.
    pub fn stop(&mut self) {
        if self.stage == Stage::Solving {
            self.solver.stop();
        }
    }

    /// Where the check is, without working.
    pub fn progress(&self) -> CheckProgress {
        CheckProgress {
            stage: self.stage,
            solver: self
                .solved
                .as_ref()
                .map_or_else(|| self.solver.progress(), |s| s.progress.clone()),
            elapsed: self.start.elapsed().as_secs_f64(),
        }
    }

    /// The stage.
    pub fn stage(&self) -> Stage {
        self.stage
    }

    /// The prepared problem.
    pub fn prepared(&self) -> &Arc<Prepared> {
        &self.prepared
    }

    /// The POMDP the solver sees (product states then `done`).
    pub fn pomdp(&self) -> &Arc<Pomdp> {
        &self.pomdp
    }

    /// The settings.
    pub fn config(&self) -> &CheckConfig {
        &self.config
    }

    /// The lower-bound policy of the solver (over the states of [`Check::pomdp`]).
    pub fn policy(&self) -> AlphaPolicy {
        self.solver.policy()
    }

    /// A certified upper bound on the reachability value at belief `b` (over the states of
    /// [`Check::pomdp`]).
    pub fn upper_at(&self, b: &[(u32, f64)]) -> f64 {
        self.solver.upper_at(b)
    }

    /// A certified lower bound on the reachability value at belief `b`.
    pub fn lower_at(&self, b: &[(u32, f64)]) -> f64 {
        self.solver.lower_at(b)
    }

    /// The certificate, once the certifying stage is over.
    pub fn certificate(&self) -> Option<&Certificate> {
        self.certificate.as_ref()
    }

    /// The report, once the check is over.
    pub fn report(&self) -> Option<&CheckReport> {
        self.report.as_ref()
    }

    /// Runs the check to its end and returns everything it found.
    pub fn finish(mut self) -> Checked {
        self.run_to_end(Duration::from_millis(250));
        // The policy the certificate read (extracting it again cost drone-5-3 0.57 s after a 5 s
        // run, past its deadline: at discount 1 the plan behind the root, its vectors made dense).
        let policy = self.policy.take().unwrap_or_else(|| self.solver.policy());
        Checked {
            report: self.report.expect("a finished check has its report"),
            certificate: self
                .certificate
                .expect("a finished check has its certificate"),
            policy,
            prepared: self.prepared,
        }
    }

    /// The certifying stage: the certificate and the report.
    fn run_certificate(&mut self) {
        let solved = self
            .solved
            .clone()
            .expect("the certificate follows the solver");
        let problem = &self.prepared.problem;
        let progress = &solved.progress;
        // The value is a probability (a discounted one when γ < 1), so [0, 1] bounds it: clipping
        // the certified bounds to it only tightens them (it removes rounding margins below 0 and
        // above 1, e.g. a printed "-0.000000").
        let (proxy_lower, upper) = (progress.lower.max(0.0), progress.upper.min(1.0));
        let policy = self.solver.policy();
        let certificate = if self.pomdp.discount < 1.0 {
            Certificate::discounted(proxy_lower, upper, problem.proxy_exact)
        } else {
            let mut certify_config = self.config.certify.clone();
            if certify_config.planner.is_none() {
                certify_config.planner = Some(self.planner_config());
            }
            if certify_config.deadline.is_none() {
                // The certificate's every phase ends by the check's deadline
                // (plus a second's grace for the cheap candidates).
                certify_config.deadline = self
                    .deadline
                    .map(|d| d + Duration::from_secs_f64(CERTIFY_GRACE));
            }
            certify(
                &self.prepared.model,
                self.prepared.dra.as_ref(),
                problem,
                &policy,
                (proxy_lower, upper),
                &certify_config,
            )
        };
        self.policy = Some(policy);
        // The certificate's upper bound is the smaller of the proxy's and φ's own.
        let upper = certificate.upper;
        debug_assert!(
            certificate.lower <= upper + 1e-9,
            "certified lower {} above upper {upper}",
            certificate.lower
        );
        self.report = Some(report(
            &self.prepared,
            &self.config,
            &self.pomdp,
            &solved,
            &certificate,
            upper,
            proxy_lower,
        ));
        self.certificate = Some(certificate);
    }

    /// The settings of the certificate's planner (towards winning supports): the check's own,
    /// with the time left before the check's deadline; with a work budget and no timeout, no
    /// clock at all (so the run reproduces); with neither, at most 10 s.
    fn planner_config(&self) -> SolverConfig {
        let left = self
            .deadline
            .map(|d| d.saturating_duration_since(Instant::now()).as_secs_f64());
        let timeout = match (left, self.config.max_backups) {
            (Some(left), _) => Some(left),
            (None, Some(_)) => None,
            (None, None) => Some(10.0),
        };
        SolverConfig {
            timeout,
            ..self.config.solver_config()
        }
    }
}

/// The report of a finished check.
fn report(
    prepared: &Prepared,
    config: &CheckConfig,
    pomdp: &Pomdp,
    solved: &Solved,
    certificate: &Certificate,
    upper: f64,
    proxy_lower: f64,
) -> CheckReport {
    let problem = &prepared.problem;
    let stats = &problem.stats;
    let progress = &solved.progress;
    let lower = certificate.lower;
    CheckReport {
        lower,
        upper,
        proxy_lower,
        proxy_exact: certificate.proxy_exact,
        lower_source: certificate.source.to_string(),
        upper_source: certificate.upper_source.to_string(),
        chain_states: certificate.chain_states,
        certify_seconds: certificate.seconds,
        gap: upper - lower,
        alpha_vectors: progress.alpha_vectors,
        belief_points: progress.belief_points,
        automaton_states: stats.automaton_states,
        product_states: stats.product_states,
        problem_states: problem.pomdp.n_states(),
        success_states: stats.success_states,
        mec_seconds: stats.mec_seconds,
        prepare_seconds: prepared.seconds,
        solve_seconds: solved.seconds,
        total_seconds: prepared.seconds + solved.seconds + certificate.seconds,
        converged: upper - lower <= config.precision,
        stop: progress.stop.map_or("running", |r| r.name()),
        shortcut: stats.shortcut,
        mdp_upper: problem.mdp_value().1,
        discount: pomdp.discount,
        solver: config.solver.to_string(),
        backups: progress.backups,
    }
}
