//! RockSample (Smith and Simmons, UAI 2004) as the paper's reference
//! implementation defines it (`reference/domains.md`, 2019 sensor).
//!
//! State: robot cell on an `n × n` grid and one good/bad bit per rock, plus
//! the absorbing exit state; index `cell · 2^K + bits` with bit `k` set when
//! rock `k + 1` is good, the exit last (`n²·2^K`). Actions `north, east,
//! south, west, sample, check_1 … check_K`: moves are deterministic and
//! clamped, except `east` from `x = n`, which exits; `sample` on a rock
//! makes it bad. Observations `good, bad, none`: `check_k` reports rock `k`
//! correctly with probability `η = ½(1 + e^(−d/10))`, `d` the Euclidean
//! distance; everything else observes `none`.
//!
//! Labels: `good` / `bad` are **state–action** labels on `sample` at a rock
//! that is good / bad (so the state counts match the paper's table without
//! a "just sampled" flag), `exit` is a state label on the exit. Rewards are
//! the classic ones (sample good +10, sample bad −10, exit +10, discount
//! 0.95) so the model is also a standard reward POMDP.

use super::{check_memory, Cell, DomainError, GridLayout};
use crate::model::memory::ModelShape;
use crate::model::{Labels, Pomdp, SparseMatrix};

/// RockSample's parameters.
#[derive(Clone, Debug, PartialEq)]
pub struct RockSampleConfig {
    /// The side `n` of the grid.
    pub size: u32,
    /// 1-based rock cells `(x, y)`, in rock order.
    pub rocks: Vec<(u32, u32)>,
    /// The robot's start cell.
    pub start: (u32, u32),
    /// The discount of the reward model.
    pub discount: f64,
}

impl RockSampleConfig {
    /// The paper's instances: `[4,4]` K=2, `[5,5]` K=3, `[7,7]` K=8.
    pub fn standard(n: u32, k: u32) -> Option<RockSampleConfig> {
        let rocks: Vec<(u32, u32)> = match (n, k) {
            (4, 2) => vec![(2, 3), (3, 1)],
            (5, 3) => vec![(2, 3), (4, 4), (4, 2)],
            (7, 8) => vec![
                (1, 2),
                (2, 7),
                (3, 1),
                (3, 5),
                (4, 2),
                (4, 5),
                (6, 6),
                (7, 4),
            ],
            _ => return None,
        };
        Some(RockSampleConfig {
            size: n,
            rocks,
            start: (1, 1),
            discount: 0.95,
        })
    }

    /// The drawing layout.
    pub fn layout(&self) -> GridLayout {
        let n = self.size;
        let k = self.rocks.len() as u32;
        let per_cell = 1u32 << k;
        let mut positions = Vec::new();
        let mut rock_bits = Vec::new();
        for i in 0..n * n * per_cell {
            positions.push(vec![Cell::from_index(i / per_cell, n).pair()]);
            let bits = i % per_cell;
            rock_bits.push((0..k).map(|r| bits >> r & 1 == 1).collect());
        }
        positions.push(Vec::new());
        rock_bits.push(Vec::new());
        GridLayout {
            width: n,
            height: n,
            agents: vec!["robot".into()],
            positions,
            cells: Vec::new(),
            rocks: self.rocks.iter().map(|&(x, y)| [x, y]).collect(),
            rock_bits,
        }
    }
}

/// The 2019 sensor: the probability that a check at distance `d` is right.
pub fn rocksample_sensor(d: f64) -> f64 {
    0.5 * (1.0 + (-d / 10.0).exp())
}

const GOOD: u32 = 0;
const BAD: u32 = 1;
const NONE: u32 = 2;

