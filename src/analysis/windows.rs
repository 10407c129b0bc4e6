//! Coexistence windows: ω intervals where the up and down sweeps settle on
//! different attractors (docs/MODEL.md, "Sweeps"), each confirmed or not by
//! observing its two states again over a longer record ([`confirm`]).

use std::borrow::Borrow;
use std::sync::Mutex;
use std::sync::atomic::AtomicBool;

use super::attractors::{approaches, same_attractor};
use crate::analysis::basin::{OBSERVE_RECORD, TRANSIENT};
use crate::analysis::labels::{TOL, attractor_orbit, same, settled};
use crate::engine::batch::{Chain, Periods, Settings, run_until};
use crate::engine::oscillator::Oscillator;
use crate::engine::record::{CaseRecord, Status};
use crate::lanes::Wide;

/// A maximal run of grid points where the two sweeps disagree.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Window {
    /// First disagreeing grid index (ascending ω).
    pub lo: usize,
    /// Last disagreeing grid index, inclusive.
    pub hi: usize,
}

impl Window {
    /// Number of grid points in the window.
    pub fn len(&self) -> usize {
        self.hi - self.lo + 1
    }

    /// Always false: a window holds at least one point.
    pub fn is_empty(&self) -> bool {
        false
    }

    /// (ω of the first, ω of the last disagreeing point) through the `omega`
    /// accessor, e.g. `|p: &Params| p.omega`, on either sweep's records
    /// (indexed by ascending ω). The true window edges lie between these and
    /// the agreeing neighbours outside them.
    pub fn omegas<P>(&self, grid: &[CaseRecord<P>], omega: impl Fn(&P) -> f64) -> (f64, f64) {
        (omega(&grid[self.lo].params), omega(&grid[self.hi].params))
    }
}

/// The coexistence windows of an up and a down sweep over one ω grid.
///
/// BOTH slices are indexed by ascending ω (the caller reverses the down
/// sweep), so `up[k]` and `down[k]` are the two sweeps' cases at the same ω.
/// Returns, in ascending order, the maximal runs of consecutive indices `k`
/// with `!same_attractor(&up[k], &down[k], tol)`; runs separated by a single
/// agreeing point stay separate.
///
/// The slices should have equal lengths (checked in debug builds); otherwise
/// only the first `min(up.len(), down.len())` points are compared.
///
/// # Method
/// One pass over the grid with [`same_attractor`], opening a window at the
/// first disagreeing point after an agreeing one and closing it at the last
/// disagreeing point of the run.
pub fn find_windows<P, U: Borrow<CaseRecord<P>>, D: Borrow<CaseRecord<P>>>(
    up: &[U],
    down: &[D],
    tol: f64,
) -> Vec<Window> {
    debug_assert_eq!(
        up.len(),
        down.len(),
        "up and down sweeps on different grids"
    );
    let mut out = Vec::new();
    let mut open: Option<usize> = None;
    for (k, (u, d)) in up.iter().zip(down).enumerate() {
        let differ = !same_attractor(u.borrow(), d.borrow(), tol);
        match (differ, open) {
            (true, None) => open = Some(k),
            (false, Some(lo)) => {
                out.push(Window { lo, hi: k - 1 });
                open = None;
            }
            _ => {}
        }
    }
    if let Some(lo) = open {
        out.push(Window {
            lo,
            hi: up.len().min(down.len()) - 1,
        });
    }
    out
}

/// The grid indices of a window that [`confirm`] observes again: every
/// point of a window of up to three points, else its first, middle and
/// last.
pub fn probes(w: &Window) -> Vec<usize> {
    if w.len() <= 3 {
        (w.lo..=w.hi).collect()
    } else {
        vec![w.lo, (w.lo + w.hi) / 2, w.hi]
    }
}

/// Two cases at one parameter point, such as the up- and the down-sweep's.
pub type CasePair<'a, P> = (&'a CaseRecord<P>, &'a CaseRecord<P>);

/// Observation rounds of [`confirm`] at most: a pair still open after the
/// first goes on for up to this many rounds in all (about 3,000 periods),
/// which outlasts most transient chaos.
pub const CONFIRM_ROUNDS: u32 = 8;

