//! Lovejoy's fixed-grid upper bound with the Freudenthal triangulation
//! (Lovejoy, *Computationally feasible bounds for partially observed Markov
//! decision processes*, Operations Research 1991), as PRISM's POMDP engine
//! uses it (Norman, Parker and Zou, *Verification and control of partially
//! observable probabilistic systems*, Real-Time Systems 2017).
//!
//! **Grid.** At resolution `m` the grid points are the beliefs whose entries
//! are multiples of `1/m`. A belief `b` (support `s_1 < … < s_k`) maps to
//! `x_j = m Σ_{l ≥ j} b(s_l)`; with `v = ⌊x⌋`, `d = x − v` and the order `π`
//! that sorts `d` decreasingly, the simplex containing `x` has vertices
//! `v, v + e_{π(1)}, v + e_{π(1)} + e_{π(2)}, …` with barycentric weights
//! `1 − d_{π(1)}, d_{π(1)} − d_{π(2)}, …` ([`freudenthal`]). Vertices of
//! positive weight lie on `b`'s support, so everything stays sparse. Only
//! the grid points reachable from `b0` (through the interpolation of
//! successors) are built, breadth first; the full grid has
//! `C(m + |S| − 1, |S| − 1)` points, which PRISM enumerates and we cannot.
//!
//! **Why it is sound.** Every grid value starts at a sound bound, the
//! minimum of the corner interpolation `c · g` and FIB (see
//! [`super::upper`]). A sweep sets `U(g) ← min(U(g), max_a [R·g + γ Σ_o
//! p(o|g,a) Σ_i λ_i U(g_i)])` where `g_i, λ_i` interpolate `τ(g, a, o)`. `V*`
//! extended to non-negative vectors is convex and positively homogeneous
//! (sublinear), so `V*(Σ λ_i g_i) ≤ Σ λ_i V*(g_i)` for any `λ ≥ 0`:
//! interpolating sound grid values is sound, and so is the backup (the
//! Bellman operator is monotone and `V*` is its fixpoint), at γ < 1 and at
//! γ = 1 alike, converged or not, because every value only ever decreases
//! from a sound one. A grid point that was created but not yet expanded
//! (construction cut by the timeout) keeps its initial value, which is
//! sound. In floating point the computed weights reproduce the posterior
//! only up to a residual whose L1 norm we compute and multiply by the value
//! bound (`V*` is Lipschitz in L1 with that constant), plus the rounding of
//! the weighted sums ([`super::rounding`]).
//!
//! **Why it can stay at FIB.** The bound at `b0` is the minimum of FIB, the
//! interpolation at `b0` and one backup at `b0`. The interpolation of a
//! convex function lies *above* it, so a coarse grid loses to FIB whenever
//! its grid values are not well below FIB's: on the grid world of Figure 1
//! (34 product states, `b0` uniform over 10 of them) the grid's own bound
//! at `b0` is above FIB's for every resolution we can build (see
//! `docs/results.md`); [`Lovejoy::parts`] reports the candidates.
//!
//! **Cost.** Construction is `|A|` splits and `|A| · |O|` interpolations
//! (`O(k log k)` each, `k` the posterior's support) per grid point, and
//! honours the timeout; the grid is stored flat (row, outcome and vertex
//! arrays, about 2.8 KB a point on the Figure 1 grid world) and the
//! construction refuses with [`SolverError::GridTooLarge`] past
//! [`SolverConfig::max_grid_points`]. A sweep is one pass over that storage;
//! a sweep cut by a step's budget resumes where it stopped. The rejected
//! alternative, PRISM's enumeration of the whole grid, is hopeless at
//! `|S| = 34` (3.3 million points at m = 6).
//!
//! **Lower bound.** The blind policies' α-vectors (Lovejoy's own lower bound
//! needs a policy evaluation we do not do); use SARSOP for tight lower bounds.

use std::collections::HashMap;
use std::hash::{BuildHasherDefault, Hasher};
use std::sync::Arc;
use std::time::Duration;

