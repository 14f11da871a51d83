//! The upper bound: MDP values, QMDP, FIB and the sawtooth point set.
//!
//! **Why it is sound.** Write `V*` for the optimal value extended to
//! non-negative vectors by `V*(x) = sup_π α_π · x` (sup over policies of
//! their value vectors): it is convex and positively homogeneous, hence
//! subadditive, and Lipschitz with constant `max |α_π|` in the L1 norm.
//! - *MDP values* (γ < 1, [`mdp_values`]): value iteration started from the
//!   constant `max(R, 0) / (1 − γ·mass)` ≥ `V*`. The Bellman operator is
//!   monotone and `V*` is its fixpoint, so every iterate of an upper bound is
//!   an upper bound: stopping early is safe, no residual argument needed. At
//!   γ = 1 the caller's state upper bounds (the product's sound MDP values)
//!   take this place: we never iterate from 0 at γ = 1, where VI from below
//!   stops *under* the true value.
//! - *QMDP* ([`qmdp`]): one Bellman backup `Q(s,a) = R + γ T_a V` of those
//!   state values; `max_a Q_a · b ≥ V*(b)` because full observability only
//!   helps.
//! - *FIB* ([`fib`], Hauskrecht 2000): `Q'(s,a) = R + γ Σ_o max_{a'} Σ_{s'}
//!   T O Q(s',a')`. If `max_a Q_a · b ≥ V*(b)` for all `b` then the same
//!   holds for `Q'` (move `max_{a'}` out of the sum over states), so every
//!   iterate from QMDP is an upper bound, converged or not.
//! - *Sawtooth* ([`UpperBound`], Hauskrecht 2000; the original SARSOP's
//!   upper bound): corner values `c(s) ≥ V*(e_s)` and points `(b_i, v_i)`
//!   with `v_i ≥ V*(b_i)`. The corners may be lowered later, to any
//!   certified value at `e_s` ([`UpperBound::lower_corners`]): the argument
//!   below holds for any such `c`, whatever corners a point's value was
//!   backed up with. For any `y ≥ 0` and `0 ≤ φ ≤ min_s y(s)/b_i(s)`,
//!   subadditivity gives `V*(y) ≤ φ v_i + c · (y − φ b_i)`. A point's value
//!   comes from a backup `max_a [R·b + γ Σ_o p_o U(b_o)]` of this very bound,
//!   which is ≥ `(B V*)(b) = V*(b)` by monotonicity: a backup of a sound
//!   upper bound is sound, at any discount, end components or not. A point's
//!   value is only ever replaced by a smaller backed-up value.
//!
//! **Floating point.** Every stored or returned value includes a margin
//! ([`Magnitudes::upper_margin`], [`Magnitudes::alpha_backup_error`]) that
//! covers the rounding of the computation that produced it: the child
//! beliefs are computed inexactly, so `Σ_o p_o U(b_o)` bounds `V*` of the
//! exact children only up to the L1 distance times the Lipschitz constant,
//! and each sum has its `γₙ` error. `φ` is shrunk by `4u` so that
//! `y − φ b_i ≥ 0` holds exactly, and `c · b_i` is stored rounded down.
//!
//! **Cost.** A sawtooth evaluation is `O(Σ_i min(|b_i|, |y|))` with early
//! exits on support mismatch, over the points whose largest entry is in
//! `y`'s support (an index by that state: the others have `φ = 0`); nodes
//! cache their value and the position in an update log, so a refresh only
//! scans the points that changed since.

use super::belief::{BeliefId, BeliefStore};
use super::rounding::{dot_with_error, l1_up, up, Magnitudes, UNIT};
use crate::model::Pomdp;

/// Sound MDP state values at γ < 1: value iteration from above (see the
/// module doc), stopped when the largest change is below `tolerance`.
pub fn mdp_values(
    pomdp: &Pomdp,
    mags: &Magnitudes,
    tolerance: f64,
    max_iterations: usize,
) -> Vec<f64> {
    let gamma = pomdp.discount;
    debug_assert!(gamma < 1.0);
    let r_max = pomdp
        .rewards
        .iter()
        .flatten()
        .fold(0.0f64, |m, &r| m.max(r));
    let start = up(r_max / (1.0 - gamma * mags.mass).max(f64::MIN_POSITIVE));
    let n = pomdp.n_states();
    let mut v = vec![start; n];
    let mut next = vec![0.0; n];
    for _ in 0..max_iterations {
        let vmax = v.iter().fold(0.0f64, |m, x| m.max(x.abs()));
        let margin = mags.alpha_backup_error(gamma, vmax);
        let mut change = 0.0f64;
        for (s, cell) in next.iter_mut().enumerate() {
            let best = (0..pomdp.n_actions())
                .map(|a| pomdp.rewards[a][s] + gamma * pomdp.transitions[a].row(s).dot(&v))
                .fold(f64::NEG_INFINITY, f64::max);
            // Never above the previous iterate: both are upper bounds.
            *cell = (best + margin).min(v[s]);
            change = change.max(v[s] - *cell);
        }
        std::mem::swap(&mut v, &mut next);
        if change <= tolerance {
            break;
        }
    }
    v
}