/// What one round of [`confirm`] makes of a pair of observations.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Verdict {
    Distinct,
    Same,
    /// Not yet decided: a non-periodic side that may still be a transient.
    Open,
}

/// The verdict on two observations at one parameter point (see [`confirm`]).
fn verdict<P>(a: &CaseRecord<P>, b: &CaseRecord<P>) -> Verdict {
    let v = |distinct: bool| {
        if distinct {
            Verdict::Distinct
        } else {
            Verdict::Same
        }
    };
    if a.status != Status::Ok || b.status != Status::Ok {
        return v(a.status != b.status);
    }
    let (oa, ob) = (attractor_orbit(a, TOL), attractor_orbit(b, TOL));
    match (a.period > 0, b.period > 0) {
        (true, true) => v(!same(a, &oa, b, &ob, TOL)),
        (true, false) if approaches(&b.strobe, &oa) => Verdict::Same,
        (false, true) if approaches(&a.strobe, &ob) => Verdict::Same,
        (false, false) if settled(a) && settled(b) && same(a, &oa, b, &ob, TOL) => Verdict::Same,
        _ => Verdict::Open,
    }
}

/// Whether each pair of cases (two states at the same parameters, e.g. the
/// up- and the down-sweep's at one ω) holds two distinct attractors when
/// both are observed again over longer records; `None` if `stop` was set.
///
/// A sweep's record is short (64–100 periods): two records of one chaotic
/// attractor fill its region differently, a slow transient still drifting
/// towards an orbit looks like another attractor, and transient chaos can
/// outlast the transient. So a single disagreeing grid point is often
/// noise. Observing again settles it, as `gearscan basin` does for the
/// attractors it labels.
///
/// # Method
/// A pair with a case that did not end `ok` is distinct iff the statuses
/// differ (there is no state to go on from). Otherwise each case runs
/// again as a one-case chain from its final state (x_end, x′_end) at phase
/// 0: [`TRANSIENT`] periods, then max([`OBSERVE_RECORD`], the settings'
/// record) periods, with the scenario's other settings. The two
/// observations are then
/// - two periodic orbits: distinct iff they are not one orbit by the rule
///   of basin labels ([`label`](crate::analysis::labels::label) at
///   [`TOL`]: up to cyclic shifts and reduction to the shortest period);
/// - a periodic orbit and a non-periodic record whose samples are settling
///   onto it ([`approaches`]: a slow transient next to a bifurcation,
///   classed quasi-periodic when its λ₁ is within the threshold of zero):
///   the same;
/// - two non-periodic records of one attractor (the region of their 400
///   strobe samples and their x_rms, as
///   [`label`](crate::analysis::labels::label) matches them): the same;
/// - otherwise open: each non-periodic side goes on from where it stopped
///   for another record, and the pair is judged again, up to
///   [`CONFIRM_ROUNDS`] rounds. A pair still open after the last is
///   distinct iff both sides [`settled`] (a chaotic attractor that lasted
///   ~3,000 periods beside a periodic orbit; an unconverged transient
///   confirms nothing).
///
/// Every round runs all its cases together in lanes; results depend only
/// on the pairs, not on the threads or lane width.
pub fn confirm<M: Oscillator>(
    model: &M,
    settings: &Settings,
    pairs: &[CasePair<'_, M::Params>],
    threads: usize,
    stop: &AtomicBool,
) -> Option<Vec<bool>> {
    let longest = pairs
        .iter()
        .map(|(a, _)| settings.periods(model.omega(&a.params)).1)
        .fold(OBSERVE_RECORD, u32::max);
    let observe = |transient| Settings {
        transient: Periods::Fixed(transient),
        record: Periods::Fixed(longest),
        // Its own rounds go on from undecided states.
        extend: 0,
        ..settings.clone()
    };
    // Each side's latest record, and each pair's verdict so far.
    let mut sides: Vec<[CaseRecord<M::Params>; 2]> = pairs
        .iter()
        .map(|(a, b)| [(*a).clone(), (*b).clone()])
        .collect();
    // Pairs with both sides ok are observed; the others are judged now.
    let mut verdicts: Vec<Verdict> = pairs
        .iter()
        .map(|(a, b)| match (a.status, b.status) {
            (Status::Ok, Status::Ok) => Verdict::Open,
            _ => verdict(a, b),
        })
        .collect();
    for round in 0..CONFIRM_ROUNDS {
        // The sides to run: both at first, then the non-periodic ones.
        let todo: Vec<(usize, usize)> = (0..pairs.len())
            .filter(|&i| verdicts[i] == Verdict::Open)
            .flat_map(|i| [(i, 0), (i, 1)])
            .filter(|&(i, j)| round == 0 || sides[i][j].period == 0)
            .collect();
        if todo.is_empty() {
            break;
        }
        let chains: Vec<Chain<M::Params>> = todo
            .iter()
            .enumerate()
            .map(|(id, &(i, j))| {
                let r = &sides[i][j];
                Chain::single(id as u64, r.params.clone(), Some((r.x_end, r.v_end)))
            })
            .collect();
        let out = Mutex::new(Vec::with_capacity(chains.len()));
        let sink = |r: CaseRecord<M::Params>| out.lock().expect("no panics holding it").push(r);
        let transient = if round == 0 { TRANSIENT } else { 0 };
        if !run_until::<Wide, M>(model, &observe(transient), &chains, threads, &sink, stop) {
            return None;
        }
        for r in out.into_inner().expect("no panics holding it") {
            let (i, j) = todo[r.chain as usize];
            sides[i][j] = r;
        }
        for (i, v) in verdicts.iter_mut().enumerate() {
            if *v == Verdict::Open {
                *v = verdict(&sides[i][0], &sides[i][1]);
            }
        }
    }
    Some(
        verdicts
            .iter()
            .zip(&sides)
            .map(|(v, [a, b])| match v {
                Verdict::Distinct => true,
                Verdict::Same => false,
                Verdict::Open => settled(a) && settled(b),
            })
            .collect(),
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::analysis::attractors::tests::case;

    /// Up and down sweeps on `n` points of ω = 0.7 + 0.01 k: both on a
    /// period-1 orbit, except that the down sweep sits on a period-2 orbit
    /// at the indices in `differ`.
    fn sweeps(
        n: usize,
        differ: impl Fn(usize) -> bool,
    ) -> (Vec<CaseRecord<f64>>, Vec<CaseRecord<f64>>) {
        let p1 = |w: f64| case(w, 1, vec![(1.0 + w, -w); 8]);
        let p2 = |w: f64| {
            case(
                w,
                2,
                (0..8).map(|j| (1.0 + w + (j % 2) as f64, -w)).collect(),
            )
        };
        let up: Vec<_> = (0..n).map(|k| p1(0.7 + 0.01 * k as f64)).collect();
        let down = (0..n)
            .map(|k| {
                let w = 0.7 + 0.01 * k as f64;
                if differ(k) { p2(w) } else { p1(w) }
            })
            .collect();
        (up, down)
    }

    #[test]
    fn one_window() {
        let (up, down) = sweeps(12, |k| (3..=6).contains(&k));
        let w = find_windows(&up, &down, 1e-3);
        assert_eq!(w, vec![Window { lo: 3, hi: 6 }]);
        assert_eq!(w[0].len(), 4);
        let (w0, w1) = w[0].omegas(&up, |w| *w);
        assert!((w0 - 0.73).abs() < 1e-12 && (w1 - 0.76).abs() < 1e-12);
    }

    #[test]
    fn two_windows_stay_separate() {
        let (up, down) = sweeps(12, |k| (2..=4).contains(&k) || (6..=7).contains(&k));
        assert_eq!(
            find_windows(&up, &down, 1e-3),
            vec![Window { lo: 2, hi: 4 }, Window { lo: 6, hi: 7 }]
        );
    }

    #[test]
    fn windows_at_the_ends_and_none() {
        let (up, down) = sweeps(10, |k| k <= 1 || k >= 8);
        assert_eq!(
            find_windows(&up, &down, 1e-3),
            vec![Window { lo: 0, hi: 1 }, Window { lo: 8, hi: 9 }]
        );
        let (up, down) = sweeps(10, |_| false);
        assert!(find_windows(&up, &down, 1e-3).is_empty());
        assert!(find_windows::<f64, CaseRecord<f64>, CaseRecord<f64>>(&[], &[], 1e-3).is_empty());
    }
}
