//! Drone surveillance, as the paper's reference implementation
//! (DroneSurveillance.jl, 2019) defines it (`reference/domains.md`).
//!
//! State: drone cell and ground-agent cell on an `n × n` grid, plus an
//! absorbing terminal state; index `drone · n² + agent` (cells indexed
//! `(x-1) + (y-1)·n`), the terminal last (`n⁴`). Actions `N, E, S, W, hover`.
//! A state where drone and agent share a cell (detected), or a drone move off
//! the grid, leads to the terminal state; otherwise the drone moves and the
//! agent moves uniformly among `N, E, S, W, stay` targets on the grid (in the
//! restricted variant, never onto region A = (1,1) or B = (n,n)).
//! Observations (deterministic, after the move): the agent's direction
//! relative to the drone within its 3×3 field of view, `DET` on the same
//! cell, `OUT` otherwise; the terminal state shows `DET`. Labels `b` (drone
//! on B) and `det` (drone and agent on one cell).

use super::{check_memory, Cell, DomainError, GridLayout, LabelledCell};
use crate::model::memory::ModelShape;
use crate::model::{Labels, Pomdp, SparseMatrix};

/// Where the ground agent may go and start.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum AgentMoves {
    /// Never onto A or B; starts outside `[1,2]×[1,2]`.
    Restricted,
    /// Anywhere; starts anywhere but (1,1) — the paper's "(U)".
    Unrestricted,
}

/// Drone surveillance's parameters.
#[derive(Clone, Debug, PartialEq)]
pub struct DroneConfig {
    /// The side `n` of the grid (`n ≥ 3`).
    pub size: u32,
    /// The ground agent's variant.
    pub agent: AgentMoves,
}

impl DroneConfig {
    /// The drawing layout.
    pub fn layout(&self) -> GridLayout {
        let n = self.size;
        let cells = n * n;
        let mut positions: Vec<Vec<[u32; 2]>> = (0..cells * cells)
            .map(|s| {
                vec![
                    Cell::from_index(s / cells, n).pair(),
                    Cell::from_index(s % cells, n).pair(),
                ]
            })
            .collect();
        positions.push(Vec::new());
        GridLayout {
            width: n,
            height: n,
            agents: vec!["drone".into(), "ground agent".into()],
            positions,
            cells: vec![
                LabelledCell {
                    label: "A".into(),
                    x: 1,
                    y: 1,
                },
                LabelledCell {
                    label: "B".into(),
                    x: n,
                    y: n,
                },
            ],
            rocks: Vec::new(),
            rock_bits: Vec::new(),
        }
    }
}

/// `N, E, S, W, hover`.
const MOVES: [(i32, i32); 5] = [(0, 1), (1, 0), (0, -1), (-1, 0), (0, 0)];
/// Observation names, in index order.
const OBSERVATIONS: [&str; 10] = ["N", "E", "S", "W", "DET", "NE", "SE", "SW", "NW", "OUT"];
const DET: u32 = 4;
const OUT: u32 = 9;

/// The observation of the agent at `g` from a drone at `d`.
fn relative(d: Cell, g: Cell) -> u32 {
    let dx = g.x as i64 - d.x as i64;
    let dy = g.y as i64 - d.y as i64;
    match (dx, dy) {
        (0, 1) => 0,
        (1, 0) => 1,
        (0, -1) => 2,
        (-1, 0) => 3,
        (0, 0) => DET,
        (1, 1) => 5,
        (1, -1) => 6,
        (-1, -1) => 7,
        (-1, 1) => 8,
        _ => OUT,
    }
}

/// Generates drone surveillance.
pub fn drone(config: &DroneConfig) -> Result<Pomdp, DomainError> {
    let n = config.size;
    if !(3..=64).contains(&n) {
        return Err(DomainError::Parameter(format!(
            "drone grid size {n} is outside 3..=64"
        )));
    }
    let cells = n * n;
    let ns64 = cells as u64 * cells as u64 + 1;
    check_memory(ModelShape {
        states: ns64,
        actions: 5,
        observations: 10,
        transition_nonzeros: 5 * 5 * ns64,
        observation_nonzeros: 5 * ns64,
    })?;
    let ns = ns64 as usize;
    let term = (ns - 1) as u32;
    let a_cell = Cell { x: 1, y: 1 };
    let b_cell = Cell { x: n, y: n };
    let allowed = |c: Cell| match config.agent {
        AgentMoves::Restricted => c != a_cell && c != b_cell,
        AgentMoves::Unrestricted => true,
    };
    let mut states = Vec::with_capacity(ns);
    for s in 0..term {
        let d = Cell::from_index(s / cells, n);
        let g = Cell::from_index(s % cells, n);
        states.push(format!("d{}_{}_g{}_{}", d.x, d.y, g.x, g.y));
    }
    states.push("T".into());
    let mut transitions = Vec::with_capacity(5);
    let mut buf: Vec<(u32, f64)> = Vec::with_capacity(5);
    for &mv in &MOVES {
        let mut t = SparseMatrix::with_cols(ns);
        for s in 0..term {
            let (di, gi) = (s / cells, s % cells);
            let d = Cell::from_index(di, n);
            let g = Cell::from_index(gi, n);
            buf.clear();
            match d.step(mv, n) {
                Some(nd) if di != gi => {
                    let targets: Vec<Cell> = MOVES
                        .iter()
                        .filter_map(|&m| g.step(m, n))
                        .filter(|&c| allowed(c))
                        .collect();
                    if targets.is_empty() {
                        buf.push((nd.index(n) * cells + gi, 1.0));
                    } else {
                        let p = 1.0 / targets.len() as f64;
                        buf.extend(
                            targets
                                .iter()
                                .map(|c| (nd.index(n) * cells + c.index(n), p)),
                        );
                    }
                }
                _ => buf.push((term, 1.0)),
            }
            t.push_row(&mut buf);
        }
        t.push_row(&mut [(term, 1.0)]);
        transitions.push(t);
    }
    let mut obs = SparseMatrix::with_cols(10);
    for s in 0..term {
        let d = Cell::from_index(s / cells, n);
        let g = Cell::from_index(s % cells, n);
        obs.push_row(&mut [(relative(d, g), 1.0)]);
    }
    obs.push_row(&mut [(DET, 1.0)]);
    let mut labels = Labels::default();
    let b_index = b_cell.index(n);
    labels.state.insert(
        "b".into(),
        (0..cells).map(|g| b_index * cells + g).collect(),
    );
    labels
        .state
        .insert("det".into(), (0..cells).map(|c| c * cells + c).collect());
    let starts: Vec<u32> = (0..cells)
        .filter(|&g| {
            let c = Cell::from_index(g, n);
            match config.agent {
                AgentMoves::Restricted => c.x > 2 || c.y > 2,
                AgentMoves::Unrestricted => c != a_cell,
            }
        })
        .collect();
    let p = 1.0 / starts.len() as f64;
    let d0 = a_cell.index(n) * cells;
    Ok(Pomdp {
        states,
        actions: ["N", "E", "S", "W", "hover"].map(String::from).to_vec(),
        observations: OBSERVATIONS.map(String::from).to_vec(),
        discount: 1.0,
        transitions,
        observation_probs: vec![obs; 5],
        rewards: vec![vec![0.0; ns]; 5],
        initial: starts.iter().map(|&g| (d0 + g, p)).collect(),
        labels,
        terminal: vec![term],
    })
}