use super::belief::Splitter;
use super::lower::LowerBound;
use super::problem::{self, InitConfig, Prepared};
use super::rounding::{dot_with_error, l1_up, up, UNIT};
use super::run::{Counters, Method, Run, Work};
use super::upper::action_values_at;
use super::{AlphaPolicy, Progress, Solver, SolverConfig, SolverError, StateBounds};
use crate::model::Pomdp;

/// Scratch memory of [`freudenthal`].
#[derive(Clone, Debug, Default)]
pub struct Scratch {
    x: Vec<f64>,
    d: Vec<f64>,
    cur: Vec<i64>,
    order: Vec<usize>,
    resid: Vec<f64>,
    key: Vec<(u32, u32)>,
}

/// The Freudenthal interpolation of `b` (sorted by state, positive entries,
/// sum about 1) at resolution `m ≥ 1`: calls `vertex(key, λ)` for every
/// vertex of the simplex containing `b` with weight `λ > 0`, where `key`
/// lists `(state, count)` with positive counts summing to `m` (the grid point
/// `count / m`), and returns the L1 norm of the residual `b − Σ λ_i g_i` as
/// computed (its own rounding is the caller's to cover). Stops at the first
/// error of `vertex`.
pub fn freudenthal<E>(
    b: &[(u32, f64)],
    m: u32,
    scratch: &mut Scratch,
    mut vertex: impl FnMut(&[(u32, u32)], f64) -> Result<(), E>,
) -> Result<f64, E> {
    let k = b.len();
    let mf = m as f64;
    let total: f64 = b.iter().map(|e| e.1).sum();
    let Scratch {
        x,
        d,
        cur,
        order,
        resid,
        key,
    } = scratch;
    // x_j = m · Σ_{l ≥ j} b_l, normalised so that x_0 = m exactly; the
    // suffix sums make x non-increasing in floating point too.
    x.clear();
    x.resize(k, 0.0);
    let mut acc = 0.0;
    for j in (0..k).rev() {
        acc += b[j].1 / total;
        x[j] = mf * acc;
    }
    if k > 0 {
        x[0] = mf;
    }
    cur.clear();
    cur.extend(x.iter().map(|&xi| xi.floor() as i64));
    d.clear();
    d.extend(x.iter().zip(cur.iter()).map(|(&xi, &vi)| xi - vi as f64));
    order.clear();
    order.extend(0..k);
    order.sort_by(|&i, &j| d[j].total_cmp(&d[i]));
    resid.clear();
    resid.extend(b.iter().map(|e| e.1));
    // The vertex `cur` with weight `w`: counts `cur_j − cur_{j+1}` on the
    // support (a vertex of positive weight never has a negative count).
    let mut emit = |cur: &[i64], w: f64, resid: &mut [f64]| -> Result<(), E> {
        if w <= 0.0 {
            return Ok(());
        }
        key.clear();
        for j in 0..k {
            let next = if j + 1 < k { cur[j + 1] } else { 0 };
            let c = cur[j] - next;
            if c > 0 {
                key.push((b[j].0, c as u32));
                resid[j] -= w * (c as f64 / mf);
            }
        }
        vertex(key, w)
    };
    if k > 0 {
        emit(cur, 1.0 - d[order[0]], resid)?;
    }
    for r in 0..k {
        let i = order[r];
        cur[i] += 1;
        let next_d = if r + 1 < k { d[order[r + 1]] } else { 0.0 };
        emit(cur, d[i] - next_d, resid)?;
    }
    Ok(resid.iter().map(|r| r.abs()).sum())
}

/// A hasher that passes a 64-bit key through (the keys are already mixed).
#[derive(Clone, Copy, Debug, Default)]
struct PassThrough(u64);

impl Hasher for PassThrough {
    fn finish(&self) -> u64 {
        self.0
    }