/// QMDP action values from sound state values: `Q[a][s] = R + γ T_a V`
/// plus its rounding margin.
pub fn qmdp(pomdp: &Pomdp, mags: &Magnitudes, v: &[f64]) -> Vec<Vec<f64>> {
    let gamma = pomdp.discount;
    let vmax = v.iter().fold(0.0f64, |m, x| m.max(x.abs()));
    let margin = mags.alpha_backup_error(gamma, vmax);
    (0..pomdp.n_actions())
        .map(|a| {
            (0..pomdp.n_states())
                .map(|s| pomdp.rewards[a][s] + gamma * pomdp.transitions[a].row(s).dot(v) + margin)
                .collect()
        })
        .collect()
}

/// FIB iterations from sound action values `q` (see the module doc), until
/// the largest change is below `tolerance` or after `max_iterations`.
pub fn fib(
    pomdp: &Pomdp,
    mags: &Magnitudes,
    mut q: Vec<Vec<f64>>,
    tolerance: f64,
    max_iterations: usize,
) -> Vec<Vec<f64>> {
    let gamma = pomdp.discount;
    let (n_a, n_o) = (pomdp.n_actions(), pomdp.n_observations());
    let mut acc = vec![0.0; n_o * n_a];
    let mut used: Vec<u32> = Vec::new();
    let mut seen = vec![false; n_o];
    for _ in 0..max_iterations {
        let qmax = q.iter().flatten().fold(0.0f64, |m, x| m.max(x.abs()));
        let margin = mags.alpha_backup_error(gamma, qmax);
        let mut next = vec![vec![0.0; pomdp.n_states()]; n_a];
        let mut change = 0.0f64;
        for a in 0..n_a {
            let t = &pomdp.transitions[a];
            let obs = &pomdp.observation_probs[a];
            for s in 0..pomdp.n_states() {
                for (s2, p) in t.row(s).iter() {
                    for (o, po) in obs.row(s2 as usize).iter() {
                        let w = p * po;
                        let o = o as usize;
                        if !seen[o] {
                            seen[o] = true;
                            used.push(o as u32);
                            acc[o * n_a..(o + 1) * n_a].fill(0.0);
                        }
                        for (a2, qa2) in q.iter().enumerate() {
                            acc[o * n_a + a2] += w * qa2[s2 as usize];
                        }
                    }
                }
                let mut future = 0.0;
                for &o in &used {
                    let o = o as usize;
                    seen[o] = false;
                    future += acc[o * n_a..(o + 1) * n_a]
                        .iter()
                        .copied()
                        .fold(f64::NEG_INFINITY, f64::max);
                }
                used.clear();
                let value = pomdp.rewards[a][s] + gamma * future + margin;
                change = change.max((q[a][s] - value).abs());
                next[a][s] = value;
            }
        }
        q = next;
        if change <= tolerance {
            break;
        }
    }
    q
}

/// `max_a Q_a · b` plus its rounding error: the QMDP or FIB bound at `b`.
pub fn action_values_at(q: &[Vec<f64>], b: &[(u32, f64)]) -> f64 {
    q.iter()
        .map(|qa| {
            let (x, e) = dot_with_error(b, qa);
            up(x + e)
        })
        .fold(f64::NEG_INFINITY, f64::max)
}

/// The sawtooth term of point `p` at the belief scattered in `dense`:
/// `c·y + φ (v_i − c·b_i)`, or `None` when `φ = 0`, the point cannot help,
/// or the term is not below `cut`. Since `φ ≤ y(s)/b_i(s)` for the
/// point's largest entry `s` and the gain is negative, the term is at least
/// `c·y + gain · y(s)/b_i(s)`, which is checked before the full ratio scan
/// (skipping a point only ever leaves the bound higher: still sound).
fn term(store: &BeliefStore, dense: &[f64], cy: f64, p: &Point, cut: f64) -> Option<f64> {
    let gain = p.value - p.corner_low;
    let phi_max = p
        .top
        .iter()
        .map(|&(s, q)| dense[s as usize] / q)
        .fold(f64::INFINITY, f64::min);
    if gain >= 0.0 || phi_max <= 0.0 || cy + gain * phi_max >= cut {
        return None;
    }
    // `φ` only decreases along the scan and the term `cy + φ·gain` is
    // monotone in it (so is its rounding): once it reaches `cut`, stop.
    let mut phi = f64::INFINITY;
    for &(s, q) in store.get(p.belief) {
        let x = dense[s as usize];
        if x <= 0.0 {
            return None;
        }
        phi = phi.min(x / q);
        if cy + phi * (1.0 - 4.0 * UNIT) * gain >= cut {
            return None;
        }
    }
    // Only a term below `cut` counts: the result is then the same in any
    // scan order.
    Some(cy + phi * (1.0 - 4.0 * UNIT) * gain)
}

