//! A memoryless observation policy as a lower-bound plan of unbounded depth
//! (discount 1): Storm's cut-off values.
//!
//! **What it is.** `policy[z]` is the action after observation `z`; vector
//! `z` is the plan "do `policy[z]`, then continue with vector `o` after
//! observing `o`", forever. It is a controller with one member per
//! observation, evaluated by [`graph_plan::Evaluation`], and it goes into the
//! set as one linked family.
//!
//! **Why it is sound.** Where its chain is small, the verified direct
//! solve of `graph_plan.rs` (a sub-fixpoint checked with outward rounding,
//! zero where no payoff is reachable). Otherwise Jacobi value iteration
//! from 0: the `k`-th iterate is exactly (up to its rounding, bounded in
//! `err` as for the blind vectors) the value of that plan cut after `k`
//! steps, and rewards are ≥ 0 at γ = 1, so it is below the value of the
//! plan itself, which never stops. Entries are computed only at states where `z` can be observed
//! (any `(s, a)` with `O(z | s, a) > 0`); elsewhere they are 0, below any
//! plan's value. Every observation that can follow an action of the family
//! has a vector, so the plan links are closed; a member links only the
//! observations its action can produce from its states (the others never
//! happen there, and go to the first member).
//!
//! **Why.** At γ = 1 a backup adds one step to a plan; where the optimal
//! behaviour loops (search until found) the point-based plans grow only as
//! deep as the trials go, while a memoryless policy is a plan of unbounded
//! depth from the start: Storm's cut-off values (Bork et al., 2022) use the
//! same idea for the frontier of its belief exploration. On drone-5-3
//! (1,849 observations) the family is sparse: each member stores the few
//! states of its observation ([`super::lower::Layout`]).
//!
//! **Cost.** The evaluation's sweeps visit every (member, state, successor,
//! observation), capped by the caller's work.

use super::graph_plan::{self, Member};
use super::lower::Link;
use super::lower::{Entries, LowerBound};
use super::rounding::Magnitudes;
use crate::model::Pomdp;

/// Per observation `z`, the states where `z` can be seen (some action `a`
/// with `O(z | s, a) > 0`), sorted.
pub fn observable_states(pomdp: &Pomdp) -> Vec<Vec<u32>> {
    let mut seen: Vec<Vec<u32>> = vec![Vec::new(); pomdp.n_observations()];
    for obs in &pomdp.observation_probs {
        for s in 0..pomdp.n_states() {
            for (o, q) in obs.row(s).iter() {
                if q > 0.0 && seen[o as usize].last() != Some(&(s as u32)) {
                    seen[o as usize].push(s as u32);
                }
            }
        }
    }
    for z in &mut seen {
        z.sort_unstable();
        z.dedup();
    }
    seen
}

/// The entries the family of `policy` would store in `lower`: per member,
/// its class's states, or every state when it has none.
pub fn entries(pomdp: &Pomdp, lower: &LowerBound, policy: &[Option<u32>]) -> usize {
    observable_states(pomdp)
        .iter()
        .zip(policy)
        .filter(|(_, a)| a.is_some())
        .map(|(states, _)| match lower.layout().class_of_states(states) {
            Some(c) => lower.layout().class(c).len(),
            None => pomdp.n_states(),
        })
        .sum()
}

/// The values of the memoryless policy `policy` (see the module doc) as
/// entries for [`LowerBound::push_family`], with their links and error
/// bound, evaluated in one call. Returns `None` when the policy has no
/// action for an observation that can follow one of its actions (then its
/// links would not close).
#[cfg(test)]
pub fn memoryless(
    pomdp: &Pomdp,
    mags: &Magnitudes,
    lower: &LowerBound,
    policy: &[Option<u32>],
    tolerance: f64,
    max_work: u64,
) -> Option<Family> {
    let mut pending = Pending::start(pomdp, lower, policy, tolerance, max_work)?;
    while !pending.run(pomdp, mags, lower, u64::MAX) {}
    Some(pending.finish(pomdp, lower))
}

