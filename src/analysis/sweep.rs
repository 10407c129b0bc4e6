//! Frequency sweeps: continuation chains in lanes, jumps refined by
//! bisection, coexistence windows between the up- and down-sweep of a line.
//!
//! A line is a list of cases at ascending ω that differ from each other only
//! in ω. Its up-sweep visits them in order and its down-sweep in reverse, each
//! case starting from the final state of the one before, as a slowly tuned
//! test rig would. All chains (every line, both directions) run side by side
//! in lanes; a chain's id is `2·line + 0` (up) or `2·line + 1` (down).

use crate::analysis::jumps::{Change, JumpTol, find_jumps, same_branch};
use crate::analysis::windows::{CasePair, confirm, find_windows, probes};
use crate::engine::oscillator::Oscillator;
use crate::engine::record::{CaseRecord, Class, Regime, Status};
use crate::lanes::Wide;
use std::collections::BTreeMap;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Condvar, Mutex};

use crate::analysis::starts::{self, Point, StartRow};

use crate::engine::batch::{self, Chain, Settings, run_then};
use crate::plan::lines::{ChainId, Line, chains, direction_of};
use crate::plan::range::Direction;

/// Tolerance of attractor comparison (relative to the orbit's size).
pub const ATTRACTOR_TOL: f64 = 1e-3;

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
    /// The fold or period doubling of the branch the sweep was on that
    /// the jump falls off, (kind, ω), when orbits were continued and one
    /// was found ([`crate::analysis::continuation::explain`]).
    pub bifurcation: Option<(&'static str, f64)>,
}

/// An ω interval of a line where more than one attractor was found (a row
/// of the `windows` table): where the up- and down-sweep settle on
/// different attractors (`source` "sweeps"), or, with `--starts`, where the
/// starts found more than one attractor at every point (`source` "starts").
#[derive(Clone, Debug, PartialEq)]
pub struct WindowRow {
    pub line: u64,
    /// "sweeps" or "starts".
    pub source: &'static str,
    pub line_value: f64,
    /// First and last grid ω where the sweeps disagree.
    pub omega_lo: f64,
    pub omega_hi: f64,
    /// Grid points inside.
    pub points: u32,
    /// Two attractors at the grid point in the middle of the window: for
    /// "sweeps" the up- and the down-sweep's; for "starts" the first case's
    /// there (the up-sweep's, if it ran) and the first other attractor.
    pub omega_mid: f64,
    pub up: Side,
    pub down: Side,
    /// Distinct attractors when observed again over a longer record
    /// ([`confirm`]): true at one of the window's re-observed points (every
    /// point of a short window, else its ends and middle; for "starts" its
    /// middle). False: the same attractor seen twice, or a transient that
    /// had not settled; summaries and plots count confirmed windows only.
    pub confirmed: bool,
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
    /// With starts: per record (in `records` order) the number of distinct
    /// attractors at its point and its own label there; empty without.
    pub attractors: Vec<(u32, i64)>,
    /// With starts: every start, by (line, ω index).
    pub starts: Vec<StartRow<P>>,
}

impl<P> SweepResult<P> {
    /// One result of the results of disjoint sets of whole lines, as
    /// [`analyse`] would give for all of them at once: everything it finds
    /// at a line depends on that line's records only, and the rows go in
    /// its order (records by chain and index, jumps by chain, windows and
    /// starts by line and ω).
    pub fn merge(parts: Vec<SweepResult<P>>) -> SweepResult<P> {
        let mut rows = Vec::new();
        let mut out = SweepResult {
            records: Vec::new(),
            jumps: Vec::new(),
            windows: Vec::new(),
            refine_cases: 0,
            attractors: Vec::new(),
            starts: Vec::new(),
        };
        for p in parts {
            // A part's attractors are one a record, or none without starts.
            let n = p.records.len();
            let a = p
                .attractors
                .into_iter()
                .map(Some)
                .chain(std::iter::repeat(None));
            rows.extend(p.records.into_iter().zip(a.take(n)));
            out.jumps.extend(p.jumps);
            out.windows.extend(p.windows);
            out.refine_cases += p.refine_cases;
            out.starts.extend(p.starts);
        }
        rows.sort_by_key(|(r, _)| (r.chain, r.index));
        for (r, a) in rows {
            out.records.push(r);
            out.attractors.extend(a);
        }
        // Stable sorts keep each line's own order within it.
        out.jumps.sort_by_key(|j| (j.line, j.direction != "up"));
        out.windows.sort_by(window_order);
        out.starts.sort_by_key(|s| (s.group, s.point));
        out
    }
}

