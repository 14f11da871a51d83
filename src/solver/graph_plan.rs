//! The explored belief graph's own policy as a lower-bound plan of unbounded
//! depth (discount 1).
//!
//! **What it is.** SARSOP's graph, read as a finite-state controller: each
//! *member* (an expanded belief node) does one action, and after each
//! observation goes on to another member (the child node, when expanded) or
//! to the plan of an α-vector already in the set (the child's best vector,
//! when the child is a leaf). Where the graph loops — a child merged with a
//! belief seen before, a belief that comes back exactly — the controller
//! loops too, so it is a plan of unbounded depth, where a backup adds one
//! step at a time: at γ = 1 the point-based plans grow only as deep as the
//! trials go. This is the "explored graph's own policy, evaluated exactly"
//! that Storm's under-approximation uses.
//!
//! **Why it is sound.** [`evaluate`] computes the controller's value on the
//! model itself, per (member, state), by Jacobi iteration from 0: the `k`-th
//! iterate is (up to its rounding, bounded as for every α-vector) the value
//! of the controller cut after `k` member steps, with the leaves' plans
//! valued by their vectors, which are below those plans' values. Rewards are
//! ≥ 0 at γ = 1, so every iterate is below the value of the controller that
//! never stops. The beliefs play no part in the values: a child merged with
//! a nearby belief only changes which member comes next, never what the
//! value claims. Entries are computed at the states of the member's belief;
//! elsewhere they stay 0, below any plan's value, and an observation the
//! belief cannot produce links to any valid vector. The result goes into
//! the set as one linked family ([`super::lower::LowerBound::push_family`]).
//!
//! **Cost.** One sweep visits every (member, state, successor, observation);
//! the caller caps the members ([`MAX_ENTRIES`] dense entries in all) and
//! the work, and runs a pass at geometrically spaced backup counts, so the
//! passes take a bounded share of the run and their vectors a bounded
//! share of the memory.

use super::lower::{Link, LowerBound};
use super::rounding::{Magnitudes, UNIT};
use crate::model::Pomdp;

/// The most dense entries (members × states) one family may hold.
pub const MAX_ENTRIES: usize = 4_000_000;

/// One node of the controller.
#[derive(Clone, Debug)]
pub struct Member {
    /// The states of the member's belief: where its entries are computed.
    pub support: Vec<u32>,
    /// The action it takes.
    pub action: u32,
    /// Per observation, what comes next.
    pub links: Vec<Link>,
}

/// Sets each member's `support` to the states it can be in: the pairs
/// `starts` (member, state) and every pair the controller reaches from them
/// on the model (after the member's action, a successor state with an
/// observation that links to another member).
pub fn fill_supports(pomdp: &Pomdp, members: &mut [Member], starts: &[(u32, u32)]) {
    let n_states = pomdp.n_states();
    let mut seen = vec![vec![false; n_states]; members.len()];
    let mut stack: Vec<(u32, u32)> = Vec::new();
    for &(k, s) in starts {
        if !seen[k as usize][s as usize] {
            seen[k as usize][s as usize] = true;
            stack.push((k, s));
        }
    }
    while let Some((k, s)) = stack.pop() {
        let m = &members[k as usize];
        let a = m.action as usize;
        for (s2, _) in pomdp.transitions[a].row(s as usize).iter() {
            for (o, q) in pomdp.observation_probs[a].row(s2 as usize).iter() {
                if q <= 0.0 {
                    continue;
                }
                if let Link::Member(j) = m.links[o as usize] {
                    if !seen[j as usize][s2 as usize] {
                        seen[j as usize][s2 as usize] = true;
                        stack.push((j, s2));
                    }
                }
            }
        }
    }
    for (m, row) in members.iter_mut().zip(&seen) {
        m.support = (0..n_states as u32).filter(|&s| row[s as usize]).collect();
    }
}