/// A memoryless family whose evaluation is under way: the solver goes on
/// with it over several units of work ([`Pending::run`] in chunks), so that
/// creating a solver is never one long call that no deadline or stop can cut
/// (on `gridworld:10` at precision 1e-9 the evaluation took 3 s).
#[derive(Clone, Debug)]
pub struct Pending {
    policy: Vec<Option<u32>>,
    members: Vec<Member>,
    evaluation: graph_plan::Evaluation,
}

impl Pending {
    /// The members of `policy`'s plan, ready to evaluate; `None` when its
    /// links would not close (an observation that can follow one of its actions has none).
    pub fn start(
        pomdp: &Pomdp,
        lower: &LowerBound,
        policy: &[Option<u32>],
        tolerance: f64,
        max_work: u64,
    ) -> Option<Pending> {
        debug_assert!(pomdp.discount >= 1.0);
        let members = members(pomdp, policy)?;
        let evaluation = graph_plan::Evaluation::new(pomdp, lower, &members, tolerance, max_work);
        Some(Pending {
            policy: policy.to_vec(),
            members,
            evaluation,
        })
    }

    /// Goes on for about `chunk` term evaluations; whether it is done. The
    /// vectors of `lower` must keep their positions meanwhile.
    pub fn run(
        &mut self,
        pomdp: &Pomdp,
        mags: &Magnitudes,
        lower: &LowerBound,
        chunk: u64,
    ) -> bool {
        self.evaluation
            .run(pomdp, mags, lower, &self.members, chunk)
    }

    /// Adds the family to `lower` and makes its members the anchors: a plan
    /// continues with the memoryless policy after an observation it did not
    /// plan for.
    pub fn install(mut self, pomdp: &Pomdp, lower: &mut LowerBound) {
        let policy = std::mem::take(&mut self.policy);
        let mut ids = self.finish(pomdp, lower).push(lower).into_iter();
        let first = lower.vectors()[0].id;
        let anchors = policy
            .iter()
            .map(|a| a.and_then(|_| ids.next()).unwrap_or(first))
            .collect();
        lower.set_anchors(anchors);
    }

    /// The family, valued by the last complete sweep (any sweep is sound).
    pub fn finish(self, pomdp: &Pomdp, lower: &LowerBound) -> Family {
        let (values, err) = self.evaluation.finish();
        let n = pomdp.n_states();
        let entries = self
            .members
            .iter()
            .zip(&values)
            .map(|(m, x)| lower.entries_on(&m.support, x, n))
            .collect();
        Family {
            actions: self.members.iter().map(|m| m.action).collect(),
            links: self
                .members
                .into_iter()
                .map(|m| (m.default, m.links))
                .collect(),
            entries,
            err,
        }
    }
}

/// One member per observation that has an action, each linked to the
/// member of the observation that follows; `None` when the policy has no
/// action for an observation that can follow one of its actions.
fn members(pomdp: &Pomdp, policy: &[Option<u32>]) -> Option<Vec<Member>> {
    let n = pomdp.n_states();
    let seen = observable_states(pomdp);
    // Closed links: every observation after a policy action has an action.
    for a in policy.iter().flatten() {
        let obs = &pomdp.observation_probs[*a as usize];
        for s in 0..n {
            if obs
                .row(s)
                .iter()
                .any(|(o, q)| q > 0.0 && policy[o as usize].is_none())
            {
                return None;
            }
        }
    }
    let member: Vec<Option<u32>> = policy
        .iter()
        .scan(0u32, |next, a| {
            Some(a.map(|_| {
                *next += 1;
                *next - 1
            }))
        })
        .collect();
    let members = policy
        .iter()
        .zip(seen)
        .filter_map(|(a, support)| {
            a.map(|action| {
                let (t, obs) = (
                    &pomdp.transitions[action as usize],
                    &pomdp.observation_probs[action as usize],
                );
                let mut next: Vec<u32> = support
                    .iter()
                    .flat_map(|&s| t.row(s as usize).iter())
                    .flat_map(|(s2, _)| obs.row(s2 as usize).iter())
                    .filter(|&(_, q)| q > 0.0)
                    .map(|(o, _)| o)
                    .collect();
                next.sort_unstable();
                next.dedup();
                let links = next
                    .into_iter()
                    .map(|o| (o, Link::Member(member[o as usize].unwrap_or(0))))
                    .collect();
                Member {
                    support,
                    action,
                    default: Link::Member(0),
                    links,
                }
            })
        })
        .collect();
    Some(members)
}