/// The order of the `windows` table: by line, source and ω.
fn window_order(a: &WindowRow, b: &WindowRow) -> std::cmp::Ordering {
    (a.line, a.source)
        .cmp(&(b.line, b.source))
        .then(a.omega_lo.total_cmp(&b.omega_lo))
}

/// What to find beyond the sweeps themselves.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Analysis {
    /// Refine each jump by bisection to this width in ω.
    pub refine: Option<f64>,
    /// Extra initial conditions per point ([`crate::analysis::starts`]); 0: none.
    pub starts: u32,
}

/// Run a sweep map: every chain in lanes on `threads` threads, then jumps
/// (refined if asked), starts if asked, and coexistence windows.
pub fn run<M: Oscillator>(
    model: &M,
    settings: &Settings,
    lines: &[Line<M::Params>],
    direction: Direction,
    analysis: Analysis,
    threads: usize,
) -> SweepResult<M::Params> {
    let never = AtomicBool::new(false);
    run_until(
        model,
        settings,
        (lines, direction),
        analysis,
        threads,
        &never,
        &|| {},
    )
    .expect("never stopped")
}

/// The lines of a sweep map being run: their cases still to come and
/// records so far, those whose records are all in, and what their analyses
/// found.
struct Lines<P> {
    open: BTreeMap<u64, (usize, Vec<CaseRecord<P>>)>,
    ready: Vec<(u64, Vec<CaseRecord<P>>)>,
    results: Vec<SweepResult<P>>,
    stopped: bool,
}

/// [`run`] that calls `on_case` as each case (of the sweeps and of the
/// starts) finishes; `None` if `stop` was set. The chains are serial, so
/// some workers run out of chains while the others finish their last ones:
/// such a worker analyses the lines already in, one at a time and on its
/// own core, until the last case is in. The lines left then are analysed
/// together on all threads. Each line's results depend on its own records
/// only ([`SweepResult::merge`]), so not on who analysed it when.
pub fn run_until<M: Oscillator>(
    model: &M,
    settings: &Settings,
    (lines, direction): (&[Line<M::Params>], Direction),
    analysis: Analysis,
    threads: usize,
    stop: &AtomicBool,
    on_case: &(dyn Fn() + Sync),
) -> Option<SweepResult<M::Params>> {
    let chains = chains(lines, direction);
    let mut open = BTreeMap::new();
    for c in &chains {
        let line = open.entry(ChainId(c.id).line()).or_insert((0, Vec::new()));
        line.0 += c.points.len();
    }
    open.retain(|_, (n, _)| *n > 0);
    let state = Mutex::new(Lines {
        open,
        ready: Vec::new(),
        results: Vec::new(),
        stopped: false,
    });
    let changed = Condvar::new();
    let lock = || state.lock().expect("no panic holds the lock");
    let of = |ids: &[u64]| -> Vec<Line<M::Params>> {
        let ids: std::collections::BTreeSet<u64> = ids.iter().copied().collect();
        lines
            .iter()
            .filter(|l| ids.contains(&l.id))
            .cloned()
            .collect()
    };
    // Analyse lines `ids` (records: theirs) on `threads` threads.
    let analyse_lines = |ids: &[u64], mut records: Vec<CaseRecord<M::Params>>, threads| {
        records.sort_by_key(|r| (r.chain, r.index));
        let r = analyse(
            model,
            settings,
            &of(ids),
            records,
            analysis,
            threads,
            stop,
            on_case,
        );
        let mut w = lock();
        match r {
            Some(r) => w.results.push(r),
            None => w.stopped = true,
        }
    };
    let sink = |r: CaseRecord<M::Params>| {
        {
            let mut w = lock();
            let line = ChainId(r.chain).line();
            let (left, records) = w.open.get_mut(&line).expect("a line of this map");
            records.push(r);
            *left -= 1;
            if *left == 0 {
                let (_, records) = w.open.remove(&line).expect("just seen");
                w.ready.push((line, records));
                changed.notify_all();
            }
        }
        on_case();
    };
    let idle = || {
        loop {
            let mut w = lock();
            // Nothing in yet, but more to come.
            while w.ready.is_empty() && !w.open.is_empty() {
                if stop.load(Ordering::Relaxed) {
                    return;
                }
                let timeout = std::time::Duration::from_millis(20);
                w = changed
                    .wait_timeout(w, timeout)
                    .expect("no panic holds the lock")
                    .0;
            }
            if w.ready.is_empty() {
                return;
            }
            if w.open.is_empty() {
                // The last case is in: the rest together, on all threads.
                let rest = std::mem::take(&mut w.ready);
                drop(w);
                let ids: Vec<u64> = rest.iter().map(|l| l.0).collect();
                let records = rest.into_iter().flat_map(|l| l.1).collect();
                return analyse_lines(&ids, records, threads);
            }
            let (id, records) = w.ready.remove(0);
            drop(w);
            analyse_lines(&[id], records, 1);
        }
    };
    let finished = run_then::<Wide, M>(model, settings, &chains, threads, &sink, stop, &idle);
    let w = state.into_inner().expect("no panic holds the lock");
    if !finished || w.stopped {
        return None;
    }
    assert!(
        w.open.is_empty() && w.ready.is_empty(),
        "every line analysed"
    );
    Some(SweepResult::merge(w.results))
}

