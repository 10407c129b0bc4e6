//! Sweep lines and their chains. A line is a list of cases at ascending ω
//! that differ only in ω; its up-sweep visits them in order and its
//! down-sweep in reverse, each case starting from the final state of the
//! one before. A chain's id is `2·line + 0` (up) or `2·line + 1` (down).

use crate::engine::batch::Chain;
use crate::plan::range::Direction;

/// One line of a sweep map: its cases at ascending ω.
#[derive(Clone, Debug)]
pub struct Line<P> {
    pub id: u64,
    /// The value of the parameter that differs between lines (NaN: one line).
    pub value: f64,
    pub points: Vec<P>,
    /// Initial (x, x′) of both sweeps; `None`: the model's rest state.
    pub start: Option<(f64, f64)>,
}

/// The id of a sweep chain: its line and direction, stored as
/// `2·line + 0` (up) or `2·line + 1` (down) in the records' and tables'
/// `chain`, so that ids are a pure function of the scenario.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct ChainId(pub u64);

impl ChainId {
    /// The up-sweep of line `line`.
    pub fn up(line: u64) -> Self {
        ChainId(2 * line)
    }
    /// The down-sweep of line `line`.
    pub fn down(line: u64) -> Self {
        ChainId(2 * line + 1)
    }
    /// The line the chain sweeps.
    pub fn line(self) -> u64 {
        self.0 / 2
    }
    /// True for an up-sweep.
    pub fn is_up(self) -> bool {
        self.0.is_multiple_of(2)
    }
    /// "up" or "down".
    pub fn direction(self) -> &'static str {
        if self.is_up() { "up" } else { "down" }
    }
}

/// "up" or "down": the direction of sweep chain `chain`.
pub fn direction_of(chain: u64) -> &'static str {
    ChainId(chain).direction()
}

/// The chains of a sweep map.
pub fn chains<P: Clone>(lines: &[Line<P>], direction: Direction) -> Vec<Chain<P>> {
    let mut out = Vec::new();
    for l in lines {
        if direction != Direction::Down {
            out.push(Chain {
                id: ChainId::up(l.id).0,
                points: l.points.clone(),
                start: l.start,
            });
        }
        if direction != Direction::Up {
            out.push(Chain {
                id: ChainId::down(l.id).0,
                points: l.points.iter().rev().cloned().collect(),
                start: l.start,
            });
        }
    }
    out
}