    fn write(&mut self, bytes: &[u8]) {
        for &b in bytes {
            self.0 = (self.0.rotate_left(8) ^ b as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15);
        }
    }

    fn write_u64(&mut self, x: u64) {
        self.0 = x;
    }
}

/// A 64-bit hash of a grid key.
fn hash_key(key: &[(u32, u32)]) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for &(s, c) in key {
        h = (h.rotate_left(5) ^ (((s as u64) << 32) | c as u64))
            .wrapping_mul(0x517c_c1b7_2722_0a95);
    }
    h ^ (h >> 29)
}

/// The grid points: their keys stored flat and a hash index.
#[derive(Clone, Debug, Default)]
struct Points {
    /// Key entries of all points, point `i` at `start[i]..start[i + 1]`.
    entries: Vec<(u32, u32)>,
    start: Vec<u32>,
    /// Hash → the newest point with that hash; `chain` links to older ones.
    index: HashMap<u64, u32, BuildHasherDefault<PassThrough>>,
    chain: Vec<u32>,
}

const NONE: u32 = u32::MAX;

impl Points {
    fn new() -> Points {
        Points {
            start: vec![0],
            ..Points::default()
        }
    }

    fn len(&self) -> usize {
        self.start.len() - 1
    }

    fn key(&self, i: u32) -> &[(u32, u32)] {
        &self.entries[self.start[i as usize] as usize..self.start[i as usize + 1] as usize]
    }

    fn find(&self, key: &[(u32, u32)], h: u64) -> Option<u32> {
        let mut i = *self.index.get(&h)?;
        while i != NONE {
            if self.key(i) == key {
                return Some(i);
            }
            i = self.chain[i as usize];
        }
        None
    }

    /// The point of `key`, and whether it is new.
    fn intern(&mut self, key: &[(u32, u32)]) -> (u32, bool) {
        let h = hash_key(key);
        if let Some(i) = self.find(key, h) {
            return (i, false);
        }
        let i = self.len() as u32;
        self.entries.extend_from_slice(key);
        self.start.push(self.entries.len() as u32);
        let older = self.index.insert(h, i).unwrap_or(NONE);
        self.chain.push(older);
        (i, true)
    }

    /// The belief of point `i` at resolution `m`.
    fn belief(&self, i: u32, m: u32, out: &mut Vec<(u32, f64)>) {
        out.clear();
        out.extend(self.key(i).iter().map(|&(s, c)| (s, c as f64 / m as f64)));
    }
}

/// Backup rows stored flat: per row (a point and an action) its reward and
/// outcomes, per outcome its probability, margin and interpolation vertices.
#[derive(Clone, Debug, Default)]
struct Rows {
    reward: Vec<f64>,
    /// Row `r`'s outcomes are `row_end[r - 1]..row_end[r]`.
    row_end: Vec<u32>,
    prob: Vec<f64>,
    margin: Vec<f64>,
    /// Outcome `o`'s vertices are `out_end[o - 1]..out_end[o]`.
    out_end: Vec<u32>,
    vertex: Vec<u32>,
    weight: Vec<f64>,
}

impl Rows {
    fn outcomes(&self, r: usize) -> std::ops::Range<usize> {
        let lo = if r == 0 {
            0
        } else {
            self.row_end[r - 1] as usize
        };
        lo..self.row_end[r] as usize
    }

    fn vertices(&self, o: usize) -> std::ops::Range<usize> {
        let lo = if o == 0 {
            0
        } else {
            self.out_end[o - 1] as usize
        };
        lo..self.out_end[o] as usize
    }
}

/// The interpolation of one belief: vertices with weights and the margin
/// that covers its residual and rounding.
#[derive(Clone, Debug, Default)]
struct Interp {
    vertices: Vec<(u32, f64)>,
    margin: f64,
}