/// Jumps, starts and windows of finished sweeps (`records` in (chain, index)
/// order), calling `on_start` as each start finishes; `None` if `stop` was
/// set during the refinement or the starts.
#[allow(clippy::too_many_arguments)]
pub fn analyse<M: Oscillator>(
    model: &M,
    settings: &Settings,
    lines: &[Line<M::Params>],
    records: Vec<CaseRecord<M::Params>>,
    analysis: Analysis,
    threads: usize,
    stop: &AtomicBool,
    on_start: &(dyn Fn() + Sync),
) -> Option<SweepResult<M::Params>> {
    let refine = analysis.refine;
    let omega = |p: &M::Params| model.omega(p);
    let value = |chain: u64| {
        lines
            .iter()
            .find(|l| l.id == ChainId(chain).line())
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
            line: ChainId(*id).line(),
            direction: direction_of(*id),
            line_value: value(*id),
            omega_before: omega(&a.params),
            omega_after: omega(&b.params),
            omega_jump: 0.5 * (lo + hi),
            omega_width: (hi - lo).abs(),
            before: Side::of(a),
            after: Side::of(b),
            changed: changed.clone(),
            bifurcation: None,
        })
        .collect();
    let mut windows = Vec::new();
    // Per window, the (up, down) pairs its confirmation observes again.
    let mut checks: Vec<Vec<CasePair<'_, M::Params>>> = Vec::new();
    for l in lines {
        let up = by_chain.iter().find(|c| c[0].chain == ChainId::up(l.id).0);
        let down = by_chain
            .iter()
            .find(|c| c[0].chain == ChainId::down(l.id).0);
        let (Some(up), Some(down)) = (up, down) else {
            continue;
        };
        let down: Vec<&CaseRecord<M::Params>> = down.iter().rev().collect();
        for w in find_windows(up, &down, ATTRACTOR_TOL) {
            let mid = (w.lo + w.hi) / 2;
            checks.push(probes(&w).into_iter().map(|k| (&up[k], down[k])).collect());
            windows.push(WindowRow {
                line: l.id,
                source: "sweeps",
                line_value: l.value,
                omega_lo: omega(&up[w.lo].params),
                omega_hi: omega(&up[w.hi].params),
                points: (w.hi - w.lo + 1) as u32,
                omega_mid: omega(&up[mid].params),
                up: Side::of(&up[mid]),
                down: Side::of(down[mid]),
                confirmed: false,
            });
        }
    }
    let found = match analysis.starts {
        0 => None,
        n => Some(multi_start(
            model,
            settings,
            lines,
            &by_chain,
            (n, threads),
            stop,
            on_start,
        )?),
    };
    let (attractors, starts) = if let Some(found) = &found {
        for (row, pair) in start_windows(model, lines, found) {
            windows.push(row);
            checks.push(vec![pair]);
        }
        let per_record = records
            .iter()
            .map(|r| {
                let (f, anchors) = &found[&point_of(lines, r)];
                let i = anchors
                    .iter()
                    .position(|a| a.chain == r.chain)
                    .expect("every record anchors its point");
                (f.attractors, f.anchor_labels[i])
            })
            .collect();
        let mut keys: Vec<&(u64, u32)> = found.keys().collect();
        keys.sort();
        let keys: Vec<(u64, u32)> = keys.into_iter().copied().collect();
        let f: Vec<starts::PointStarts<M::Params>> =
            keys.iter().map(|k| found[k].0.clone()).collect();
        (per_record, starts::rows(&keys, &f))
    } else {
        (Vec::new(), Vec::new())
    };
    let flat: Vec<_> = checks.iter().flatten().copied().collect();
    let mut distinct = confirm(model, settings, &flat, threads, stop)?.into_iter();
    for (w, c) in windows.iter_mut().zip(&checks) {
        w.confirmed = distinct.by_ref().take(c.len()).fold(false, |a, d| a | d);
    }
    windows.sort_by(window_order);
    Some(SweepResult {
        records,
        jumps,
        windows,
        refine_cases,
        attractors,
        starts,
    })
}

