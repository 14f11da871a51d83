//! Sound bounds on maximal reachability probabilities of an MDP, by interval
//! iteration on the MEC quotient.
//!
//! The fully observable MDP value `V(s) = max_σ Pr^σ_s(◇ target)` bounds the
//! POMDP value from above and initialises the solvers' upper bound, so it must
//! be a *proven* bound, not the fixed point value iteration happens to stop
//! near. Plain value iteration from below converges without telling how far
//! it is; from above it may converge to a wrong fixed point: in an end
//! component outside the target, "value 1" is a fixed point of the Bellman
//! operator. Interval iteration (S. Haddad, B. Monmege, *Reachability in MDPs:
//! refining convergence of value iteration*, RP 2014; C. Baier, J. Klein,
//! L. Leuschner, D. Parker, S. Wunderlich, *Ensuring the reliability of your
//! model checker: interval iteration for Markov decision processes*, CAV 2017)
//! fixes this:
//!
//! 1. `Prob0` and `Prob1` ([`super::reach`]) are fixed exactly at 0 and 1.
//! 2. The maximal end components of the remaining states are collapsed
//!    ([`super::mec`]): a MEC becomes one quotient state whose choices are
//!    the choices of its members that can leave it. Every state of a MEC has
//!    the same value, and the quotient has no end components but the fixed
//!    ones, so the Bellman operator has a unique fixed point.
//! 3. Two Gauss–Seidel sequences run on the quotient: `lower` from 0 and
//!    `upper` from 1. Both are monotone and bracket `V` at every iteration;
//!    they stop when `upper − lower ≤ epsilon` everywhere, or at the cap.
//!
//! **Floating point.** Each backup computes `x = fl(Σ p_i v_i)` in `f64`.
//! With `k` terms, `v_i ∈ [0, 1]` and the row's computed sum `S̃`, the exact
//! backup of the MDP whose rows are normalised to sum 1 differs from `x` by at
//! most `e = |S̃ − 1| + 3 γ_k max(1, S̃)`, `γ_k = k u / (1 − k u)`,
//! `u = 2^-53` (Higham, *Accuracy and Stability of Numerical Algorithms*,
//! §3.1: `|fl(Σ p_i v_i) − Σ p_i v_i| ≤ γ_k Σ p_i v_i`, and normalising
//! moves the value by at most `|S − 1|`). The lower sequence stores
//! `next_down(x − e)`, the upper one `next_up(x + e)` (one ulp absorbs the
//! rounding of that subtraction or addition), each clamped to `[0, 1]` and
//! never moving backwards. By induction every stored lower value is `≤ V`
//! and every upper value `≥ V`, in exact arithmetic, at every iteration: the
//! bounds are sound whether or not the iteration converged. They hold for the
//! model whose transition rows are the stored numbers normalised to sum 1
//! (validation keeps every row within rounding of 1).
//!
//! Cost: one MEC decomposition, then `O(edges)` per sweep.
//!
//! *Alternative rejected*: an exact method (policy iteration with rational
//! linear algebra): exact, but cubic per step on products of 50,000 states.

use super::mec::{maximal_end_components, Mecs};
use super::reach::{prob0_max, prob1_max};
use super::Mdp;
use crate::util::rounding::{next_down, next_up, row_error};

/// Options of [`interval_iteration`].
#[derive(Clone, Debug, PartialEq)]
pub struct IntervalConfig {
    /// Stop when `upper − lower ≤ epsilon` in every state. Default `1e-9`.
    pub epsilon: f64,
    /// Stop after this many Gauss–Seidel sweeps even if not converged (the
    /// bounds are still sound, only wider). Default `100_000`.
    pub max_iterations: usize,
}

impl Default for IntervalConfig {
    fn default() -> IntervalConfig {
        IntervalConfig {
            epsilon: 1e-9,
            max_iterations: 100_000,
        }
    }
}

