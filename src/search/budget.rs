//! The budget a certificate spends: a deadline and a count of work units,
//! checked between units (one chain, one batch of supports), so a search
//! that is cut still returns the best it proved.
//!
//! One budget is shared by every phase of [`crate::pipeline::certify()`]:
//! the support exploration, the controller search, the chains and the
//! support planner's solver run. A unit of work is one transition of a
//! controller's Markov chain (built and solved) or one product state of a
//! support explored: both cost about the same tens of nanoseconds, so the
//! count tracks time on any machine while the deadline caps the wall clock.
//! Work budgets, not clocks, decide tests (`--max-backups` style): with no
//! deadline a run reproduces exactly.

use web_time::Instant;

/// Why a phase stopped before it was done.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Cut {
    /// The check's deadline passed (`--timeout`).
    Deadline,
    /// The work budget was spent.
    Work,
}

impl std::fmt::Display for Cut {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            Cut::Deadline => "the deadline passed",
            Cut::Work => "the work budget was spent",
        })
    }
}

/// A deadline and a work allowance.
#[derive(Clone, Debug)]
pub struct Budget {
    deadline: Option<Instant>,
    work_left: u64,
    spent: u64,
    cut: Option<Cut>,
}

impl Budget {
    /// A budget of `work` units until `deadline`.
    pub fn new(deadline: Option<Instant>, work: u64) -> Budget {
        Budget {
            deadline,
            work_left: work,
            spent: 0,
            cut: None,
        }
    }

    /// Records `work` units done (saturating).
    pub fn spend(&mut self, work: u64) {
        self.spent = self.spent.saturating_add(work);
        self.work_left = self.work_left.saturating_sub(work);
    }

    /// Units left.
    pub fn left(&self) -> u64 {
        self.work_left
    }

    /// Units spent so far.
    pub fn spent(&self) -> u64 {
        self.spent
    }

    /// The deadline, if any.
    pub fn deadline(&self) -> Option<Instant> {
        self.deadline
    }

    /// Seconds to the deadline (`None` without one; 0 once passed).
    pub fn seconds_left(&self) -> Option<f64> {
        self.deadline
            .map(|d| d.saturating_duration_since(Instant::now()).as_secs_f64())
    }

    /// Whether the budget is spent or the deadline passed; the first reason
    /// is remembered ([`Budget::cut`]).
    pub fn exhausted(&mut self) -> bool {
        if self.cut.is_some() {
            return true;
        }
        if self.work_left == 0 {
            self.cut = Some(Cut::Work);
        } else if self.deadline.is_some_and(|d| Instant::now() >= d) {
            self.cut = Some(Cut::Deadline);
        }
        self.cut.is_some()
    }

    /// Why the budget ran out, if it did.
    pub fn cut(&self) -> Option<Cut> {
        self.cut
    }

    /// A budget for one phase: at most `work` of what is left, same
    /// deadline. Spend it back with [`Budget::absorb`].
    pub fn share(&self, work: u64) -> Budget {
        Budget::new(self.deadline, work.min(self.work_left))
    }

    /// Adds what a [`Budget::share`] spent, and its cut.
    pub fn absorb(&mut self, part: &Budget) {
        self.spend(part.spent);
        if self.cut.is_none() {
            self.cut = part.cut.filter(|c| *c == Cut::Deadline);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn work_runs_out_and_says_so() {
        let mut b = Budget::new(None, 10);
        assert!(!b.exhausted());
        b.spend(4);
        let mut part = b.share(100);
        assert_eq!(part.left(), 6);
        part.spend(7);
        assert!(part.exhausted());
        assert_eq!(part.cut(), Some(Cut::Work));
        b.absorb(&part);
        assert_eq!(b.spent(), 11);
        assert!(b.exhausted());
        assert_eq!(b.cut(), Some(Cut::Work));
    }

    #[test]
    fn a_past_deadline_cuts() {
        let mut b = Budget::new(Some(Instant::now()), u64::MAX);
        assert!(b.exhausted());
        assert_eq!(b.cut(), Some(Cut::Deadline));
    }
}
