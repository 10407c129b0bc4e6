//! Plans: the chains of cases a scenario asks for.
//!
//! A grid is one chain per case (every case from the same initial state),
//! numbered in row-major order over the axes (the first axis varies slowest),
//! so a case id is a pure function of the scenario. A sweep map is one line
//! per value of its line parameter ([`lines`]).

pub mod lines;
pub mod range;
pub mod scenario;

use crate::engine::batch::Chain;
use crate::models::{Model, Named};
use crate::plan::scenario::Scenario;

/// Grid case number `i` (row-major, first axis slowest), without building
/// the others.
pub fn grid_case<M: Model>(s: &Scenario<M>, mut i: usize) -> M::Params {
    let mut p = s.params.clone();
    for axis in s.axes.iter().rev() {
        let n = axis.range.count;
        p.set(&axis.name, axis.range.value(i % n))
            .expect("axes are validated");
        i /= n;
    }
    p
}

/// One single-case chain per grid point.
pub fn grid_chains<M: Model>(s: &Scenario<M>) -> Vec<Chain<M::Params>> {
    grid_chunk_chains(s, 0..s.cases())
}

/// The single-case chains of grid cases `range`.
pub fn grid_chunk_chains<M: Model>(
    s: &Scenario<M>,
    range: std::ops::Range<usize>,
) -> Vec<Chain<M::Params>> {
    range
        .map(|i| Chain::single(i as u64, grid_case(s, i), s.start))
        .collect()
}

/// The chunks of a scenario's work: ranges of line indices (sweep maps) or
/// of case indices (grids), in id order.
pub fn chunks<M: Model>(s: &Scenario<M>) -> Vec<std::ops::Range<usize>> {
    let (n, size) = chunking(s);
    (0..n.div_ceil(size))
        .map(|c| c * size..((c + 1) * size).min(n))
        .collect()
}

/// The number of [`chunks`], without building them.
pub fn chunk_count<M: Model>(s: &Scenario<M>) -> usize {
    let (n, size) = chunking(s);
    n.div_ceil(size)
}

/// What is cut into chunks (lines or grid cases) and the chunk size.
fn chunking<M: Model>(s: &Scenario<M>) -> (usize, usize) {
    match &s.sweep {
        Some(sw) => (
            sw.line.as_ref().map_or(1, |a| a.range.count),
            s.chunk_size.unwrap_or(1).max(1),
        ),
        None => {
            let n = s.cases();
            let size = s
                .chunk_size
                .unwrap_or_else(|| GRID_CHUNK.max(n.div_ceil(MAX_GRID_CHUNKS)));
            (n, size.max(1))
        }
    }
}

/// Grid cases per chunk by default, up to 2²⁰ cases.
pub const GRID_CHUNK: usize = 256;

/// Chunks of a larger grid by default: its chunks grow instead, so that the
/// shard manifest, rewritten whole at each finished chunk, stays near a
/// megabyte (a 10⁷-case grid in 256-case chunks would rewrite 13 MB 39,063
/// times).
pub const MAX_GRID_CHUNKS: usize = 4096;

/// Case `i` of a sweep map's [`sweep_lines`] (line by line, ω ascending),
/// without building the others.
pub fn sweep_point<M: Model>(s: &Scenario<M>, i: usize) -> Option<M::Params> {
    let sw = s.sweep.as_ref()?;
    let (line, k) = (i / sw.omega.count, i % sw.omega.count);
    let mut p = s.params.clone();
    if let Some(a) = &sw.line {
        p.set(&a.name, a.range.value(line))
            .expect("axes are validated");
    }
    p.set("omega", sw.omega.value(k))
        .expect("axes are validated");
    Some(p)
}

/// Highest harmonic any case of the scenario can have.
pub fn harmonics<M: Model>(s: &Scenario<M>) -> usize {
    let mut p = s.params.clone();
    let axes = s
        .axes
        .iter()
        .chain(s.sweep.iter().flat_map(|sw| sw.line.iter()));
    for a in axes {
        p.set(&a.name, a.range.stop).expect("axes are validated");
    }
    p.harmonics()
}

/// The lines of a sweep scenario: one per value of the line parameter (one
/// line if there is none), each with its cases at ascending ω.
pub fn sweep_lines<M: Model>(s: &Scenario<M>) -> Vec<crate::plan::lines::Line<M::Params>> {
    let Some(sw) = &s.sweep else {
        return Vec::new();
    };
    let omegas = sw.omega.values();
    let values = sw
        .line
        .as_ref()
        .map_or(vec![f64::NAN], |a| a.range.values());
    values
        .iter()
        .enumerate()
        .map(|(i, &v)| {
            let mut base = s.params.clone();
            if let Some(a) = &sw.line {
                base.set(&a.name, v).expect("axes are validated");
            }
            crate::plan::lines::Line {
                id: i as u64,
                value: v,
                points: omegas
                    .iter()
                    .map(|&w| {
                        let mut p = base.clone();
                        p.set("omega", w).expect("axes are validated");
                        p
                    })
                    .collect(),
                start: s.start,
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::plan::range::{Axis, Range};

    #[test]
    fn grid_is_row_major() {
        let mut s = Scenario::from_preset("paper").unwrap();
        s.axes = vec![
            Axis {
                name: "f_p".into(),
                range: Range {
                    start: 1.0,
                    stop: 2.0,
                    count: 2,
                },
            },
            Axis {
                name: "omega".into(),
                range: Range {
                    start: 0.1,
                    stop: 0.3,
                    count: 3,
                },
            },
        ];
        let c = grid_chains(&s);
        assert_eq!(c.len(), 6);
        assert_eq!((c[0].points[0].f_p, c[0].points[0].omega), (1.0, 0.1));
        assert_eq!((c[2].points[0].f_p, c[2].points[0].omega), (1.0, 0.3));
        assert_eq!((c[3].points[0].f_p, c[3].points[0].omega), (2.0, 0.1));
        assert_eq!(c[5].id, 5);
        for (i, ch) in c.iter().enumerate() {
            assert_eq!(grid_case(&s, i), ch.points[0]);
        }
        s.chunk_size = Some(4);
        assert_eq!(chunks(&s), vec![0..4, 4..6]);
        assert_eq!(chunk_count(&s), 2);
    }

    #[test]
    fn grid_chunks_grow_above_a_million_cases() {
        let mut s = Scenario::from_preset("paper").unwrap();
        let axis = |name: &str, count| Axis {
            name: name.into(),
            range: Range {
                start: 0.5,
                stop: 1.5,
                count,
            },
        };
        for (n, chunks) in [(1000, 3907), (1024, 4096), (2000, 4095), (3163, 4096)] {
            s.axes = vec![axis("f_p", n), axis("omega", n)];
            assert_eq!(chunk_count(&s), chunks, "{n}²");
        }
        // 10⁷ cases: 2,442 per chunk, the last one short.
        s.axes = vec![axis("f_p", 10_000), axis("omega", 1_000)];
        assert_eq!(chunk_count(&s), 4096);
        assert_eq!(chunking(&s).1, 2442);
        s.chunk_size = Some(256);
        assert_eq!(chunk_count(&s), 39_063);
    }
}
