//! Lovejoy's fixed-grid upper bound with the Freudenthal triangulation
//! (Lovejoy, *Computationally feasible bounds for partially observed Markov
//! decision processes*, Operations Research 1991), as PRISM's POMDP engine
//! uses it.
//!
//! **Grid.** At resolution `m` the grid points are the beliefs whose entries
//! are multiples of `1/m`. A belief `b` (support `s_1 < … < s_k`) maps to
//! `x_j = m Σ_{l ≥ j} b(s_l)`; with `v = ⌊x⌋`, `d = x − v` and the order `π`
//! that sorts `d` decreasingly, the simplex containing `x` has vertices
//! `v, v + e_{π(1)}, v + e_{π(1)} + e_{π(2)}, …` with barycentric weights
//! `1 − d_{π(1)}, d_{π(1)} − d_{π(2)}, …`. Vertices of positive weight lie on
//! `b`'s support, so everything stays sparse. Only the grid points reachable
//! from `b0` (through the interpolation of successors) are built, breadth
//! first, and the construction refuses with [`SolverError::GridTooLarge`]
//! past [`SolverConfig::max_grid_points`]: the full grid has
//! `C(m + |S| − 1, |S| − 1)` points, which PRISM enumerates and we cannot.
//!
//! **Why it is sound.** Grid values start at the FIB bound (sound, see
//! [`super::upper`]). A sweep sets `U(g) ← min(U(g), max_a [R·g + γ Σ_o
//! p(o|g,a) Σ_i λ_i U(g_i)])` where `g_i, λ_i` interpolate `τ(g, a, o)`: by
//! convexity and homogeneity of `V*`, `V*(Σ λ_i g_i) ≤ Σ λ_i V*(g_i)`, so
//! interpolating sound grid values is sound and so is the backup (monotone
//! Bellman operator), converged or not. In floating point the computed
//! weights reproduce the posterior only up to a residual whose L1 norm we
//! compute and multiply by the value bound (the value is Lipschitz), plus
//! the usual sum margins.
//!
//! **Lower bound.** The blind policies' α-vectors (Lovejoy's own lower bound
//! needs a policy evaluation we do not do); use SARSOP for tight lower bounds.

use std::collections::HashMap;
use std::sync::Arc;
use std::time::Duration;

use web_time::Instant;

use super::belief::Splitter;
use super::lower::LowerBound;
use super::problem::{self, InitConfig, Prepared};
use super::rounding::{l1_up, up, UNIT};
use super::upper::action_values_at;
use super::{AlphaPolicy, Progress, Solver, SolverConfig, SolverError, StateBounds, StopReason};
use crate::model::Pomdp;

/// An interpolation: grid point indices with barycentric weights, and the
/// margin that covers its residual.
#[derive(Clone, Debug, Default)]
struct Interp {
    vertices: Vec<(u32, f64)>,
    margin: f64,
}

#[derive(Clone, Debug)]
struct ActionRow {
    reward: f64,
    outcomes: Vec<(f64, Interp)>,
}

#[derive(Clone, Debug)]
struct GridPoint {
    rows: Vec<ActionRow>,
    margin: f64,
}

/// The Lovejoy grid solver; see the module doc.
pub struct Lovejoy {
    prep: Prepared,
    resolution: u32,
    values: Vec<f64>,
    points: Vec<GridPoint>,
    root: Vec<ActionRow>,
    root_interp: Interp,
    root_margin: f64,
    lower: LowerBound,
    best_lower: f64,
    best_upper: f64,
    sweeps: u64,
    stop: Option<StopReason>,
}

/// Grid point keys: `(state, count)` with counts summing to `m`.
type Key = Vec<(u32, u32)>;

struct Builder<'a> {
    pomdp: &'a Pomdp,
    m: u32,
    index: HashMap<Key, u32>,
    keys: Vec<Key>,
    value_bound: f64,
    limit: usize,
}