/// Generates RockSample.
pub fn rocksample(config: &RockSampleConfig) -> Result<Pomdp, DomainError> {
    let n = config.size;
    let k = config.rocks.len() as u32;
    if n == 0 || n > 256 || k > 16 {
        return Err(DomainError::Parameter(format!(
            "rocksample needs 1 ≤ n ≤ 256 and at most 16 rocks, got n = {n}, {k} rocks"
        )));
    }
    let inside = |(x, y): (u32, u32)| (1..=n).contains(&x) && (1..=n).contains(&y);
    if let Some(&(x, y)) = config.rocks.iter().find(|&&r| !inside(r)) {
        return Err(DomainError::Parameter(format!(
            "rock ({x},{y}) is outside the {n}×{n} grid"
        )));
    }
    if !inside(config.start) {
        return Err(DomainError::Parameter(format!(
            "start ({},{}) is outside the {n}×{n} grid",
            config.start.0, config.start.1
        )));
    }
    let per_cell = 1u64 << k;
    let ns64 = n as u64 * n as u64 * per_cell + 1;
    let na = 5 + k as usize;
    check_memory(ModelShape {
        states: ns64,
        actions: na as u64,
        observations: 3,
        transition_nonzeros: ns64 * na as u64,
        observation_nonzeros: 2 * ns64 * na as u64,
    })?;
    let ns = ns64 as usize;
    let per_cell = per_cell as u32;
    let exit = (ns - 1) as u32;
    let cells = n * n;
    let rock_at: Vec<Option<u32>> = (0..cells)
        .map(|c| {
            let cell = Cell::from_index(c, n);
            config
                .rocks
                .iter()
                .position(|&(x, y)| x == cell.x && y == cell.y)
                .map(|r| r as u32)
        })
        .collect();
    let mut states = Vec::with_capacity(ns);
    for s in 0..exit {
        let cell = Cell::from_index(s / per_cell, n);
        let bits: String = (0..k)
            .map(|r| {
                if (s % per_cell) >> r & 1 == 1 {
                    'G'
                } else {
                    'B'
                }
            })
            .collect();
        states.push(format!(
            "x{}y{}_{}",
            cell.x,
            cell.y,
            if k == 0 { "-" } else { &bits }
        ));
    }
    states.push("exit".into());
    let mut actions: Vec<String> = ["north", "east", "south", "west", "sample"]
        .map(String::from)
        .to_vec();
    actions.extend((1..=k).map(|r| format!("check_{r}")));
    let moves: [(i32, i32); 4] = [(0, 1), (1, 0), (0, -1), (-1, 0)];
    let mut transitions = Vec::with_capacity(na);
    let mut observation_probs = Vec::with_capacity(na);
    let mut rewards = vec![vec![0.0; ns]; na];
    let none_rows = || SparseMatrix::from_rows(3, (0..ns).map(|_| [(NONE, 1.0)]));
    for (a, &mv) in moves.iter().enumerate() {
        let mut t = SparseMatrix::with_cols(ns);
        for s in 0..exit {
            let (c, bits) = (s / per_cell, s % per_cell);
            let cell = Cell::from_index(c, n);
            let to = match cell.step(mv, n) {
                Some(next) => next.index(n) * per_cell + bits,
                None if a == 1 => {
                    rewards[a][s as usize] = 10.0;
                    exit
                }
                None => s,
            };
            t.push_row(&mut [(to, 1.0)]);
        }
        t.push_row(&mut [(exit, 1.0)]);
        transitions.push(t);
        observation_probs.push(none_rows());
    }
    let mut labels = Labels::default();
    let mut good = Vec::new();
    let mut bad = Vec::new();
    let sample = 4u32;
    let mut t = SparseMatrix::with_cols(ns);
    for s in 0..exit {
        let (c, bits) = (s / per_cell, s % per_cell);
        let to = match rock_at[c as usize] {
            Some(r) => {
                if bits >> r & 1 == 1 {
                    good.push((s, sample));
                    rewards[sample as usize][s as usize] = 10.0;
                } else {
                    bad.push((s, sample));
                    rewards[sample as usize][s as usize] = -10.0;
                }
                c * per_cell + (bits & !(1 << r))
            }
            None => s,
        };
        t.push_row(&mut [(to, 1.0)]);
    }
    t.push_row(&mut [(exit, 1.0)]);
    transitions.push(t);
    observation_probs.push(none_rows());
    let identity = SparseMatrix::identity(ns);
    for r in 0..k {
        let (rx, ry) = config.rocks[r as usize];
        let mut o = SparseMatrix::with_cols(3);
        for s in 0..exit {
            let cell = Cell::from_index(s / per_cell, n);
            let dx = cell.x as f64 - rx as f64;
            let dy = cell.y as f64 - ry as f64;
            let eta = rocksample_sensor((dx * dx + dy * dy).sqrt());
            let (right, wrong) = if (s % per_cell) >> r & 1 == 1 {
                (GOOD, BAD)
            } else {
                (BAD, GOOD)
            };
            o.push_row(&mut [(right, eta), (wrong, 1.0 - eta)]);
        }
        o.push_row(&mut [(NONE, 1.0)]);
        transitions.push(identity.clone());
        observation_probs.push(o);
    }
    labels.state_action.insert("good".into(), good);
    labels.state_action.insert("bad".into(), bad);
    labels.state.insert("exit".into(), vec![exit]);
    let start = Cell {
        x: config.start.0,
        y: config.start.1,
    }
    .index(n);
    let p = 1.0 / per_cell as f64;
    Ok(Pomdp {
        states,
        actions,
        observations: ["good", "bad", "none"].map(String::from).to_vec(),
        discount: config.discount,
        transitions,
        observation_probs,
        rewards,
        initial: (0..per_cell).map(|b| (start * per_cell + b, p)).collect(),
        labels,
        terminal: vec![exit],
    })
}