/// The values of the controller `members` (one dense vector per member) and
/// a bound on how far they may exceed the exact values; see the module doc.
/// Stops when a sweep changes no entry by more than `tolerance`, or after
/// `max_work` term evaluations (any iterate is sound).
pub fn evaluate(
    pomdp: &Pomdp,
    mags: &Magnitudes,
    lower: &LowerBound,
    members: &[Member],
    tolerance: f64,
    max_work: u64,
) -> (Vec<Vec<f64>>, f64) {
    debug_assert!(pomdp.discount >= 1.0);
    let n = pomdp.n_states();
    // The leaves' vectors (`Link::Vector` resolved to an index into
    // `leaves`, as `Err`; `leaves` holds their positions in the set), their
    // largest entry and error.
    let (mut leaf_amax, mut leaf_err) = (0.0f64, 0.0f64);
    let mut leaves: Vec<usize> = Vec::new();
    let mut index = std::collections::HashMap::new();
    let links: Vec<Vec<Result<usize, usize>>> = members
        .iter()
        .map(|m| {
            m.links
                .iter()
                .map(|link| match *link {
                    Link::Member(j) => Ok(j as usize),
                    Link::Vector(id) => Err(*index.entry(id).or_insert_with(|| {
                        let i = lower
                            .position(id)
                            .expect("a leaf links to a vector in the set");
                        let v = &lower.vectors()[i];
                        leaf_amax = leaf_amax.max(v.amax);
                        leaf_err = leaf_err.max(v.err);
                        leaves.push(i);
                        leaves.len() - 1
                    })),
                })
                .collect()
        })
        .collect();
    let mut x = vec![vec![0.0f64; n]; members.len()];
    let mut next = x.clone();
    let mut err = 0.0f64;
    let mut work = 0u64;
    loop {
        let amax = x.iter().flatten().fold(leaf_amax, |m, v| m.max(v.abs()));
        let mut change = 0.0f64;
        for (k, m) in members.iter().enumerate() {
            let a = m.action as usize;
            let (t, obs, r) = (
                &pomdp.transitions[a],
                &pomdp.observation_probs[a],
                &pomdp.rewards[a],
            );
            for &s in &m.support {
                let mut v = r[s as usize];
                for (s2, p) in t.row(s as usize).iter() {
                    let g: f64 = obs
                        .row(s2 as usize)
                        .iter()
                        .map(|(o, q)| {
                            q * match links[k][o as usize] {
                                Ok(j) => x[j][s2 as usize],
                                Err(l) => lower.column(s2)[leaves[l]],
                            }
                        })
                        .sum();
                    v += p * g;
                    work += 1 + obs.row(s2 as usize).len() as u64;
                }
                change = change.max((v - x[k][s as usize]).abs());
                next[k][s as usize] = v;
            }
        }
        std::mem::swap(&mut x, &mut next);
        err =
            mags.alpha_backup_error(1.0, amax) + mags.mass * err.max(leaf_err) * (1.0 + 4.0 * UNIT);
        if change <= tolerance || work >= max_work {
            break;
        }
    }
    (x, err)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::solver::lower::tests::retry;

    #[test]
    fn a_looping_controller_is_valued_from_below_and_kept_whole() {
        let pomdp = retry();
        let mags = Magnitudes::of(&pomdp);
        let mut set = LowerBound::default();
        let zero = set.push_blind(1, vec![0.0, 0.0], 0.0);
        // Member k goes and, while still `here`, hands over to member
        // k + 1 (mod 3): a loop of three, exact value 1 in `s`.
        let members: Vec<Member> = (0..3)
            .map(|k| Member {
                support: vec![0],
                action: 0,
                links: vec![Link::Member((k + 1) % 3), Link::Vector(zero)],
            })
            .collect();
        let (x, err) = evaluate(&pomdp, &mags, &set, &members, 1e-12, 1_000_000);
        for v in &x {
            assert!(v[0] <= 1.0 + err && v[0] >= 1.0 - 1e-9, "{x:?}");
            assert_eq!(v[1], 0.0, "`done` is outside the supports");
        }
        // Cut short, the value is that of a truncated controller: lower.
        let (y, _) = evaluate(&pomdp, &mags, &set, &members, 0.0, 10);
        assert!(y[0][0] > 0.0 && y[0][0] < 0.9, "{y:?}");
        let actions: Vec<u32> = members.iter().map(|m| m.action).collect();
        let links: Vec<Vec<Link>> = members.iter().map(|m| m.links.clone()).collect();
        let ids = set.push_family(&actions, x, err, &links);
        // Keeping the first member keeps the others (newer vectors, the
        // third reached only through the second) and the leaf, so the plan
        // stays executable.
        set.retain(|id| id == ids[0]);
        assert_eq!(set.len(), 4);
        let policy = set.policy();
        assert_eq!(policy.successors[1], Some(vec![2, 0]));
        assert_eq!(policy.successors[3], Some(vec![1, 0]));
    }
}
