//! A sweep's (or grid's) `cases`, `jumps` and `windows` read into lines:
//! what the response curves, the maps and the bifurcation diagrams share.

use std::collections::{BTreeMap, BTreeSet};

use plotters::style::RGBColor;

use super::draw;
use super::{Results, num};
use crate::error::Result;

/// How a case was reached.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
pub enum Dir {
    Up,
    Down,
    /// An independent case of a grid.
    Grid,
}

impl Dir {
    pub fn name(self) -> &'static str {
        match self {
            Dir::Up => "up-sweep",
            Dir::Down => "down-sweep",
            Dir::Grid => "independent cases",
        }
    }

    pub fn color(self) -> RGBColor {
        match self {
            Dir::Up => draw::UP,
            Dir::Down => draw::DOWN,
            Dir::Grid => draw::GRID,
        }
    }

    fn parse(s: &str) -> Dir {
        match s {
            "up" => Dir::Up,
            "down" => Dir::Down,
            _ => Dir::Grid,
        }
    }
}

/// One row of `cases`, as the figures need it.
#[derive(Clone, Debug)]
pub struct Case {
    /// Index into [`Sweep::lines`].
    pub line: usize,
    pub dir: Dir,
    pub omega: f64,
    pub x_rms: f64,
    pub regime: String,
    pub class: String,
    pub period: u32,
    pub lyap_1: f64,
    pub status: String,
}

/// One line of a scan (or one combination of a grid's other axes).
#[derive(Clone, Debug)]
pub struct Line {
    /// The `line` column's value (sweeps) or the group's number (grids).
    pub id: u64,
    /// The line parameter's value (NaN: one line, no parameter).
    pub value: f64,
    /// "f_p = 1", or "" for a single line.
    pub label: String,
}

/// A jump along one sweep.
#[derive(Clone, Debug)]
pub struct Jump {
    pub line: usize,
    pub dir: Dir,
    pub omega: f64,
    pub before: f64,
    pub after: f64,
    pub amplitude: bool,
}

/// A coexistence window of one line.
#[derive(Clone, Debug)]
pub struct Window {
    pub line: usize,
    pub lo: f64,
    pub hi: f64,
}

/// The cases of a sweep map (or grid) grouped into lines.
pub struct Sweep {
    /// The parameter that differs between lines, if any.
    pub param: Option<String>,
    pub lines: Vec<Line>,
    pub cases: Vec<Case>,
    /// Chain id → line index and direction, for the strobe table.
    pub chain_line: BTreeMap<u64, (usize, Dir)>,
    /// (chain, index) of the cases that did not finish (status not `ok`).
    pub failed: BTreeSet<(u64, u64)>,
    pub jumps: Vec<Jump>,
    pub windows: Vec<Window>,
    /// A grid of independent cases rather than sweeps.
    pub grid: bool,
}