/// Sound bounds on the maximal reachability probability of every state.
#[derive(Clone, Debug, PartialEq)]
pub struct MdpBounds {
    /// `lower[s] ≤ V(s)`.
    pub lower: Vec<f64>,
    /// `upper[s] ≥ V(s)`.
    pub upper: Vec<f64>,
    /// States with `V(s) = 0` exactly (graph analysis).
    pub prob0: Vec<bool>,
    /// States with `V(s) = 1` exactly (graph analysis).
    pub prob1: Vec<bool>,
    /// The number of quotient states iterated on (neither `Prob0` nor
    /// `Prob1`; a MEC counts once).
    pub quotient_states: usize,
    /// The Gauss–Seidel sweeps done.
    pub iterations: usize,
    /// Whether `upper − lower ≤ epsilon` was reached everywhere.
    pub converged: bool,
}

/// Sound bounds on `max_σ Pr^σ_s(◇ target)` for every state `s` of `mdp`.
pub fn interval_iteration(mdp: &Mdp, target: &[bool], config: &IntervalConfig) -> MdpBounds {
    let n = mdp.n_states();
    let prob0 = prob0_max(mdp, target);
    let prob1 = prob1_max(mdp, target);
    let maybe: Vec<bool> = (0..n).map(|s| !prob0[s] && !prob1[s]).collect();
    let quotient = Quotient::new(mdp, &maybe, &prob1);
    let k = quotient.n_classes;
    // Values of the classes, then ONE and ZERO.
    let mut lo = vec![0.0; k + 2];
    let mut hi = vec![1.0; k + 2];
    lo[k] = 1.0;
    hi[k + 1] = 0.0;

    let mut iterations = 0;
    let mut converged = k == 0;
    while !converged && iterations < config.max_iterations {
        iterations += 1;
        let mut changed = false;
        let mut width: f64 = 0.0;
        for &x in &quotient.order {
            let x = x as usize;
            let (mut best_lo, mut best_hi) = (0.0f64, 0.0f64);
            for c in quotient.choices(x) {
                let (succ, prob) = quotient.entries(c);
                let (mut sl, mut sh) = (0.0, 0.0);
                for (&t, &p) in succ.iter().zip(prob) {
                    sl += p * lo[t as usize];
                    sh += p * hi[t as usize];
                }
                let e = quotient.error[c];
                best_lo = best_lo.max(next_down(sl - e));
                best_hi = best_hi.max(next_up(sh + e));
            }
            changed |= tighten(&mut lo[x], &mut hi[x], best_lo, best_hi);
            width = width.max(hi[x] - lo[x]);
        }
        converged = width <= config.epsilon;
        if !changed {
            break;
        }
    }

    let value = |s: usize, v: &[f64]| -> f64 {
        if prob1[s] {
            1.0
        } else if prob0[s] {
            0.0
        } else {
            v[quotient.class[s] as usize]
        }
    };
    let lower = (0..n).map(|s| value(s, &lo)).collect();
    let upper = (0..n).map(|s| value(s, &hi)).collect();
    debug_assert!((0..n).all(|s| value(s, &lo) <= value(s, &hi)));
    MdpBounds {
        lower,
        upper,
        prob0,
        prob1,
        quotient_states: k,
        iterations,
        converged,
    }
}

/// Sound bounds on `Σ_s b(s) · V(s)` given per-state bounds, with `b`
/// normalised to sum 1 (the same floating-point argument as the backups;
/// exact when all the lower bounds are 1 or all the upper bounds 0).
pub fn sound_expectation(b: &[(u32, f64)], lower: &[f64], upper: &[f64]) -> (f64, f64) {
    let (mut sum, mut sl, mut sh) = (0.0, 0.0, 0.0);
    for &(s, p) in b {
        sum += p;
        sl += p * lower[s as usize];
        sh += p * upper[s as usize];
    }
    let e = row_error(b.len(), sum);
    // A normalised average of equal values is that value exactly.
    let all = |v: &[f64], x: f64| b.iter().all(|&(s, _)| v[s as usize] == x);
    let lo = if all(lower, 1.0) {
        1.0
    } else {
        next_down(sl - e).clamp(0.0, 1.0)
    };
    let hi = if all(upper, 0.0) {
        0.0
    } else {
        next_up(sh + e).clamp(0.0, 1.0)
    };
    (lo, hi)
}