/// What the bound at `b0` is made of (the bound is the minimum of
/// `interpolation`, `backup` and `fib`) and how far the grid has come.
#[derive(Clone, Debug, PartialEq)]
pub struct RootParts {
    /// `Σ λ_i U(g_i) + margin` over the vertices `g_i` of `b0`'s simplex.
    pub interpolation: f64,
    /// The backup at `b0` of the interpolated successor values.
    pub backup: f64,
    /// The FIB bound at `b0`.
    pub fib: f64,
    /// Grid points whose value is below its initial (corner and FIB) value.
    pub improved: usize,
    /// Complete sweeps done.
    pub sweeps: u64,
    /// Seconds spent building the grid.
    pub build_seconds: f64,
}

/// The Lovejoy grid solver; see the module doc. The [`Grid`] in the
/// shared step loop, with the grid's own queries.
pub struct Lovejoy {
    run: Run<Grid>,
}

/// The grid and its values: the `Method` behind [`Lovejoy`].
pub struct Grid {
    prep: Prepared,
    resolution: u32,
    points: Points,
    /// Grid values, one per point.
    values: Vec<f64>,
    /// The initial values (corners and FIB), kept for [`Lovejoy::parts`].
    initial: Vec<f64>,
    /// Rows of the expanded points: point `i < expanded` has rows
    /// `i·|A|..(i+1)·|A|`.
    rows: Rows,
    /// Backup margin of each expanded point.
    point_margin: Vec<f64>,
    expanded: usize,
    root: Rows,
    root_interp: Interp,
    root_margin: f64,
    lower: LowerBound,
    sweeps: u64,
    /// The next point of the current sweep, and the sweep's largest decrease
    /// so far.
    cursor: usize,
    sweep_change: f64,
    /// Seconds spent building the grid.
    build_seconds: f64,
}

/// Builds interpolations, creating grid points and their initial values.
struct Builder<'a> {
    prep: &'a Prepared,
    m: u32,
    limit: usize,
    scratch: Scratch,
    belief: Vec<(u32, f64)>,
}

impl Builder<'_> {
    /// The initial value of the grid point with belief `g`.
    fn initial_value(&self, g: &[(u32, f64)]) -> f64 {
        let (c, e) = dot_with_error(g, &self.prep.corners);
        up(c + e).min(action_values_at(&self.prep.fib, g))
    }

    /// The margin of an interpolation of a `k`-entry belief with residual
    /// `r`: the Lipschitz term and the rounding of the residual and of the
    /// weighted sum.
    fn margin(&self, k: usize, r: f64) -> f64 {
        let slack = 64.0 * (k as f64 + 2.0) * (self.m as f64 + 2.0) * UNIT;
        up(self.prep.mags.value * (r + slack) * 2.0)
    }

    /// Interpolates `b`, appending the vertices to `vertex`/`weight` and
    /// interning new grid points (with their initial values).
    fn interpolate(
        &mut self,
        b: &[(u32, f64)],
        points: &mut Points,
        values: &mut Vec<f64>,
        out: &mut Vec<(u32, f64)>,
    ) -> Result<f64, SolverError> {
        let (m, limit) = (self.m, self.limit);
        let mut scratch = std::mem::take(&mut self.scratch);
        let mut belief = std::mem::take(&mut self.belief);
        let r = freudenthal(b, m, &mut scratch, |key, w| {
            let (id, new) = points.intern(key);
            if new {
                if points.len() > limit {
                    return Err(SolverError::GridTooLarge {
                        resolution: m,
                        limit,
                    });
                }
                points.belief(id, m, &mut belief);
                values.push(self.initial_value(&belief));
            }
            out.push((id, w));
            Ok(())
        });
        self.scratch = scratch;
        self.belief = belief;
        Ok(self.margin(b.len(), r?))
    }

    /// Appends the rows (one per action) of belief `b` to `rows`.
    fn rows(
        &mut self,
        splitter: &mut Splitter,
        b: &[(u32, f64)],
        points: &mut Points,
        values: &mut Vec<f64>,
        rows: &mut Rows,
    ) -> Result<(), SolverError> {
        let prep = self.prep;
        let pomdp = &*prep.pomdp;
        let mut post = Vec::new();
        let mut vs = Vec::new();
        for a in 0..pomdp.n_actions() as u32 {
            let reward: f64 = b
                .iter()
                .map(|&(s, p)| p * pomdp.rewards[a as usize][s as usize])
                .sum();
            let count = splitter.split(pomdp, b, a).len();
            for j in 0..count {
                let out = splitter.outcomes()[j];
                post.clear();
                post.extend_from_slice(splitter.posterior(&out));
                vs.clear();
                let margin = self.interpolate(&post, points, values, &mut vs)?;
                rows.prob.push(out.probability);
                rows.margin.push(margin);
                for &(id, w) in &vs {
                    rows.vertex.push(id);
                    rows.weight.push(w);
                }
                rows.out_end
                    .push(index_u32(rows.vertex.len(), self.m, self.limit)?);
            }
            rows.reward.push(reward);
            rows.row_end
                .push(index_u32(rows.prob.len(), self.m, self.limit)?);
        }
        Ok(())
    }
}

