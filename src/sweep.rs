//! Frequency sweeps: continuation chains in lanes, jumps refined by
//! bisection, coexistence windows between the up- and down-sweep of a line.
//!
//! A line is a list of cases at ascending ω that differ from each other only
//! in ω. Its up-sweep visits them in order and its down-sweep in reverse, each
//! case starting from the final state of the one before, as a slowly tuned
//! test rig would. All chains (every line, both directions) run side by side
//! in lanes; a chain's id is `2·line + 0` (up) or `2·line + 1` (down).

use crate::detect::jumps::{Change, JumpTol, find_jumps, same_branch};
use crate::detect::windows::find_windows;
use crate::lanes::Wide;
use crate::oscillator::Oscillator;
use crate::record::{CaseRecord, Class, Regime, Status};
use std::sync::Mutex;
use std::sync::atomic::AtomicBool;

use crate::run::{Chain, Settings, collect, run_until};
use crate::scenario::Direction;

/// Tolerance of attractor comparison (relative to the orbit's size).
pub const ATTRACTOR_TOL: f64 = 1e-3;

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

/// The steady state on one side of a jump or window.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Side {
    pub x_rms: f64,
    pub x_mean: f64,
    pub period: u32,
    pub regime: Regime,
    pub class: Class,
    pub status: Status,
}

impl Side {
    fn of<P>(r: &CaseRecord<P>) -> Self {
        Side {
            x_rms: r.x_rms,
            x_mean: r.x_mean,
            period: r.period,
            regime: r.regime,
            class: r.class,
            status: r.status,
        }
    }
}

/// A jump along one sweep (a row of the `jumps` table).
#[derive(Clone, Debug, PartialEq)]
pub struct JumpRow {
    pub line: u64,
    pub direction: &'static str,
    pub line_value: f64,
    pub omega_before: f64,
    pub omega_after: f64,
    /// Refined by bisection (the midpoint of the final bracket), or the
    /// midpoint of the grid step without refinement.
    pub omega_jump: f64,
    /// Width of the final bracket.
    pub omega_width: f64,
    pub before: Side,
    pub after: Side,
    /// What changed, e.g. `amplitude+period`.
    pub changed: String,
}

/// An ω interval where the up- and down-sweep of a line settle on different
/// attractors (a row of the `windows` table).
#[derive(Clone, Debug, PartialEq)]
pub struct WindowRow {
    pub line: u64,
    pub line_value: f64,
    /// First and last grid ω where the sweeps disagree.
    pub omega_lo: f64,
    pub omega_hi: f64,
    /// Grid points inside.
    pub points: u32,
    /// Both attractors at the grid point in the middle of the window.
    pub omega_mid: f64,
    pub up: Side,
    pub down: Side,
}