/// Moves `[lo, hi]` to the backed-up `[new_lo, new_hi]` (clamped to
/// `[0, 1]`) where that is narrower, never backwards: whether it moved.
pub(crate) fn tighten(lo: &mut f64, hi: &mut f64, new_lo: f64, new_hi: f64) -> bool {
    let (new_lo, new_hi) = (new_lo.clamp(0.0, 1.0), new_hi.clamp(0.0, 1.0));
    let mut moved = false;
    if new_lo > *lo {
        *lo = new_lo;
        moved = true;
    }
    if new_hi < *hi {
        *hi = new_hi;
        moved = true;
    }
    moved
}

/// The MEC quotient of the `maybe` states: classes `0..n_classes`, then the
/// fixed classes ONE (`n_classes`) and ZERO (`n_classes + 1`).
struct Quotient {
    n_classes: usize,
    /// The class of each `maybe` state.
    class: Vec<u32>,
    /// `choice_offsets[x]..choice_offsets[x + 1]`: the choices of class `x`.
    choice_offsets: Vec<usize>,
    entry_offsets: Vec<usize>,
    succ: Vec<u32>,
    prob: Vec<f64>,
    /// The floating-point error bound of each choice's backup.
    error: Vec<f64>,
    /// The sweep order: classes by backward distance from the target.
    order: Vec<u32>,
}

impl Quotient {
    fn new(mdp: &Mdp, maybe: &[bool], prob1: &[bool]) -> Quotient {
        let n = mdp.n_states();
        let mecs = maximal_end_components(mdp, maybe);
        let mut class = vec![u32::MAX; n];
        let mut members: Vec<Vec<u32>> = mecs.members();
        for (s, m) in maybe.iter().enumerate() {
            if !*m {
                continue;
            }
            if mecs.component[s] == Mecs::NONE {
                class[s] = members.len() as u32;
                members.push(vec![s as u32]);
            } else {
                class[s] = mecs.component[s];
            }
        }
        let k = members.len();
        let one = k as u32;
        let zero = k as u32 + 1;
        let class_of = |t: u32| -> u32 {
            let t = t as usize;
            if prob1[t] {
                one
            } else if maybe[t] {
                class[t]
            } else {
                zero
            }
        };
        let mut q = Quotient {
            n_classes: k,
            class: Vec::new(),
            choice_offsets: vec![0],
            entry_offsets: vec![0],
            succ: Vec::new(),
            prob: Vec::new(),
            error: Vec::new(),
            order: Vec::new(),
        };
        for states in &members {
            for &s in states {
                for c in mdp.choices(s as usize) {
                    if mecs.stays[c] {
                        continue;
                    }
                    let probs = mdp.probabilities(c);
                    q.error
                        .push(row_error(probs.len(), probs.iter().sum::<f64>()));
                    for (&t, &p) in mdp.successors(c).iter().zip(probs) {
                        let ct = class_of(t);
                        if ct != zero {
                            q.succ.push(ct);
                            q.prob.push(p);
                        }
                    }
                    q.entry_offsets.push(q.succ.len());
                }
            }
            q.choice_offsets.push(q.error.len());
        }
        q.order = sweep_order(mdp, maybe, prob1, &class, k);
        q.class = class;
        q
    }

    fn choices(&self, x: usize) -> std::ops::Range<usize> {
        self.choice_offsets[x]..self.choice_offsets[x + 1]
    }

    fn entries(&self, c: usize) -> (&[u32], &[f64]) {
        let r = self.entry_offsets[c]..self.entry_offsets[c + 1];
        (&self.succ[r.clone()], &self.prob[r])
    }
}