/// One sawtooth point.
#[derive(Clone, Copy, Debug)]
struct Point {
    belief: BeliefId,
    value: f64,
    /// `c · b_i`, rounded down.
    corner_low: f64,
    /// A 64-bit Bloom signature of `b_i`'s support: a point whose support
    /// has a bit outside `y`'s cannot have `φ > 0` at `y`.
    bloom: u64,
    /// `|supp(b_i)|`.
    len: usize,
    /// `b_i`'s largest entries, largest first (fewer when its support is
    /// smaller; repeats then): `φ ≤ y(s)/b_i(s)` for these `s`, which bounds
    /// the point's term from below before the full ratio scan, without
    /// reading the stored belief.
    top: [(u32, f64); TOP],
}

/// Entries of each point kept inline for the pre-check (see `Point::top`).
const TOP: usize = 4;

/// The log entry that marks lowered corners (see [`UpperBound::lower_corners`]).
const RESTART: u32 = u32::MAX;

/// The `TOP` largest entries of `b`, largest first, the last repeated when
/// `b` has fewer.
fn largest(b: &[(u32, f64)]) -> [(u32, f64); TOP] {
    let Some(&first) = b.first() else {
        // No support: `φ = 0` everywhere.
        return [(0, f64::INFINITY); TOP];
    };
    let mut top = [first; TOP];
    let mut sorted: Vec<(u32, f64)> = b.to_vec();
    sorted.sort_by(|x, y| y.1.total_cmp(&x.1));
    for (k, slot) in top.iter_mut().enumerate() {
        *slot = sorted[k.min(sorted.len() - 1)];
    }
    top
}

/// The Bloom signature of a support.
fn bloom(b: &[(u32, f64)]) -> u64 {
    b.iter().fold(0u64, |m, &(s, _)| {
        m | 1u64 << ((s as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15) >> 58)
    })
}

/// Corner values, optional FIB vectors and the sawtooth point set.
#[derive(Clone, Debug)]
pub struct UpperBound {
    corners: Vec<f64>,
    fib: Vec<Vec<f64>>,
    points: Vec<Point>,
    /// Point index of each belief that has one.
    point_of: std::collections::HashMap<BeliefId, u32>,
    /// Indices of points in the order their values were set, and
    /// [`RESTART`] where the corners were lowered.
    log: Vec<u32>,
    /// The log length after its last [`RESTART`]: a value cached before it
    /// is rescanned in full (every point's term changed).
    restart_at: usize,
    /// Indices of points by the state of their largest entry: a point
    /// whose largest entry is outside `y`'s support has no term at `y`, so
    /// a full scan reads only the lists of `y`'s states.
    by_top: Vec<Vec<u32>>,
    mags: Magnitudes,
    /// Scratch: the belief being evaluated, scattered (zero elsewhere).
    dense: std::cell::RefCell<Vec<f64>>,
}

impl UpperBound {
    /// A bound from corner values `c(s) ≥ V*(e_s)` and action vectors `fib`
    /// with `max_a fib_a · b ≥ V*(b)` (may be empty).
    pub fn new(corners: Vec<f64>, fib: Vec<Vec<f64>>, mags: Magnitudes) -> UpperBound {
        let n = corners.len();
        UpperBound {
            corners,
            fib,
            points: Vec::new(),
            point_of: Default::default(),
            log: Vec::new(),
            restart_at: 0,
            by_top: vec![Vec::new(); n],
            mags,
            dense: std::cell::RefCell::new(vec![0.0; n]),
        }
    }

    /// The corner values.
    pub fn corners(&self) -> &[f64] {
        &self.corners
    }

    /// The number of points.
    pub fn n_points(&self) -> usize {
        self.points.len()
    }

    /// The position in the update log: pass it back to
    /// [`UpperBound::value_since`] to scan only what changed.
    pub fn stamp(&self) -> usize {
        self.log.len()
    }

    /// The bound at `y` from corners and FIB only, with margin.
    pub fn base(&self, y: &[(u32, f64)]) -> f64 {
        let (cy, e) = dot_with_error(y, &self.corners);
        let mut v = up(cy + e);
        if !self.fib.is_empty() {
            v = v.min(action_values_at(&self.fib, y));
        }
        v
    }

