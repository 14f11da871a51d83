//! The paper's three domains as generators: the partially observable grid
//! world, RockSample and drone surveillance.
//!
//! Each generator follows `reference/domains.md`, which records the
//! definitions of the Julia reference implementation used for the paper's
//! Table 1 (Bouton, Tumova and Kochenderfer, AAAI 2020; RockSample after
//! Smith and Simmons, UAI 2004). Coordinates are 1-based `(x, y)`, `x` the
//! column, `y` the row, north/up is `+y`.
//!
//! Where it fits: [`crate::model::load::load_model`] turns specs such as
//! `rocksample:5:3` into these generators' [`Config`](GridworldConfig)s.
//! Each generator checks the memory estimate before allocating. Cost:
//! O(|S|·|A|) with a few entries per row (`rocksample:7:8`: 12,545 states).
//!
//! [`layout`] returns plain data for drawing a domain (positions of agents
//! per state, labelled cells); it is the only presentation type here.

mod drone;
mod gridworld;
mod rocksample;

pub use drone::{drone, AgentMoves, DroneConfig};
pub use gridworld::{gridworld, GridworldConfig};
pub use rocksample::{rocksample, rocksample_sensor, RockSampleConfig};

use serde::Serialize;
use thiserror::Error;

use super::memory::{MemoryError, MemoryLimit, ModelShape};

/// Why a domain could not be generated.
#[derive(Clone, Debug, Error, PartialEq)]
pub enum DomainError {
    /// A parameter outside what the domain supports.
    #[error("{0}")]
    Parameter(String),
    /// The domain would exceed the memory limit.
    #[error(transparent)]
    Memory(#[from] MemoryError),
}

/// Refuses a domain whose estimate exceeds the default limit.
fn check_memory(shape: ModelShape) -> Result<(), DomainError> {
    Ok(MemoryLimit::default().check(&shape)?)
}

/// A cell carrying a label (a region of the grid world, or a drone region).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct LabelledCell {
    /// The label (`A`, `B`, `C`, `b`…).
    pub label: String,
    /// 1-based column.
    pub x: u32,
    /// 1-based row.
    pub y: u32,
}

/// Plain data for drawing a grid domain's states.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct GridLayout {
    /// Columns.
    pub width: u32,
    /// Rows.
    pub height: u32,
    /// The names of the agents drawn (`agent`; `drone`, `ground agent`;
    /// `robot`), in the order of each entry of `positions`.
    pub agents: Vec<String>,
    /// Per state, the 1-based `[x, y]` of each agent; empty for the
    /// terminal state.
    pub positions: Vec<Vec<[u32; 2]>>,
    /// Labelled cells.
    pub cells: Vec<LabelledCell>,
    /// RockSample: rock positions, in rock order; empty otherwise.
    pub rocks: Vec<[u32; 2]>,
    /// RockSample: per state, whether each rock is good; empty otherwise.
    pub rock_bits: Vec<Vec<bool>>,
}

/// The most states [`layout`] describes (larger grids are not drawn).
pub const MAX_LAYOUT_STATES: u64 = 1 << 20;

/// The drawing layout of a built-in grid domain spec (`gridworld:10`,
/// `rocksample:5:3`, `drone:5`…); `None` for other specs or paths, and for
/// domains with more than [`MAX_LAYOUT_STATES`] states.
pub fn layout(spec: &str) -> Option<GridLayout> {
    use super::load::Spec;
    let spec = super::load::parse_spec(spec).ok()?;
    let cells = |n: u32| n as u64 * n as u64;
    let states = match &spec {
        Spec::Gridworld(c) => cells(c.size) + 1,
        Spec::RockSample(c) => cells(c.size) << c.rocks.len().min(32),
        Spec::Drone(c) => cells(c.size) * cells(c.size) + 1,
    };
    if states > MAX_LAYOUT_STATES {
        return None;
    }
    Some(match spec {
        Spec::Gridworld(c) => c.layout(),
        Spec::RockSample(c) => c.layout(),
        Spec::Drone(c) => c.layout(),
    })
}

/// A 1-based cell on an `n × n` grid.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
struct Cell {
    x: u32,
    y: u32,
}

impl Cell {
    /// `(x-1) + (y-1)·n`.
    fn index(self, n: u32) -> u32 {
        (self.x - 1) + (self.y - 1) * n
    }

    fn from_index(i: u32, n: u32) -> Cell {
        Cell {
            x: i % n + 1,
            y: i / n + 1,
        }
    }

    /// The cell one step in `(dx, dy)`, or `None` off the grid.
    fn step(self, (dx, dy): (i32, i32), n: u32) -> Option<Cell> {
        let x = self.x as i64 + dx as i64;
        let y = self.y as i64 + dy as i64;
        let inside = |v: i64| (1..=n as i64).contains(&v);
        (inside(x) && inside(y)).then_some(Cell {
            x: x as u32,
            y: y as u32,
        })
    }

    fn pair(self) -> [u32; 2] {
        [self.x, self.y]
    }
}