/// Everything a sweep map produced.
#[derive(Clone, Debug)]
pub struct SweepResult<P> {
    /// One record per (chain, point), in (chain, index) order.
    pub records: Vec<CaseRecord<P>>,
    pub jumps: Vec<JumpRow>,
    pub windows: Vec<WindowRow>,
    /// Cases integrated to refine jumps (not in `records`).
    pub refine_cases: usize,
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

/// Run a sweep map: every chain in lanes on `threads` threads, then jumps
/// (refined to `refine` width in ω, if given) and coexistence windows.
pub fn run<M: Oscillator>(
    model: &M,
    settings: &Settings,
    lines: &[Line<M::Params>],
    direction: Direction,
    refine: Option<f64>,
    threads: usize,
) -> SweepResult<M::Params> {
    let records = collect::<Wide, M>(model, settings, &chains(lines, direction), threads);
    analyse(
        model,
        settings,
        lines,
        records,
        refine,
        threads,
        &AtomicBool::new(false),
    )
    .expect("never stopped")
}

/// Jumps and windows of finished sweeps (`records` in (chain, index) order);
/// `None` if `stop` was set during the refinement.
pub fn analyse<M: Oscillator>(
    model: &M,
    settings: &Settings,
    lines: &[Line<M::Params>],
    records: Vec<CaseRecord<M::Params>>,
    refine: Option<f64>,
    threads: usize,
    stop: &AtomicBool,
) -> Option<SweepResult<M::Params>> {
    let omega = |p: &M::Params| model.omega(p);
    let value = |chain: u64| {
        lines
            .iter()
            .find(|l| l.id == chain / 2)
            .map_or(f64::NAN, |l| l.value)
    };
    let by_chain = split_chains(&records);
    // Jumps, with the bracket (before, after) each one starts from.
    let mut found = Vec::new();
    for chain in &by_chain {
        let id = chain[0].chain;
        for j in find_jumps(chain, JumpTol::default()) {
            let (a, b) = (&chain[j.before], &chain[j.after]);
            found.push((id, a.clone(), b.clone(), Change::join(&j.changed)));
        }
    }
    let brackets = match refine {
        Some(width) => bisect(model, settings, &found, width, threads, stop)?,
        None => found
            .iter()
            .map(|(_, a, b, _)| (omega(&a.params), omega(&b.params), 0))
            .collect(),
    };
    let refine_cases = brackets.iter().map(|b| b.2).sum();
    let jumps = found
        .iter()
        .zip(&brackets)
        .map(|((id, a, b, changed), &(lo, hi, _))| JumpRow {
            line: id / 2,
            direction: direction_of(*id),
            line_value: value(*id),
            omega_before: omega(&a.params),
            omega_after: omega(&b.params),
            omega_jump: 0.5 * (lo + hi),
            omega_width: (hi - lo).abs(),
            before: Side::of(a),
            after: Side::of(b),
            changed: changed.clone(),
        })
        .collect();
    let mut windows = Vec::new();
    for l in lines {
        let up = by_chain.iter().find(|c| c[0].chain == 2 * l.id);
        let down = by_chain.iter().find(|c| c[0].chain == 2 * l.id + 1);
        let (Some(up), Some(down)) = (up, down) else {
            continue;
        };
        let down: Vec<_> = down.iter().rev().cloned().collect();
        for w in find_windows(up, &down, ATTRACTOR_TOL) {
            let mid = (w.lo + w.hi) / 2;
            windows.push(WindowRow {
                line: l.id,
                line_value: l.value,
                omega_lo: omega(&up[w.lo].params),
                omega_hi: omega(&up[w.hi].params),
                points: (w.hi - w.lo + 1) as u32,
                omega_mid: omega(&up[mid].params),
                up: Side::of(&up[mid]),
                down: Side::of(&down[mid]),
            });
        }
    }
    Some(SweepResult {
        records,
        jumps,
        windows,
        refine_cases,
    })
}

/// A jump found on the grid: chain id, the cases before and after, what changed.
type Found<P> = (u64, CaseRecord<P>, CaseRecord<P>, String);

/// Records grouped by chain (the input is in (chain, index) order).
fn split_chains<P>(records: &[CaseRecord<P>]) -> Vec<&[CaseRecord<P>]> {
    records.chunk_by(|a, b| a.chain == b.chain).collect()
}

/// Bisect every jump's ω bracket down to `width`: each trial case starts from
/// the final state of the last case known to be on the `before` branch. All
/// jumps' trials of one round run together in lanes. Returns per jump the
/// final bracket (before side, after side) and the trial count.
fn bisect<M: Oscillator>(
    model: &M,
    settings: &Settings,
    found: &[Found<M::Params>],
    width: f64,
    threads: usize,
    stop: &AtomicBool,
) -> Option<Vec<(f64, f64, usize)>> {
    let omega = |p: &M::Params| model.omega(p);
    // (last before-branch record, ω on the after side, trials so far)
    let mut state: Vec<(CaseRecord<M::Params>, f64, usize)> = found
        .iter()
        .map(|(_, a, b, _)| (a.clone(), omega(&b.params), 0))
        .collect();
    loop {
        let open: Vec<usize> = (0..state.len())
            .filter(|&k| {
                let (a, hi, _) = &state[k];
                (omega(&a.params) - hi).abs() > width && a.status == Status::Ok
            })
            .collect();
        if open.is_empty() {
            break;
        }
        let trials: Vec<Chain<M::Params>> = open
            .iter()
            .map(|&k| {
                let (a, hi, _) = &state[k];
                let mid = 0.5 * (omega(&a.params) + hi);
                Chain {
                    id: k as u64,
                    points: vec![model.with_omega(&a.params, mid)],
                    start: Some((a.x_end, a.v_end)),
                }
            })
            .collect();
        let done = Mutex::new(Vec::new());
        let finished = run_until::<Wide, M>(
            model,
            settings,
            &trials,
            threads,
            &|r| done.lock().expect("no panic holds the lock").push(r),
            stop,
        );
        if !finished {
            return None;
        }
        let mut done = done.into_inner().expect("no panic holds the lock");
        done.sort_by_key(|r| r.chain);
        for t in done {
            let k = t.chain as usize;
            let after = &found[k].2;
            let (a, hi, n) = &mut state[k];
            *n += 1;
            if same_branch(&t, a, after) {
                *a = t;
            } else {
                *hi = omega(&t.params);
            }
        }
    }
    Some(
        state
            .into_iter()
            .map(|(a, hi, n)| (omega(&a.params), hi, n))
            .collect(),
    )
}

use crate::output::{Column, Values};

fn f64s<T>(name: &str, rows: &[T], f: impl Fn(&T) -> f64) -> Column {
    Column {
        name: name.into(),
        values: Values::F64(rows.iter().map(f).collect()),
    }
}

fn strs<T>(name: &str, rows: &[T], f: impl Fn(&T) -> String) -> Column {
    Column {
        name: name.into(),
        values: Values::Str(rows.iter().map(f).collect()),
    }
}

fn side_columns<T>(prefix: &str, rows: &[T], side: impl Fn(&T) -> Side) -> Vec<Column> {
    vec![
        f64s(&format!("x_rms_{prefix}"), rows, |r| side(r).x_rms),
        f64s(&format!("x_mean_{prefix}"), rows, |r| side(r).x_mean),
        Column {
            name: format!("period_{prefix}"),
            values: Values::U32(rows.iter().map(|r| side(r).period).collect()),
        },
        strs(&format!("regime_{prefix}"), rows, |r| {
            side(r).regime.to_string()
        }),
        strs(&format!("class_{prefix}"), rows, |r| {
            side(r).class.to_string()
        }),
        strs(&format!("status_{prefix}"), rows, |r| {
            side(r).status.to_string()
        }),
    ]
}

/// Columns of the `jumps` table; `line_param` names the line parameter.
pub fn jumps_columns(rows: &[JumpRow], line_param: &str) -> Vec<Column> {
    let mut c = vec![
        Column {
            name: "line".into(),
            values: Values::U64(rows.iter().map(|r| r.line).collect()),
        },
        strs("direction", rows, |r| r.direction.to_string()),
        strs("line_param", rows, |_| line_param.to_string()),
        f64s("line_value", rows, |r| r.line_value),
        f64s("omega_before", rows, |r| r.omega_before),
        f64s("omega_after", rows, |r| r.omega_after),
        f64s("omega_jump", rows, |r| r.omega_jump),
        f64s("omega_width", rows, |r| r.omega_width),
        strs("changed", rows, |r| r.changed.clone()),
    ];
    c.extend(side_columns("before", rows, |r| r.before));
    c.extend(side_columns("after", rows, |r| r.after));
    c
}

/// Columns of the `windows` table; `line_param` names the line parameter.
pub fn windows_columns(rows: &[WindowRow], line_param: &str) -> Vec<Column> {
    let mut c = vec![
        Column {
            name: "line".into(),
            values: Values::U64(rows.iter().map(|r| r.line).collect()),
        },
        strs("line_param", rows, |_| line_param.to_string()),
        f64s("line_value", rows, |r| r.line_value),
        f64s("omega_lo", rows, |r| r.omega_lo),
        f64s("omega_hi", rows, |r| r.omega_hi),
        Column {
            name: "points".into(),
            values: Values::U32(rows.iter().map(|r| r.points).collect()),
        },
        f64s("omega_mid", rows, |r| r.omega_mid),
    ];
    c.extend(side_columns("up", rows, |r| r.up));
    c.extend(side_columns("down", rows, |r| r.down));
    c
}
