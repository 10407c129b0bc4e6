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

/// "up" or "down": the direction of chain `id`.
pub fn direction_of(chain: u64) -> &'static str {
    if chain % 2 == 0 { "up" } else { "down" }
}

/// The chains of a sweep map.
pub fn chains<P: Clone>(lines: &[Line<P>], direction: Direction) -> Vec<Chain<P>> {
    let mut out = Vec::new();
    for l in lines {
        if direction != Direction::Down {
            out.push(Chain {
                id: 2 * l.id,
                points: l.points.clone(),
                start: l.start,
            });
        }
        if direction != Direction::Up {
            out.push(Chain {
                id: 2 * l.id + 1,
                points: l.points.iter().rev().cloned().collect(),
                start: l.start,
            });
        }
    }
    out
}