/// A family of plans ready for [`LowerBound::push_family`].
#[derive(Clone, Debug)]
pub struct Family {
    /// Each member's action.
    pub actions: Vec<u32>,
    /// Each member's entries.
    pub entries: Vec<Entries>,
    /// Each member's links: the default and the sparse ones.
    pub links: Vec<(Link, Vec<(u32, Link)>)>,
    /// The error bound of every entry.
    pub err: f64,
}

impl Family {
    /// Adds the family to `lower`; returns the ids.
    pub fn push(self, lower: &mut LowerBound) -> Vec<u64> {
        lower.push_family(&self.actions, self.entries, self.err, &self.links)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::solver::lower::tests::retry;

    #[test]
    fn a_memoryless_plan_is_below_its_value_and_closes_its_links() {
        let pomdp = retry();
        let mags = Magnitudes::of(&pomdp);
        let set = LowerBound::default();
        // Retrying forever wins surely: value 1, every truncation below.
        let f = memoryless(&pomdp, &mags, &set, &[Some(0), Some(1)], 1e-12, 1_000_000).unwrap();
        let Entries::Dense(x0) = &f.entries[0] else {
            panic!("no layout: dense")
        };
        assert!(x0[0] <= 1.0 + f.err && x0[0] >= 1.0 - 1e-9, "{x0:?}");
        assert_eq!(x0[1], 0.0, "observation 0 is never seen at done");
        let Entries::Dense(x1) = &f.entries[1] else {
            panic!("dense")
        };
        assert_eq!(x1[1], 0.0, "done pays nothing");
        // Waiting forever wins nothing.
        let g = memoryless(&pomdp, &mags, &set, &[Some(1), Some(1)], 1e-12, 1_000_000).unwrap();
        assert_eq!(g.entries[0], Entries::Dense(vec![0.0, 0.0]));
        // A policy without an action for an observation its actions lead
        // to has no closed plan.
        assert!(memoryless(&pomdp, &mags, &set, &[Some(0), None], 1e-12, 1_000_000).is_none());
        let mut set = LowerBound::new(vec![]);
        let ids = f.push(&mut set);
        let policy = set.policy();
        assert_eq!(ids, vec![0, 1]);
        assert_eq!(policy.successors[0], Some(vec![0, 1]));
    }

    #[test]
    fn a_memoryless_family_is_sparse_where_observations_are_classes() {
        let pomdp = retry();
        let mags = Magnitudes::of(&pomdp);
        let layout = std::sync::Arc::new(crate::solver::lower::Layout::of(&pomdp));
        let set = LowerBound::default().with_layout(layout);
        let f = memoryless(&pomdp, &mags, &set, &[Some(0), Some(1)], 1e-12, 1_000_000).unwrap();
        // Each state emits one observation: one entry per member.
        assert!(matches!(&f.entries[0], Entries::Class(0, v) if v.len() == 1));
        assert!(matches!(&f.entries[1], Entries::Class(1, v) if v.len() == 1));
        let mut set = set;
        f.push(&mut set);
        assert_eq!(set.n_entries(), 2);
        let policy = set.policy();
        assert!((policy.vectors[0].values[0] - 1.0).abs() < 1e-9);
        assert_eq!(policy.vectors[0].values[1], 0.0);
        assert_eq!(policy.successors[0], Some(vec![0, 1]));
    }
}