impl Sweep {
    /// Read `cases` (and `jumps`, `windows` when present).
    pub fn read(r: &Results) -> Result<Sweep> {
        let t = r.table("cases")?;
        let omega = t.f64s("omega")?;
        let chain = t.u64s("chain")?;
        let grid = !t.has("direction");
        let dirs: Vec<Dir> = if grid {
            vec![Dir::Grid; t.rows]
        } else {
            t.strs("direction")?.iter().map(|s| Dir::parse(s)).collect()
        };
        // Lines: a sweep's `line` column; a grid's combinations of its
        // other axes.
        let (param, keys): (Option<String>, Vec<Vec<f64>>) = if grid {
            let names: Vec<String> = r.scenario["axes"]
                .as_array()
                .into_iter()
                .flatten()
                .filter_map(|a| a["name"].as_str())
                .filter(|&n| n != "omega" && t.has(n))
                .map(str::to_string)
                .collect();
            let cols = names
                .iter()
                .map(|n| t.f64s(n))
                .collect::<Result<Vec<_>>>()?;
            let keys = (0..t.rows)
                .map(|i| cols.iter().map(|c| c[i]).collect())
                .collect();
            (names.first().cloned(), keys)
        } else {
            let param = r.scenario["sweep"]["line"]["name"]
                .as_str()
                .filter(|n| t.has(n))
                .map(str::to_string);
            let ids = t.u64s("line")?;
            let values = match &param {
                Some(p) => t.f64s(p)?,
                None => vec![f64::NAN; t.rows],
            };
            let keys = (0..t.rows)
                .map(|i| vec![ids[i] as f64, values[i]])
                .collect();
            (param, keys)
        };
        // Keys compare by total order, so that NaN (no line parameter) equals itself.
        let cmp = |a: &[f64], b: &[f64]| {
            a.iter()
                .zip(b)
                .map(|(x, y)| x.total_cmp(y))
                .find(|o| o.is_ne())
                .unwrap_or(a.len().cmp(&b.len()))
        };
        let mut distinct: Vec<&Vec<f64>> = keys.iter().collect();
        distinct.sort_by(|a, b| cmp(a, b));
        distinct.dedup_by(|a, b| cmp(a, b).is_eq());
        let lines: Vec<Line> = distinct
            .iter()
            .enumerate()
            .map(|(i, k)| {
                let (id, value) = if grid {
                    (i as u64, k.first().copied().unwrap_or(f64::NAN))
                } else {
                    (k[0] as u64, k[1])
                };
                let label = match (&param, grid) {
                    (Some(p), false) => format!("{p} = {}", num(value)),
                    (Some(_), true) => grid_label(r, k),
                    (None, _) => String::new(),
                };
                Line { id, value, label }
            })
            .collect();
        let line_of: Vec<usize> = keys
            .iter()
            .map(|k| distinct.binary_search_by(|d| cmp(d, k)).unwrap_or(0))
            .collect();
        let (x_rms, period, lyap_1) = (t.f64s("x_rms")?, t.u64s("period")?, t.f64s("lyap_1")?);
        let (regime, class, status) = (t.strs("regime")?, t.strs("class")?, t.strs("status")?);
        let cases: Vec<Case> = (0..t.rows)
            .map(|i| Case {
                line: line_of[i],
                dir: dirs[i],
                omega: omega[i],
                x_rms: x_rms[i],
                regime: regime[i].clone(),
                class: class[i].clone(),
                period: period[i] as u32,
                lyap_1: lyap_1[i],
                status: status[i].clone(),
            })
            .collect();
        let chain_line = (0..t.rows)
            .map(|i| (chain[i], (line_of[i], dirs[i])))
            .collect();
        let index = t.u64s("index")?;
        let failed = (0..t.rows)
            .filter(|&i| status[i] != "ok")
            .map(|i| (chain[i], index[i]))
            .collect();
        let by_id: BTreeMap<u64, usize> =
            lines.iter().enumerate().map(|(i, l)| (l.id, i)).collect();
        let mut jumps = Vec::new();
        if !grid && r.has("jumps") {
            let j = r.table("jumps")?;
            let (ids, dir, om) = (j.u64s("line")?, j.strs("direction")?, j.f64s("omega_jump")?);
            let (b, a, ch) = (
                j.f64s("x_rms_before")?,
                j.f64s("x_rms_after")?,
                j.strs("changed")?,
            );
            for i in 0..j.rows {
                if let Some(&line) = by_id.get(&ids[i]) {
                    jumps.push(Jump {
                        line,
                        dir: Dir::parse(&dir[i]),
                        omega: om[i],
                        before: b[i],
                        after: a[i],
                        amplitude: ch[i].split('+').any(|c| c == "amplitude" || c == "status"),
                    });
                }
            }
        }
        let mut windows = Vec::new();
        if !grid && r.has("windows") {
            let w = r.table("windows")?;
            let (ids, lo, hi) = (w.u64s("line")?, w.f64s("omega_lo")?, w.f64s("omega_hi")?);
            // Unconfirmed windows are not drawn; tables written before the
            // column existed have all theirs drawn, as then.
            let confirmed = if w.has("confirmed") {
                w.bools("confirmed")?
            } else {
                vec![true; w.rows]
            };
            for i in 0..w.rows {
                if !confirmed[i] {
                    continue;
                }
                if let Some(&line) = by_id.get(&ids[i]) {
                    windows.push(Window {
                        line,
                        lo: lo[i],
                        hi: hi[i],
                    });
                }
            }
        }
        Ok(Sweep {
            param,
            lines,
            cases,
            chain_line,
            failed,
            jumps,
            windows,
            grid,
        })
    }

    /// The cases of line `l` in direction `d`, by ascending ω.
    pub fn series(&self, l: usize, d: Dir) -> Vec<&Case> {
        let mut v: Vec<&Case> = self
            .cases
            .iter()
            .filter(|c| c.line == l && c.dir == d)
            .collect();
        v.sort_by(|a, b| a.omega.total_cmp(&b.omega));
        v
    }

    /// The directions present, in drawing order.
    pub fn dirs(&self) -> Vec<Dir> {
        let mut d: Vec<Dir> = self.cases.iter().map(|c| c.dir).collect();
        d.sort();
        d.dedup();
        d
    }

    /// The grid step in ω (the median spacing), for shading windows.
    pub fn step(&self) -> f64 {
        let om = draw::distinct(self.cases.iter().map(|c| c.omega));
        let mut d: Vec<f64> = om.windows(2).map(|w| w[1] - w[0]).collect();
        d.sort_by(f64::total_cmp);
        d.get(d.len() / 2).copied().unwrap_or(0.0)
    }

    /// "for f_p = 1" or "".
    pub fn for_line(&self, l: usize) -> String {
        let label = &self.lines[l].label;
        if label.is_empty() {
            String::new()
        } else {
            format!(" at {label}")
        }
    }
}

/// "f_p = 1, a = 10" for a grid's group key.
fn grid_label(r: &Results, key: &[f64]) -> String {
    let names: Vec<&str> = r.scenario["axes"]
        .as_array()
        .into_iter()
        .flatten()
        .filter_map(|a| a["name"].as_str())
        .filter(|&n| n != "omega")
        .collect();
    names
        .iter()
        .zip(key)
        .map(|(n, v)| format!("{n} = {}", num(*v)))
        .collect::<Vec<_>>()
        .join(", ")
}