/// `n` as a `u32` index, or the grid-size error when storage outgrows it.
fn index_u32(n: usize, resolution: u32, limit: usize) -> Result<u32, SolverError> {
    u32::try_from(n).map_err(|_| SolverError::GridTooLarge { resolution, limit })
}

impl Lovejoy {
    /// Builds the grid reachable from `b0` at `resolution` and its initial
    /// values, or refuses when it exceeds the configured size. Construction
    /// stops at the timeout: the points not yet expanded keep their
    /// (sound) initial values and the first [`Solver::step`] reports
    /// [`super::StopReason::Timeout`].
    pub fn new(
        pomdp: Arc<Pomdp>,
        bounds: StateBounds,
        config: SolverConfig,
        resolution: u32,
    ) -> Result<Lovejoy, SolverError> {
        Ok(Lovejoy {
            run: Run::new(Grid::new(pomdp, bounds, config, resolution)?),
        })
    }

    fn grid(&self) -> &Grid {
        self.run.method()
    }

    /// The grid resolution.
    pub fn resolution(&self) -> u32 {
        self.grid().resolution
    }

    /// The number of grid points built.
    pub fn n_points(&self) -> usize {
        self.grid().points.len()
    }

    /// Whether every grid point was expanded (the construction was not cut
    /// by the timeout).
    pub fn complete(&self) -> bool {
        self.grid().expanded == self.grid().points.len()
    }

    /// The candidates for the bound at `b0`, to tell a coarse grid from a
    /// defect: see [`RootParts`].
    pub fn parts(&self) -> RootParts {
        self.grid().parts()
    }

    /// The grid's value at `b` (interpolated, with margin) when every
    /// vertex of `b`'s simplex is a grid point.
    pub fn grid_value_at(&self, b: &[(u32, f64)]) -> Option<f64> {
        self.grid().grid_value_at(b)
    }
}

impl Solver for Lovejoy {
    fn step(&mut self, budget: Duration) -> Progress {
        self.run.step(budget)
    }

    fn progress(&self) -> Progress {
        self.run.progress()
    }

    fn stop(&mut self) {
        self.run.stop()
    }

    fn policy(&self) -> AlphaPolicy {
        self.run.policy()
    }

    fn upper_at(&self, b: &[(u32, f64)]) -> f64 {
        self.run.upper_at(b)
    }

    fn lower_at(&self, b: &[(u32, f64)]) -> f64 {
        self.run.lower_at(b)
    }
}