/// Classes in order of first discovery by a backward search from `Prob1`, so
/// that a sweep sees values near the target first; classes the search misses
/// (none, since they are not `Prob0`) come last.
fn sweep_order(mdp: &Mdp, maybe: &[bool], prob1: &[bool], class: &[u32], k: usize) -> Vec<u32> {
    let n = mdp.n_states();
    let mut seen_state = prob1.to_vec();
    let mut seen_class = vec![false; k];
    let mut order = Vec::with_capacity(k);
    let mut queue: std::collections::VecDeque<u32> =
        (0..n as u32).filter(|&s| prob1[s as usize]).collect();
    while let Some(s) = queue.pop_front() {
        for &c in mdp.predecessors(s as usize) {
            let t = mdp.state_of(c as usize) as usize;
            if seen_state[t] || !maybe[t] {
                continue;
            }
            seen_state[t] = true;
            queue.push_back(t as u32);
            let x = class[t] as usize;
            if !seen_class[x] {
                seen_class[x] = true;
                order.push(x as u32);
            }
        }
    }
    order.extend((0..k as u32).filter(|&x| !seen_class[x as usize]));
    order
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::graph::tests::mdp;

    #[test]
    fn picks_the_better_gamble() {
        // 0 -a-> {1: 0.3, 2: 0.7}, 0 -b-> {1: 0.6, 3: 0.4}; 1 target,
        // 2 and 3 sinks. V(0) = 0.6.
        let m = mdp(
            4,
            &[
                (0, 0, &[(1, 0.3), (2, 0.7)]),
                (0, 1, &[(1, 0.6), (3, 0.4)]),
                (1, 0, &[(1, 1.0)]),
                (2, 0, &[(2, 1.0)]),
                (3, 0, &[(3, 1.0)]),
            ],
        );
        let b = interval_iteration(&m, &[false, true, false, false], &IntervalConfig::default());
        assert!(b.converged);
        assert!(b.lower[0] <= 0.6 && 0.6 <= b.upper[0]);
        assert!(b.upper[0] - b.lower[0] < 1e-12);
        assert_eq!(b.upper[2], 0.0);
        assert_eq!(b.lower[1], 1.0);
    }

    #[test]
    fn end_component_outside_the_target_is_collapsed() {
        // States 0 and 1 form an end component (a: 0 -> 1, a: 1 -> 0); each
        // can also leave: 0 -b-> {2: 1/3, 3: 2/3}, 1 -b-> {2: 1/4, 3: 3/4}.
        // 2 target, 3 sink. V(0) = V(1) = 1/3. Value iteration from above
        // keeps 1 on {0, 1} forever: 1 = max(1, ...) is a fixed point.
        let m = mdp(
            4,
            &[
                (0, 0, &[(1, 1.0)]),
                (0, 1, &[(2, 1.0 / 3.0), (3, 2.0 / 3.0)]),
                (1, 0, &[(0, 1.0)]),
                (1, 1, &[(2, 0.25), (3, 0.75)]),
                (2, 0, &[(2, 1.0)]),
                (3, 0, &[(3, 1.0)]),
            ],
        );
        let target = [false, false, true, false];
        let b = interval_iteration(&m, &target, &IntervalConfig::default());
        assert!(b.converged);
        assert_eq!(b.quotient_states, 1);
        for s in 0..2 {
            assert!(b.lower[s] <= 1.0 / 3.0 && 1.0 / 3.0 <= b.upper[s]);
            assert!(b.upper[s] - b.lower[s] <= 1e-9);
        }
    }

    #[test]
    fn slow_geometric_convergence_still_brackets() {
        // 0 -a-> {0: 0.99, 1: 0.005, 2: 0.005}: V(0) = 1/2, and 0 alone is no
        // end component (its only choice can leave).
        let m = mdp(
            3,
            &[
                (0, 0, &[(0, 0.99), (1, 0.005), (2, 0.005)]),
                (1, 0, &[(1, 1.0)]),
                (2, 0, &[(2, 1.0)]),
            ],
        );
        let b = interval_iteration(&m, &[false, true, false], &IntervalConfig::default());
        assert!(b.converged, "{} iterations", b.iterations);
        assert!(b.lower[0] <= 0.5 && 0.5 <= b.upper[0]);
        assert!(b.upper[0] - b.lower[0] <= 1e-9);
        // Capped early: still sound, just wider.
        let capped = IntervalConfig {
            max_iterations: 10,
            ..IntervalConfig::default()
        };
        let b = interval_iteration(&m, &[false, true, false], &capped);
        assert!(!b.converged);
        assert!(b.lower[0] <= 0.5 && 0.5 <= b.upper[0]);
        assert!(b.upper[0] - b.lower[0] > 0.1);
    }

    #[test]
    fn expectation_is_outward_rounded() {
        let (lo, hi) = sound_expectation(&[(0, 0.5), (1, 0.5)], &[0.2, 0.4], &[0.2, 0.4]);
        assert!(lo < 0.3 && 0.3 < hi);
        assert!(hi - lo < 1e-14);
    }
}