    /// The bound at `y`, given a value `cached` that was valid when the log
    /// was at `since` (pass `f64::INFINITY, 0` for none).
    pub fn value_since(
        &self,
        store: &BeliefStore,
        y: &[(u32, f64)],
        since: usize,
        cached: f64,
    ) -> f64 {
        let mut v = cached;
        let full = !v.is_finite() || since == 0 || since < self.restart_at;
        if full {
            v = v.min(self.base(y));
        }
        let fresh = self.log.len().saturating_sub(since);
        if fresh == 0 {
            return v;
        }
        let cy: f64 = y.iter().map(|&(s, p)| p * self.corners[s as usize]).sum();
        let margin = self.mags.upper_margin(l1_up(y));
        let y_bloom = bloom(y);
        let mut dense = self.dense.borrow_mut();
        for &(s, p) in y {
            dense[s as usize] = p;
        }
        // Only terms below `best` and below `v − margin` can lower the
        // result: `cut` is the threshold, `best` the least term computed.
        let mut best = f64::INFINITY;
        let mut cut = if v.is_finite() {
            v - margin
        } else {
            f64::INFINITY
        };
        let mut term = |p: &Point| {
            if p.bloom & !y_bloom != 0 || p.len > y.len() {
                return;
            }
            if let Some(x) = term(store, &dense, cy, p, cut) {
                best = best.min(x);
                cut = cut.min(x);
            }
        };
        // The log since `since` (repeats included) or the points indexed by
        // `y`'s states, whichever is shorter.
        let indexed: usize = y.iter().map(|&(s, _)| self.by_top[s as usize].len()).sum();
        if fresh < indexed && !full {
            for &i in &self.log[since..] {
                term(&self.points[i as usize]);
            }
        } else {
            for &(s, _) in y {
                for &i in &self.by_top[s as usize] {
                    term(&self.points[i as usize]);
                }
            }
        }
        for &(s, _) in y {
            dense[s as usize] = 0.0;
        }
        v.min(up(best + margin))
    }

    /// The stored point value of `belief`, if it has one.
    pub fn point_value(&self, belief: BeliefId) -> Option<f64> {
        self.point_of
            .get(&belief)
            .map(|&i| self.points[i as usize].value)
    }

    /// Records `value ≥ V*(belief)` (a backed-up value with its margin):
    /// adds a point or lowers the existing one. Returns whether it changed.
    pub fn set(&mut self, store: &BeliefStore, belief: BeliefId, value: f64) -> bool {
        match self.point_of.get(&belief) {
            Some(&i) => {
                let p = &mut self.points[i as usize];
                if value < p.value {
                    p.value = value;
                    self.log.push(i);
                    true
                } else {
                    false
                }
            }
            None => {
                let b = store.get(belief);
                let (cb, e) = dot_with_error(b, &self.corners);
                let corner_low = cb - e - cb.abs() * 4.0 * UNIT;
                if value >= corner_low {
                    return false;
                }
                let i = self.points.len() as u32;
                let top = largest(b);
                self.by_top[top[0].0 as usize].push(i);
                self.points.push(Point {
                    belief,
                    value,
                    corner_low,
                    bloom: bloom(b),
                    len: b.len(),
                    top,
                });
                self.point_of.insert(belief, i);
                self.log.push(i);
                true
            }
        }
    }

    /// Lowers each corner value to `values[s]` where that is lower (each must
    /// be `≥ V*(e_s)`: a backup of this bound at `e_s`, say) and restates
    /// every point's `c · b_i`, so that every term uses the new corners.
    /// Cached values stay valid (the old corners were sound too); the log's
    /// `RESTART` entry makes the next refresh of each a full scan; nothing
    /// happens when no corner is lower.
    pub fn lower_corners(&mut self, store: &BeliefStore, values: &[f64]) {
        let mut changed = false;
        for (c, &v) in self.corners.iter_mut().zip(values) {
            if v < *c {
                *c = v;
                changed = true;
            }
        }
        if !changed {
            return;
        }
        for p in &mut self.points {
            let b = store.get(p.belief);
            let (cb, e) = dot_with_error(b, &self.corners);
            p.corner_low = cb - e - cb.abs() * 4.0 * UNIT;
        }
        self.log.push(RESTART);
        self.restart_at = self.log.len();
    }

    /// Bytes held (an upper estimate: points, their index, the log, a hash
    /// map entry counted at 48 bytes).
    pub fn bytes(&self) -> usize {
        self.points.capacity() * std::mem::size_of::<Point>()
            + self.points.len() * (48 + 4)
            + self.log.capacity() * 4
            + self.by_top.len() * 24
            + (self.corners.len() + self.fib.iter().map(Vec::len).sum::<usize>()) * 8
    }

    /// The margin to add to a backed-up value at a belief of L1 norm `l1`.
    pub fn margin(&self, l1: f64) -> f64 {
        self.mags.upper_margin(l1)
    }
}