impl Grid {
    /// See [`Lovejoy::new`].
    pub(crate) fn new(
        pomdp: Arc<Pomdp>,
        bounds: StateBounds,
        config: SolverConfig,
        resolution: u32,
    ) -> Result<Grid, SolverError> {
        if resolution == 0 {
            return Err(SolverError::BadResolution { resolution });
        }
        let prep = problem::prepare(pomdp, bounds, config, InitConfig { fib: true })?;
        let pomdp = prep.pomdp.clone();
        let n_a = pomdp.n_actions();
        let mut splitter = Splitter::new(&pomdp);
        let mut builder = Builder {
            prep: &prep,
            m: resolution,
            limit: prep.config.max_grid_points,
            scratch: Scratch::default(),
            belief: Vec::new(),
        };
        let mut points = Points::new();
        let mut values = Vec::new();
        let build = super::run::Clock::stopwatch();
        let mut root_interp = Interp::default();
        root_interp.margin = builder.interpolate(
            &pomdp.initial,
            &mut points,
            &mut values,
            &mut root_interp.vertices,
        )?;
        let mut root = Rows::default();
        builder.rows(
            &mut splitter,
            &pomdp.initial,
            &mut points,
            &mut values,
            &mut root,
        )?;
        let mut rows = Rows::default();
        let mut point_margin = Vec::new();
        let mut b = Vec::new();
        while point_margin.len() < points.len() {
            if point_margin.len() % 256 == 255 && prep.clock.expired() {
                break;
            }
            let i = point_margin.len() as u32;
            points.belief(i, resolution, &mut b);
            builder.rows(&mut splitter, &b, &mut points, &mut values, &mut rows)?;
            point_margin.push(prep.mags.upper_margin(l1_up(&b)));
        }
        debug_assert_eq!(rows.reward.len(), point_margin.len() * n_a);
        let expanded = point_margin.len();
        let build_seconds = build.seconds();
        let root_margin = prep.mags.upper_margin(l1_up(&pomdp.initial));
        let lower = prep.lower.clone();
        Ok(Grid {
            resolution,
            initial: values.clone(),
            values,
            points,
            rows,
            point_margin,
            expanded,
            root,
            root_interp,
            root_margin,
            lower,
            sweeps: 0,
            cursor: 0,
            sweep_change: 0.0,
            build_seconds,
            prep,
        })
    }

    fn parts(&self) -> RootParts {
        let b0 = &self.prep.pomdp.initial;
        RootParts {
            interpolation: self.interp_value(&self.root_interp),
            backup: self.backup_value(&self.root, 0, self.root_margin),
            fib: action_values_at(&self.prep.fib, b0),
            improved: (0..self.values.len())
                .filter(|&i| self.values[i] < self.initial[i])
                .count(),
            sweeps: self.sweeps,
            build_seconds: self.build_seconds,
        }
    }

    fn grid_value_at(&self, b: &[(u32, f64)]) -> Option<f64> {
        if b.is_empty() {
            return None;
        }
        let mut scratch = Scratch::default();
        let mut sum = 0.0;
        let r = freudenthal(b, self.resolution, &mut scratch, |key, w| {
            let id = self.points.find(key, hash_key(key)).ok_or(())?;
            sum += w * self.values[id as usize];
            Ok::<(), ()>(())
        })
        .ok()?;
        let slack = 64.0 * (b.len() as f64 + 2.0) * (self.resolution as f64 + 2.0) * UNIT;
        Some(sum + up(self.prep.mags.value * (r + slack) * 2.0))
    }

    fn interp_value(&self, i: &Interp) -> f64 {
        let v: f64 = i
            .vertices
            .iter()
            .map(|&(g, w)| w * self.values[g as usize])
            .sum();
        v + i.margin
    }

    /// `max_a [R·g + γ Σ_o p_o (Σ_i λ_i U(g_i) + margin_o)] + margin` over
    /// the `|A|` rows of `rows` from `first`.
    fn backup_value(&self, rows: &Rows, first: usize, margin: f64) -> f64 {
        let gamma = self.prep.pomdp.discount;
        let n_a = self.prep.pomdp.n_actions();
        let mut best = f64::NEG_INFINITY;
        for r in first..first + n_a {
            let mut f = 0.0;
            for o in rows.outcomes(r) {
                let mut v = 0.0;
                for j in rows.vertices(o) {
                    v += rows.weight[j] * self.values[rows.vertex[j] as usize];
                }
                f += rows.prob[o] * (v + rows.margin[o]);
            }
            best = best.max(rows.reward[r] + gamma * f);
        }
        best + margin
    }

