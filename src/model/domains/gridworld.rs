//! The partially observable grid world of the paper (§5, Table 1 and
//! Figure 1), as `reference/domains.md` defines it.
//!
//! `n × n` cells plus an absorbing terminal state `T` (index `n²`); state
//! index `(x-1) + (y-1)·n`. Actions `up, down, left, right` move in the
//! intended direction with probability 0.7 and in each other direction with
//! 0.1; a move off the grid keeps the agent in place. After a move the agent
//! observes a cell uniformly among the in-grid cells of the 3×3 block around
//! its true cell (one observation per state); in `T` it observes uniformly
//! over all observations. The initial belief is uniform over all states, `T`
//! included. Labels are cells (`A`, `B`, `C` regions).

use super::{check_memory, Cell, DomainError, GridLayout, LabelledCell};
use crate::model::memory::ModelShape;
use crate::model::{Labels, Pomdp, SparseMatrix};

/// The grid world's parameters.
#[derive(Clone, Debug, PartialEq)]
pub struct GridworldConfig {
    /// The side `n` of the grid (`n ≥ 1`).
    pub size: u32,
    /// Labelled regions: proposition → its 1-based `(x, y)` cells.
    pub regions: Vec<(String, Vec<(u32, u32)>)>,
}

impl Default for GridworldConfig {
    /// The paper's 10×10 layout.
    fn default() -> GridworldConfig {
        GridworldConfig::paper()
    }
}

impl GridworldConfig {
    /// The paper's 10×10 layout: `A` (9,3), `B` (8,8), `C` (4,3) and (4,6).
    pub fn paper() -> GridworldConfig {
        GridworldConfig {
            size: 10,
            regions: vec![
                ("A".into(), vec![(9, 3)]),
                ("B".into(), vec![(8, 8)]),
                ("C".into(), vec![(4, 3), (4, 6)]),
            ],
        }
    }

    /// The 3×3 layout we use for Figure 1 (not recorded in the paper):
    /// `A` (3,3), `B` (1,3), `C` (2,2).
    pub fn figure1() -> GridworldConfig {
        GridworldConfig {
            size: 3,
            regions: vec![
                ("A".into(), vec![(3, 3)]),
                ("B".into(), vec![(1, 3)]),
                ("C".into(), vec![(2, 2)]),
            ],
        }
    }

    /// The default layout for side `n`: the paper's for 10, Figure 1's for 3,
    /// otherwise `A` at (n,n), `B` at (1,n), `C` at the centre.
    pub fn with_size(n: u32) -> GridworldConfig {
        match n {
            10 => GridworldConfig::paper(),
            3 => GridworldConfig::figure1(),
            _ => {
                let c = n.div_ceil(2);
                GridworldConfig {
                    size: n,
                    regions: vec![
                        ("A".into(), vec![(n, n)]),
                        ("B".into(), vec![(1, n)]),
                        ("C".into(), vec![(c, c)]),
                    ],
                }
            }
        }
    }

    /// The drawing layout.
    pub fn layout(&self) -> GridLayout {
        let n = self.size;
        let mut positions: Vec<Vec<[u32; 2]>> = (0..n * n)
            .map(|i| vec![Cell::from_index(i, n).pair()])
            .collect();
        positions.push(Vec::new());
        GridLayout {
            width: n,
            height: n,
            agents: vec!["agent".into()],
            positions,
            cells: self
                .regions
                .iter()
                .flat_map(|(l, cells)| {
                    cells.iter().map(move |&(x, y)| LabelledCell {
                        label: l.clone(),
                        x,
                        y,
                    })
                })
                .collect(),
            rocks: Vec::new(),
            rock_bits: Vec::new(),
        }
    }
}

/// The moves of `up, down, left, right`.
const MOVES: [(i32, i32); 4] = [(0, 1), (0, -1), (-1, 0), (1, 0)];

/// Generates the grid world.
pub fn gridworld(config: &GridworldConfig) -> Result<Pomdp, DomainError> {
    let n = config.size;
    if n == 0 || n > 65_535 {
        return Err(DomainError::Parameter(format!(
            "grid size {n} is outside 1..=65535"
        )));
    }
    let cells = n as u64 * n as u64;
    let ns = cells + 1;
    check_memory(ModelShape {
        states: ns,
        actions: 4,
        observations: ns,
        transition_nonzeros: 4 * 4 * ns,
        observation_nonzeros: 4 * (9 * cells + ns),
    })?;
    let n_cells = n * n;
    let term = n_cells;
    let mut states: Vec<String> = (0..n_cells)
        .map(|i| {
            let c = Cell::from_index(i, n);
            format!("x{}y{}", c.x, c.y)
        })
        .collect();
    states.push("T".into());
    let mut labels = Labels::default();
    for (name, region) in &config.regions {
        let mut v = Vec::new();
        for &(x, y) in region {
            if !(1..=n).contains(&x) || !(1..=n).contains(&y) {
                return Err(DomainError::Parameter(format!(
                    "label `{name}` cell ({x},{y}) is outside the {n}×{n} grid"
                )));
            }
            v.push(Cell { x, y }.index(n));
        }
        v.sort_unstable();
        v.dedup();
        labels.state.insert(name.clone(), v);
    }
    let mut transitions = Vec::with_capacity(4);
    let mut buf = Vec::with_capacity(4);
    for (a, _) in MOVES.iter().enumerate() {
        let mut m = SparseMatrix::with_cols(ns as usize);
        for i in 0..n_cells {
            let c = Cell::from_index(i, n);
            // Sum in tenths so that a wall's 0.7 + 0.1 is written 0.8.
            let mut tenths: Vec<(u32, u32)> = Vec::with_capacity(4);
            for (d, &mv) in MOVES.iter().enumerate() {
                let w = if d == a { 7 } else { 1 };
                let to = c.step(mv, n).unwrap_or(c).index(n);
                match tenths.iter_mut().find(|e| e.0 == to) {
                    Some(e) => e.1 += w,
                    None => tenths.push((to, w)),
                }
            }
            buf.clear();
            buf.extend(tenths.iter().map(|&(to, w)| (to, w as f64 / 10.0)));
            m.push_row(&mut buf);
        }
        m.push_row(&mut [(term, 1.0)]);
        transitions.push(m);
    }
    let mut obs = SparseMatrix::with_cols(ns as usize);
    for i in 0..n_cells {
        let c = Cell::from_index(i, n);
        buf.clear();
        for dy in -1..=1 {
            for dx in -1..=1 {
                if let Some(o) = c.step((dx, dy), n) {
                    buf.push((o.index(n), 1.0));
                }
            }
        }
        let p = 1.0 / buf.len() as f64;
        for e in buf.iter_mut() {
            e.1 = p;
        }
        obs.push_row(&mut buf);
    }
    let p = 1.0 / ns as f64;
    obs.push_row(&mut (0..ns as u32).map(|o| (o, p)).collect::<Vec<_>>());
    Ok(Pomdp {
        observations: states.clone(),
        states,
        actions: ["up", "down", "left", "right"].map(String::from).to_vec(),
        discount: 1.0,
        transitions,
        observation_probs: vec![obs; 4],
        rewards: vec![vec![0.0; ns as usize]; 4],
        initial: (0..ns as u32).map(|s| (s, p)).collect(),
        labels,
        terminal: vec![term],
    })
}