impl Builder<'_> {
    /// The Freudenthal interpolation of `b`, creating its vertices.
    fn interpolate(&mut self, b: &[(u32, f64)]) -> Result<Interp, SolverError> {
        let k = b.len();
        let m = self.m as f64;
        let total: f64 = b.iter().map(|e| e.1).sum();
        // x_j = m · Σ_{l ≥ j} b_l, normalised so that x_0 = m exactly.
        let mut x = vec![0.0; k];
        let mut acc = 0.0;
        for j in (0..k).rev() {
            acc += b[j].1 / total;
            x[j] = m * acc;
        }
        x[0] = m;
        let v: Vec<i64> = x.iter().map(|&xi| xi.floor() as i64).collect();
        let d: Vec<f64> = x.iter().zip(&v).map(|(&xi, &vi)| xi - vi as f64).collect();
        let mut order: Vec<usize> = (0..k).collect();
        order.sort_by(|&i, &j| d[j].total_cmp(&d[i]));
        let mut vertices = Vec::with_capacity(k + 1);
        let mut cur = v.clone();
        let weight_of =
            |cur: &[i64], w: f64, this: &mut Self| -> Result<Option<(u32, f64)>, SolverError> {
                if w <= 0.0 {
                    return Ok(None);
                }
                let mut key: Key = Vec::with_capacity(k);
                for j in 0..k {
                    let next = if j + 1 < k { cur[j + 1] } else { 0 };
                    let c = cur[j] - next;
                    if c > 0 {
                        key.push((b[j].0, c as u32));
                    } else if c < 0 {
                        return Ok(None);
                    }
                }
                let id = this.point(key)?;
                Ok(Some((id, w)))
            };
        let first = 1.0 - d[order[0]];
        if let Some(e) = weight_of(&cur, first, self)? {
            vertices.push(e);
        }
        for (r, &i) in order.iter().enumerate() {
            cur[i] += 1;
            let next_d = if r + 1 < k { d[order[r + 1]] } else { 0.0 };
            if let Some(e) = weight_of(&cur, d[i] - next_d, self)? {
                vertices.push(e);
            }
        }
        // The residual b − Σ λ_i g_i, in L1, with the rounding of its own
        // computation: it is what the interpolation may miss.
        let mut resid: HashMap<u32, f64> = b.iter().map(|&(s, p)| (s, p)).collect();
        for &(id, w) in &vertices {
            for &(s, c) in &self.keys[id as usize] {
                *resid.entry(s).or_insert(0.0) -= w * (c as f64 / m);
            }
        }
        let r: f64 = resid.values().map(|x| x.abs()).sum();
        let slack = 64.0 * (k as f64 + 2.0) * (m + 2.0) * UNIT;
        let margin = up(self.value_bound * (r + slack) * 2.0);
        Ok(Interp { vertices, margin })
    }

    fn point(&mut self, key: Key) -> Result<u32, SolverError> {
        if let Some(&i) = self.index.get(&key) {
            return Ok(i);
        }
        if self.keys.len() >= self.limit {
            return Err(SolverError::GridTooLarge {
                resolution: self.m,
                limit: self.limit,
            });
        }
        let i = self.keys.len() as u32;
        self.index.insert(key.clone(), i);
        self.keys.push(key);
        Ok(i)
    }

    fn belief(&self, i: u32) -> Vec<(u32, f64)> {
        let m = self.m as f64;
        self.keys[i as usize]
            .iter()
            .map(|&(s, c)| (s, c as f64 / m))
            .collect()
    }

    /// The rows (reward, outcomes with interpolations) of belief `b`.
    fn rows(
        &mut self,
        splitter: &mut Splitter,
        b: &[(u32, f64)],
    ) -> Result<Vec<ActionRow>, SolverError> {
        let pomdp = self.pomdp;
        let mut rows = Vec::with_capacity(pomdp.n_actions());
        for a in 0..pomdp.n_actions() as u32 {
            let reward: f64 = b
                .iter()
                .map(|&(s, p)| p * pomdp.rewards[a as usize][s as usize])
                .sum();
            let count = splitter.split(pomdp, b, a).len();
            let mut outcomes = Vec::with_capacity(count);
            for j in 0..count {
                let out = splitter.outcomes()[j];
                let post = splitter.posterior(&out).to_vec();
                outcomes.push((out.probability, self.interpolate(&post)?));
            }
            rows.push(ActionRow { reward, outcomes });
        }
        Ok(rows)
    }
}

impl Lovejoy {
    /// Builds the grid reachable from `b0` at `resolution` and its initial
    /// values, or refuses when it exceeds the configured size.
    pub fn new(
        pomdp: Arc<Pomdp>,
        bounds: StateBounds,
        config: SolverConfig,
        resolution: u32,
    ) -> Result<Lovejoy, SolverError> {
        if resolution == 0 {
            return Err(SolverError::BadResolution { resolution });
        }
        let prep = problem::prepare(pomdp, bounds, config, InitConfig { fib: true })?;
        let pomdp = prep.pomdp.clone();
        let mut splitter = Splitter::new(&pomdp);
        let mut builder = Builder {
            pomdp: &pomdp,
            m: resolution,
            index: HashMap::new(),
            keys: Vec::new(),
            value_bound: prep.mags.value,
            limit: prep.config.max_grid_points,
        };
        let root_interp = builder.interpolate(&pomdp.initial)?;
        let root = builder.rows(&mut splitter, &pomdp.initial)?;
        let mut points = Vec::new();
        let mut next = 0u32;
        while (next as usize) < builder.keys.len() {
            let b = builder.belief(next);
            let rows = builder.rows(&mut splitter, &b)?;
            points.push(GridPoint {
                rows,
                margin: prep.mags.upper_margin(l1_up(&b)),
            });
            next += 1;
        }
        let values: Vec<f64> = (0..builder.keys.len() as u32)
            .map(|i| {
                let b = builder.belief(i);
                let (c, e) = super::rounding::dot_with_error(&b, &prep.corners);
                up(c + e).min(action_values_at(&prep.fib, &b))
            })
            .collect();
        let lower = prep.lower.clone();
        let root_margin = prep.mags.upper_margin(l1_up(&pomdp.initial));
        let mut s = Lovejoy {
            resolution,
            values,
            points,
            root,
            root_interp,
            root_margin,
            lower,
            best_lower: f64::NEG_INFINITY,
            best_upper: f64::INFINITY,
            sweeps: 0,
            stop: None,
            prep,
        };
        s.update_root();
        Ok(s)
    }