    fn root_bounds(&self) -> (f64, f64) {
        let b0 = &self.prep.pomdp.initial;
        let u = self
            .interp_value(&self.root_interp)
            .min(self.backup_value(&self.root, 0, self.root_margin))
            .min(action_values_at(&self.prep.fib, b0));
        let l = self
            .lower
            .vectors()
            .iter()
            .map(|v| self.lower.certified(v.id, b0))
            .fold(f64::NEG_INFINITY, f64::max);
        (l, u)
    }

    /// Continues the Gauss–Seidel sweep over the expanded points for at
    /// most [`SWEEP_CHUNK`] points: returns the sweep's largest decrease when
    /// it ends, else `None` (the next call resumes where this one stopped,
    /// so a long sweep still completes, and a count, not the clock, decides
    /// where each unit of work ends).
    fn sweep(&mut self) -> Option<f64> {
        let n_a = self.prep.pomdp.n_actions();
        let end = self.expanded.min(self.cursor + SWEEP_CHUNK);
        while self.cursor < self.expanded {
            let i = self.cursor;
            if i == end {
                return None;
            }
            let v = self.backup_value(&self.rows, i * n_a, self.point_margin[i]);
            if v < self.values[i] {
                self.sweep_change = self.sweep_change.max(self.values[i] - v);
                self.values[i] = v;
            }
            self.cursor += 1;
        }
        let change = self.sweep_change;
        self.cursor = 0;
        self.sweep_change = 0.0;
        self.sweeps += 1;
        Some(change)
    }
}

/// Grid points one unit of work backs up.
const SWEEP_CHUNK: usize = 4096;

impl Method for Grid {
    fn prepared(&self) -> &Prepared {
        &self.prep
    }

    fn root(&mut self) -> (f64, f64) {
        self.root_bounds()
    }

    fn work(&mut self) -> Work {
        match self.sweep() {
            Some(change) if change <= 1e-12 * (1.0 + self.prep.mags.value) => Work::Stalled,
            _ => Work::Continue,
        }
    }

    fn counters(&self) -> Counters {
        Counters {
            alpha_vectors: self.lower.len(),
            belief_points: self.points.len(),
            backups: self.sweeps * self.expanded as u64 + self.cursor as u64,
        }
    }

    fn policy(&self) -> AlphaPolicy {
        self.lower.policy()
    }

    fn upper_at(&self, b: &[(u32, f64)]) -> f64 {
        // The grid's interpolation where all its vertices were built, and
        // FIB everywhere: both are sound, so is their minimum.
        let fib = action_values_at(&self.prep.fib, b);
        self.grid_value_at(b).map_or(fib, |g| g.min(fib))
    }