/// Per point (line, ω index): what its starts found, and its anchors (the
/// sweep records there) in anchor order.
type Starts<'a, P> = BTreeMap<(u64, u32), (starts::PointStarts<P>, Vec<&'a CaseRecord<P>>)>;

/// The (line, ascending ω index) of a sweep record.
fn point_of<P>(lines: &[Line<P>], r: &CaseRecord<P>) -> (u64, u32) {
    let line = ChainId(r.chain).line();
    let n = lines
        .iter()
        .find(|l| l.id == line)
        .map_or(0, |l| l.points.len() as u32);
    let k = if ChainId(r.chain).is_up() {
        r.index
    } else {
        n - 1 - r.index
    };
    (line, k)
}

/// Run `n` starts at every point of every line, anchored on the sweep
/// records there.
fn multi_start<'a, M: Oscillator>(
    model: &M,
    settings: &Settings,
    lines: &[Line<M::Params>],
    by_chain: &[&'a [CaseRecord<M::Params>]],
    (n, threads): (u32, usize),
    stop: &AtomicBool,
    on_start: &(dyn Fn() + Sync),
) -> Option<Starts<'a, M::Params>> {
    let mut anchors: BTreeMap<(u64, u32), Vec<&CaseRecord<M::Params>>> = BTreeMap::new();
    for r in by_chain.iter().flat_map(|c| c.iter()) {
        anchors.entry(point_of(lines, r)).or_default().push(r);
    }
    let keys: Vec<(u64, u32)> = anchors.keys().copied().collect();
    let points: Vec<Point<M::Params>> = keys
        .iter()
        .map(|k| {
            let a = &anchors[k];
            Point {
                params: a[0].params.clone(),
                anchors: a.clone(),
            }
        })
        .collect();
    let found = starts::run(model, settings, &points, n, threads, stop, on_start)?;
    Some(
        keys.into_iter()
            .zip(found)
            .map(|(k, f)| {
                let a = anchors[&k].clone();
                (k, (f, a))
            })
            .collect(),
    )
}

/// Windows of source "starts": per line, the maximal runs of ω indices
/// where more than one attractor was found, each with the two cases of its
/// middle that [`confirm`] observes again.
fn start_windows<'a, M: Oscillator>(
    model: &M,
    lines: &[Line<M::Params>],
    found: &'a Starts<'a, M::Params>,
) -> Vec<(WindowRow, CasePair<'a, M::Params>)> {
    let mut out = Vec::new();
    for l in lines {
        let many = |k: usize| {
            found
                .get(&(l.id, k as u32))
                .is_some_and(|f| f.0.attractors > 1)
        };
        let mut k = 0;
        while k < l.points.len() {
            if !many(k) {
                k += 1;
                continue;
            }
            let lo = k;
            while k + 1 < l.points.len() && many(k + 1) {
                k += 1;
            }
            let (hi, mid) = (k, (lo + k) / 2);
            let (f, anchors) = &found[&(l.id, mid as u32)];
            // The first labelled case at the point and the first with
            // another label, among the anchors and then the starts.
            let cases: Vec<(i64, &CaseRecord<M::Params>)> = f
                .anchor_labels
                .iter()
                .zip(anchors)
                .map(|(&lab, a)| (lab, *a))
                .chain(f.starts.iter().map(|s| (s.label, &s.record)))
                .filter(|c| c.0 > 0)
                .collect();
            let a = cases[0];
            let b = cases.iter().find(|c| c.0 != a.0).copied().unwrap_or(a);
            let row = WindowRow {
                line: l.id,
                source: "starts",
                line_value: l.value,
                omega_lo: model.omega(&l.points[lo]),
                omega_hi: model.omega(&l.points[hi]),
                points: (hi - lo + 1) as u32,
                omega_mid: model.omega(&l.points[mid]),
                up: Side::of(a.1),
                down: Side::of(b.1),
                confirmed: false,
            };
            out.push((row, (a.1, b.1)));
            k += 1;
        }
    }
    out
}

/// A jump found on the grid: chain id, the cases before and after, what changed.
type Bracket<P> = (u64, CaseRecord<P>, CaseRecord<P>, String);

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
    found: &[Bracket<M::Params>],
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
                Chain::single(
                    k as u64,
                    model.with_omega(&a.params, mid),
                    Some((a.x_end, a.v_end)),
                )
            })
            .collect();
        let done = Mutex::new(Vec::new());
        let finished = batch::run_until::<Wide, M>(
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