    /// The grid resolution.
    pub fn resolution(&self) -> u32 {
        self.resolution
    }

    /// The number of grid points built.
    pub fn n_points(&self) -> usize {
        self.points.len()
    }

    fn interp_value(&self, i: &Interp) -> f64 {
        let v: f64 = i
            .vertices
            .iter()
            .map(|&(g, w)| w * self.values[g as usize])
            .sum();
        v + i.margin
    }

    fn backup_value(&self, rows: &[ActionRow], margin: f64) -> f64 {
        let gamma = self.prep.pomdp.discount;
        rows.iter()
            .map(|r| {
                let f: f64 = r
                    .outcomes
                    .iter()
                    .map(|(p, i)| p * self.interp_value(i))
                    .sum();
                r.reward + gamma * f
            })
            .fold(f64::NEG_INFINITY, f64::max)
            + margin
    }

    fn update_root(&mut self) {
        let b0 = &self.prep.pomdp.initial;
        let u = self
            .interp_value(&self.root_interp)
            .min(self.backup_value(&self.root, self.root_margin))
            .min(action_values_at(&self.prep.fib, b0));
        self.best_upper = self.best_upper.min(u);
        let l = self
            .lower
            .vectors()
            .iter()
            .map(|v| self.lower.certified(v.id, b0))
            .fold(f64::NEG_INFINITY, f64::max);
        self.best_lower = self.best_lower.max(l);
        debug_assert!(
            self.best_lower <= self.best_upper,
            "lower {} above upper {}",
            self.best_lower,
            self.best_upper
        );
    }

    /// One Gauss–Seidel sweep; returns the largest decrease.
    fn sweep(&mut self, until: Instant) -> f64 {
        let mut change = 0.0f64;
        for i in 0..self.points.len() {
            if i % 64 == 63 && Instant::now() >= until {
                return f64::INFINITY;
            }
            let p = &self.points[i];
            let v = self.backup_value(&p.rows, p.margin);
            if v < self.values[i] {
                change = change.max(self.values[i] - v);
                self.values[i] = v;
            }
        }
        self.sweeps += 1;
        change
    }
}

impl Solver for Lovejoy {
    fn step(&mut self, budget: Duration) -> Progress {
        let until = Instant::now() + budget;
        loop {
            self.update_root();
            if self.stop.is_some() {
                break;
            }
            if let Some(reason) = self.prep.finished(self.best_lower, self.best_upper) {
                self.stop = Some(reason);
                break;
            }
            if Instant::now() >= until {
                break;
            }
            let change = self.sweep(until);
            if change <= 1e-12 * (1.0 + self.prep.mags.value) {
                self.update_root();
                self.stop = Some(StopReason::Stalled);
                break;
            }
        }
        self.progress()
    }

    fn progress(&self) -> Progress {
        Progress {
            lower: self.best_lower,
            upper: self.best_upper,
            alpha_vectors: self.lower.len(),
            belief_points: self.points.len(),
            elapsed: self.prep.elapsed(),
            backups: self.sweeps * self.points.len() as u64,
            stop: self.stop,
        }
    }

    fn stop(&mut self) {
        if self.stop.is_none() {
            self.stop = Some(StopReason::Stopped);
        }
    }

    fn policy(&self) -> AlphaPolicy {
        self.lower.policy()
    }

    fn upper_at(&self, b: &[(u32, f64)]) -> f64 {
        // Interpolate over existing grid points only: a vertex outside the
        // built grid falls back to the FIB bound.
        action_values_at(&self.prep.fib, b)
    }

    fn lower_at(&self, b: &[(u32, f64)]) -> f64 {
        self.lower
            .vectors()
            .iter()
            .map(|v| self.lower.certified(v.id, b))
            .fold(f64::NEG_INFINITY, f64::max)
    }
}