    fn lower_at(&self, b: &[(u32, f64)]) -> f64 {
        self.lower
            .vectors()
            .iter()
            .map(|v| self.lower.certified(v.id, b))
            .fold(f64::NEG_INFINITY, f64::max)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::rngs::StdRng;
    use rand::{Rng, SeedableRng};

    fn random_belief(rng: &mut StdRng, n: u32, k: usize) -> Vec<(u32, f64)> {
        let mut states: Vec<u32> = (0..n).collect();
        for i in 0..k {
            let j = rng.random_range(i..n as usize);
            states.swap(i, j);
        }
        let mut b: Vec<(u32, f64)> = states[..k]
            .iter()
            .map(|&s| (s, rng.random_range(0.01..1.0)))
            .collect();
        b.sort_by_key(|e| e.0);
        let t: f64 = b.iter().map(|e| e.1).sum();
        b.iter_mut().for_each(|e| e.1 /= t);
        b
    }

    #[test]
    fn interpolation_reproduces_the_belief_with_grid_vertices() {
        let mut rng = StdRng::seed_from_u64(7);
        let mut scratch = Scratch::default();
        for trial in 0..2000 {
            let k = 1 + trial % 7;
            let m = 1 + (trial / 7) as u32 % 9;
            let b = random_belief(&mut rng, 12, k);
            let mut verts: Vec<(Vec<(u32, u32)>, f64)> = Vec::new();
            let r = freudenthal::<()>(&b, m, &mut scratch, |key, w| {
                verts.push((key.to_vec(), w));
                Ok(())
            })
            .unwrap();
            assert!(verts.len() <= k, "{b:?} m {m}: {} vertices", verts.len());
            let wsum: f64 = verts.iter().map(|v| v.1).sum();
            assert!((wsum - 1.0).abs() < 1e-12, "weights sum to {wsum}");
            let mut recon = [0.0; 12];
            for (key, w) in &verts {
                assert!(*w > 0.0);
                assert_eq!(key.iter().map(|e| e.1).sum::<u32>(), m, "{key:?}");
                assert!(key.windows(2).all(|p| p[0].0 < p[1].0));
                for &(s, c) in key {
                    assert!(b.iter().any(|e| e.0 == s), "vertex off the support");
                    recon[s as usize] += w * c as f64 / m as f64;
                }
            }
            let err: f64 = b.iter().map(|&(s, p)| (recon[s as usize] - p).abs()).sum();
            assert!(
                err < 1e-12 && r < 1e-12,
                "{b:?} m {m}: error {err}, residual {r}"
            );
            // Consecutive vertices of a Freudenthal simplex differ by one
            // unit moved between two states.
            for pair in verts.windows(2) {
                let diff: u32 = (0..12u32)
                    .map(|s| {
                        let c = |key: &[(u32, u32)]| {
                            key.iter().find(|e| e.0 == s).map_or(0i64, |e| e.1 as i64)
                        };
                        (c(&pair[0].0) - c(&pair[1].0)).unsigned_abs() as u32
                    })
                    .sum();
                assert_eq!(diff, 2, "{pair:?}");
            }
        }
    }

    #[test]
    fn grid_beliefs_interpolate_to_themselves() {
        let mut scratch = Scratch::default();
        let b = [(2, 0.25), (5, 0.5), (9, 0.25)];
        let mut verts = Vec::new();
        freudenthal::<()>(&b, 4, &mut scratch, |key, w| {
            verts.push((key.to_vec(), w));
            Ok(())
        })
        .unwrap();
        assert_eq!(verts, vec![(vec![(2, 1), (5, 2), (9, 1)], 1.0)]);
        // At m = 1 the interpolation is over the corners, weights b(s).
        let b = [(0, 0.5), (3, 0.3), (4, 0.2)];
        let mut verts = Vec::new();
        freudenthal::<()>(&b, 1, &mut scratch, |key, w| {
            verts.push((key.to_vec(), w));
            Ok(())
        })
        .unwrap();
        let expect = [(0u32, 0.5), (3, 0.3), (4, 0.2)];
        assert_eq!(verts.len(), 3);
        for ((key, w), (s, p)) in verts.iter().zip(expect) {
            assert_eq!(key, &vec![(s, 1)]);
            assert!((w - p).abs() < 1e-15);
        }
    }

    #[test]
    fn the_index_finds_what_it_interned() {
        let mut p = Points::new();
        let keys: Vec<Vec<(u32, u32)>> = (0..500u32)
            .map(|i| vec![(i % 7, 1 + i / 7), (7 + i % 3, 2)])
            .collect();
        for (i, k) in keys.iter().enumerate() {
            assert_eq!(p.intern(k), (i as u32, true));
        }
        for (i, k) in keys.iter().enumerate() {
            assert_eq!(p.intern(k), (i as u32, false));
            assert_eq!(p.key(i as u32), &k[..]);
        }
        assert_eq!(p.find(&[(99, 1)], hash_key(&[(99, 1)])), None);
    }
}
