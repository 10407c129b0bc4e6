//! Basins of attraction: which attractor each initial condition of a grid
//! settles on, and how the attractors continue across a range of ω
//! (`gearscan basin`).
//!
//! Every initial condition (x0, x0′) at phase 0 is one single-case
//! [`Chain`]; all of them run side by side in lanes ([`crate::engine::batch`]). A case
//! that has not settled after one round (transient + record) continues from
//! where it stopped for another round, up to [`BasinOptions::rounds`]. Settled
//! cases are then labelled by matching their strobe orbits ([`label`]), each
//! attractor's first initial condition is run once more to observe it
//! ([`Attractor::record`]), and over a range of ω the labels are carried
//! from one value to the next ([`continue_labels`]).
//!
//! [`basin`] works for any [`Oscillator`] (the tests use the Duffing
//! oscillator of [`crate::models::duffing`]); `gearscan basin` (`jobs::basin`) runs a
//! scenario and writes the tables `basins` and `attractors`.

use serde::Serialize;

use crate::analysis::attractors::centroid_distance;
use crate::analysis::labels::{TOL, UNSETTLED, attractor_orbit, label, period_of, same, settled};
use crate::engine::batch::{Chain, Periods, Settings, collect};
use crate::engine::oscillator::Oscillator;
use crate::engine::record::{CaseRecord, Class, Status};
use crate::lanes::Wide;
use crate::plan::range::Range;

/// Transient periods of one settling round, unless `--transient` is given.
pub const TRANSIENT: u32 = 50;
/// Recorded periods of one settling round, unless `--record` is given:
/// enough to detect periods up to 16.
pub const RECORD: u32 = 32;
/// Settling rounds: a case not periodic after a round continues from where
/// it stopped, up to this many rounds in all.
pub const ROUNDS: u32 = 4;
/// Periods recorded when an attractor's representative is observed: long
/// enough that a chaotic attractor's box and x_rms are its own, not a
/// sample's.
pub const OBSERVE_RECORD: u32 = 400;
/// Largest relative centroid distance at which an attractor at one ω
/// continues one at the previous ω ([`continue_labels`]): the values of a
/// range should be close enough that an attractor moves by less than this
/// fraction of its size from one to the next.
pub const MATCH_TOL: f64 = 0.3;
/// Points per axis of the default grid for one ω.
pub const GRID_POINTS: usize = 100;
/// Points per axis of the default grid for a range of ω.
pub const RANGE_GRID_POINTS: usize = 40;

/// A rectangular grid of initial conditions (x0, x0′) at phase 0, in
/// row-major order: index `ix · v0.count + iv`, x0 varying slowest.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct IcGrid {
    pub x0: Range,
    pub v0: Range,
}

impl IcGrid {
    /// Number of initial conditions.
    pub fn len(&self) -> usize {
        self.x0.count * self.v0.count
    }

    /// True for a grid without points (ranges never are).
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The initial conditions in index order.
    pub fn points(&self) -> Vec<(f64, f64)> {
        let vs = self.v0.values();
        self.x0
            .values()
            .into_iter()
            .flat_map(|x| vs.iter().map(move |&v| (x, v)))
            .collect()
    }

    /// (ix, iv) of index `i`.
    pub fn cell(&self, i: usize) -> (usize, usize) {
        (i / self.v0.count, i % self.v0.count)
    }
}

/// How the initial conditions of a basin are integrated and judged.
#[derive(Clone, Debug, PartialEq)]
pub struct BasinOptions {
    /// One settling round: its transient and record, tolerances and the
    /// Lyapunov switch. (Keep the exponents on: their error control refines
    /// the steps where x crosses the backlash edge, which makes the strobe
    /// samples ~1e-9 instead of ~1e-5 accurate, and so periodic orbits
    /// detectable at the period tolerance.)
    pub settings: Settings,
    /// Settling rounds in all (at least 1).
    pub rounds: u32,
    /// Tolerance of attractor matching ([`same_attractor`](crate::analysis::attractors::same_attractor)).
    pub tol: f64,
    /// Continuation threshold ([`continue_labels`]).
    pub match_tol: f64,
    /// Periods recorded when a representative is observed.
    pub observe_record: u32,
}

impl BasinOptions {
    /// The defaults of this module on `settings` (tolerances, Lyapunov
    /// switch), with a [`TRANSIENT`] + [`RECORD`] round.
    pub fn new(settings: &Settings) -> Self {
        BasinOptions {
            settings: Settings {
                transient: Periods::Fixed(TRANSIENT),
                record: Periods::Fixed(RECORD),
                // Its own rounds go on from unsettled states.
                extend: 0,
                ..settings.clone()
            },
            rounds: ROUNDS,
            tol: TOL,
            match_tol: MATCH_TOL,
            observe_record: OBSERVE_RECORD,
        }
    }
}

/// What one initial condition settled on.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Settled {
    /// Attractor label (from 1), or [`UNSETTLED`].
    pub label: i64,
    /// Period of its last round ([`period_of`]; 0: not periodic).
    pub period: u32,
    pub class: Class,
    pub status: Status,
    /// x_rms of its last round.
    pub x_rms: f64,
    /// Forcing periods integrated over all rounds.
    pub periods: u32,
    /// Rounds it took.
    pub rounds: u32,
}

/// One attractor of a basin.
#[derive(Clone, Debug)]
pub struct Attractor<P> {
    pub label: i64,
    /// Its period (0: not periodic), as matched ([`period_of`]).
    pub period: u32,
    /// Initial conditions that settled on it.
    pub count: usize,
    /// Index of its first initial condition (its representative).
    pub ic: usize,
    /// The representative observed once more from its settled state: one
    /// round's transient, then max([`BasinOptions::observe_record`], the round's
    /// record) periods (its first start's last round instead, should that
    /// observation of a periodic attractor not settle).
    pub record: CaseRecord<P>,
    /// The strobe orbit ([`attractor_orbit`]): one period's samples for a
    /// periodic attractor, every recorded sample otherwise.
    pub orbit: Vec<(f64, f64)>,
}

/// The basins of one parameter point.
#[derive(Clone, Debug)]
pub struct Basin<P> {
    pub params: P,
    /// One per initial condition, in the order given.
    pub outcomes: Vec<Settled>,
    /// In label order.
    pub attractors: Vec<Attractor<P>>,
    /// Cases integrated (every round of every initial condition, and the
    /// representatives).
    pub cases: usize,
}

impl<P> Basin<P> {
    /// Initial conditions that did not settle (label [`UNSETTLED`]).
    pub fn unsettled(&self) -> usize {
        self.outcomes
            .iter()
            .filter(|o| o.label == UNSETTLED)
            .count()
    }

    /// Fraction of all initial conditions on attractor `label`.
    pub fn fraction(&self, label: i64) -> f64 {
        let n = self.outcomes.iter().filter(|o| o.label == label).count();
        n as f64 / self.outcomes.len().max(1) as f64
    }
}

/// The basins of `starts` (initial (x, x′) at phase 0) at the parameters
/// `p`, on `threads` threads (0: all cores).
///
/// Returns one [`Settled`] per start, in order, and the attractors in label
/// order. No case aborts the run: a start that diverges, stalls or has not
/// settled after the last round is labelled [`UNSETTLED`].
///
/// # Method
/// 1. Rounds. Every start runs one round of `opts.settings` (its transient,
///    then its record) as a one-case [`Chain`], all in lanes. A start that
///    is `ok` but not periodic continues from its final state at phase 0
///    for another round, up to `opts.rounds` rounds; its last round is what
///    is labelled. Results depend only on the start, never on the lanes or
///    threads ([`crate::engine::batch`]).
/// 2. Labels. The last rounds are labelled in start order by [`label`]
///    (cyclic shifts of a periodic orbit are one attractor; non-periodic
///    ones are matched by the region their strobe samples fill).
/// 3. Observation. Each label's first start is run once more from its
///    settled state: one round's transient, then
///    max([`BasinOptions::observe_record`], the round's record) periods. The
///    observation is what the label is known by (its `record` and `orbit`),
///    so that a chaotic attractor is judged on hundreds of samples, not one
///    round's.
/// 4. Merging. Labels whose observations are one attractor (by the rule of
///    [`label`]) are merged into the earliest: this joins the pieces a
///    chaotic attractor's noisy short records fall into, and a slow
///    transient that looked non-periodic with the periodic orbit it
///    reaches. A non-periodic label whose observation does not settle is
///    dropped (its starts become [`UNSETTLED`]). Surviving labels are
///    renumbered by first appearance, so labels stay a function of the
///    starts alone.
///
/// # References
/// Basins of attraction by labelling the attractor each initial condition
/// reaches, as in Attractors.jl (G. Datseris, A. Wagemakers, *Effortless
/// estimation of basins of attraction*, Chaos 32 (2022) 023104), here with
/// strobe orbits matched directly instead of a recurrence grid.
pub fn basin<M: Oscillator>(
    model: &M,
    opts: &BasinOptions,
    p: &M::Params,
    starts: &[(f64, f64)],
    threads: usize,
) -> Basin<M::Params> {
    block(model, opts, std::slice::from_ref(p), starts, threads)
        .pop()
        .expect("one basin per point")
}

/// The basins of one grid of starts at each parameter point of `points` (in
/// order, e.g. ascending ω), each as [`basin`] computes it, with labels
/// continued from each point to the next by [`continue_labels`].
///
/// The points are run in blocks of about [`BLOCK_STARTS`] starts, all of a
/// block's rounds (and observations) together in lanes, which keeps the
/// lanes full where one point alone would leave a tail.
pub fn basins<M: Oscillator>(
    model: &M,
    opts: &BasinOptions,
    points: &[M::Params],
    starts: &[(f64, f64)],
    threads: usize,
) -> Vec<Basin<M::Params>> {
    let per = (BLOCK_STARTS / starts.len().max(1)).max(1);
    let mut out: Vec<_> = points
        .chunks(per)
        .flat_map(|ps| block(model, opts, ps, starts, threads))
        .collect();
    continue_labels(&mut out, opts.match_tol);
    out
}

/// Starts per block of [`basins`]: bounds the records held at once.
pub const BLOCK_STARTS: usize = 50_000;

/// [`basin`] at every point of `points`, all in lanes together.
fn block<M: Oscillator>(
    model: &M,
    opts: &BasinOptions,
    points: &[M::Params],
    starts: &[(f64, f64)],
    threads: usize,
) -> Vec<Basin<M::Params>> {
    let n = starts.len();
    let total = n * points.len();
    let rounds = opts.rounds.max(1);
    // Case g is start g % n at point g / n.
    let mut from: Vec<(f64, f64)> = (0..total).map(|g| starts[g % n]).collect();
    let mut spent = vec![(0u32, 0u32); total];
    let mut last: Vec<Option<CaseRecord<M::Params>>> = vec![None; total];
    let mut pending: Vec<usize> = (0..total).collect();
    for round in 0..rounds {
        if pending.is_empty() {
            break;
        }
        let final_round = round + 1 == rounds;
        let chains: Vec<Chain<M::Params>> = pending
            .iter()
            .map(|&g| Chain::single(g as u64, points[g / n].clone(), Some(from[g])))
            .collect();
        let mut next = Vec::new();
        for r in collect::<Wide, M>(model, &opts.settings, &chains, threads) {
            let g = r.chain as usize;
            spent[g].0 += r.transient + r.record;
            spent[g].1 += 1;
            if !final_round && r.status == Status::Ok && r.period == 0 {
                from[g] = (r.x_end, r.v_end);
                next.push(g);
            }
            last[g] = Some(r);
        }
        pending = next;
    }
    let records: Vec<CaseRecord<M::Params>> = last
        .into_iter()
        .map(|r| r.expect("every start ran at least one round"))
        .collect();
    let labelled: Vec<(Vec<i64>, Vec<usize>)> = records
        .chunks(n.max(1))
        .map(|rs| label(rs, opts.tol))
        .collect();
    let reps: Vec<(usize, usize)> = labelled
        .iter()
        .enumerate()
        .flat_map(|(k, (_, first))| first.iter().map(move |&i| (k, i)))
        .collect();
    let mut observed = observe(model, opts, points, &records, n, &reps, threads).into_iter();
    points
        .iter()
        .zip(labelled)
        .enumerate()
        .map(|(k, (p, (labels, first)))| {
            let obs: Vec<_> = observed.by_ref().take(first.len()).collect();
            let at = k * n..(k + 1) * n;
            let cases = spent[at.clone()]
                .iter()
                .map(|s| s.1 as usize)
                .sum::<usize>()
                + obs.len();
            assemble(
                opts,
                p,
                &records[at.clone()],
                &spent[at],
                labels,
                &first,
                &obs,
                cases,
            )
        })
        .collect()
}

/// One point's basin from its last rounds, labels and observations (steps
/// 3 and 4 of [`basin`]).
#[allow(clippy::too_many_arguments)]
fn assemble<P: Clone>(
    opts: &BasinOptions,
    p: &P,
    records: &[CaseRecord<P>],
    spent: &[(u32, u32)],
    labels: Vec<i64>,
    first: &[usize],
    observed: &[CaseRecord<P>],
    cases: usize,
) -> Basin<P> {
    // What each label is known by: its observation when that settled (it
    // should: it starts on the attractor); else a periodic label its first
    // record, while a non-periodic one whose observation turned out
    // unconverged (a slow transient, not an attractor) is dropped.
    let known: Vec<Known<P>> = first
        .iter()
        .zip(observed)
        .map(|(&ic, obs)| {
            let r = if settled(obs) {
                obs
            } else if records[ic].period > 0 {
                &records[ic]
            } else {
                return None;
            };
            Some((r, attractor_orbit(r, opts.tol)))
        })
        .collect();
    // Merge labels whose observations are one attractor into the earliest.
    let mut target: Vec<Option<usize>> = Vec::with_capacity(first.len());
    for (j, kj) in known.iter().enumerate() {
        let Some((rj, oj)) = kj else {
            target.push(None);
            continue;
        };
        let into = (0..j).filter(|&i| target[i] == Some(i)).find(|&i| {
            let (ri, oi) = known[i].as_ref().expect("a survivor is known");
            same(ri, oi, rj, oj, opts.tol)
        });
        target.push(Some(into.unwrap_or(j)));
    }
    let survivors: Vec<usize> = (0..first.len()).filter(|&i| target[i] == Some(i)).collect();
    let new_label = |old: i64| -> i64 {
        match usize::try_from(old - 1).ok().and_then(|k| target[k]) {
            Some(t) => survivors.iter().position(|&s| s == t).expect("a survivor") as i64 + 1,
            None => UNSETTLED,
        }
    };
    let labels: Vec<i64> = labels.into_iter().map(new_label).collect();
    let outcomes: Vec<Settled> = records
        .iter()
        .zip(&labels)
        .zip(spent)
        .map(|((r, &label), &(periods, rounds))| Settled {
            label,
            period: period_of(r, opts.tol),
            class: r.class,
            status: r.status,
            x_rms: r.x_rms,
            periods,
            rounds,
        })
        .collect();
    let attractors = survivors
        .iter()
        .enumerate()
        .map(|(k, &i)| {
            let label = k as i64 + 1;
            let (r, orbit) = known[i].as_ref().expect("a survivor is known");
            Attractor {
                label,
                period: period_of(r, opts.tol),
                count: labels.iter().filter(|&&l| l == label).count(),
                ic: first[i],
                record: (*r).clone(),
                orbit: orbit.clone(),
            }
        })
        .collect();
    Basin {
        params: p.clone(),
        outcomes,
        attractors,
        cases,
    }
}

/// What a label is known by after its observation ([`basin`]): a record
/// and its orbit, or nothing when the label is dropped.
type Known<'a, P> = Option<(&'a CaseRecord<P>, Vec<(f64, f64)>)>;

/// Run each representative `(point k, start i)` once more from its settled
/// state (`records[k · n + i]`); returns the observations in `reps` order.
fn observe<M: Oscillator>(
    model: &M,
    opts: &BasinOptions,
    points: &[M::Params],
    records: &[CaseRecord<M::Params>],
    n: usize,
    reps: &[(usize, usize)],
    threads: usize,
) -> Vec<CaseRecord<M::Params>> {
    let record = |p: &M::Params| {
        let (_, n_s) = opts.settings.periods(model.omega(p));
        n_s.max(opts.observe_record)
    };
    // Points of one block can differ in ω and so in the round's record.
    let longest = points
        .iter()
        .map(record)
        .max()
        .unwrap_or(opts.observe_record);
    let settings = Settings {
        record: Periods::Fixed(longest),
        ..opts.settings.clone()
    };
    let chains: Vec<Chain<M::Params>> = reps
        .iter()
        .enumerate()
        .map(|(id, &(k, i))| {
            let r = &records[k * n + i];
            Chain::single(id as u64, points[k].clone(), Some((r.x_end, r.v_end)))
        })
        .collect();
    collect::<Wide, M>(model, &settings, &chains, threads)
}

/// The matching distance of [`continue_labels`]: the relative
/// [`centroid_distance`] of the two orbits, in tier 0 when both are
/// periodic with one period (the preferred continuation), else in tier 1.
pub fn continuation_distance<P>(a: &Attractor<P>, b: &Attractor<P>) -> (u8, f64) {
    let tier = u8::from(!(a.period > 0 && a.period == b.period));
    (tier, centroid_distance(&a.orbit, &b.orbit))
}

/// Make labels consistent along a sequence of basins (neighbouring
/// parameter values): an attractor keeps the label of the attractor it
/// continues at the previous value; attractors that continue none get new
/// labels, never used before. The first basin keeps its labels.
///
/// # Method
/// The matching step of Attractors.jl's global continuation
/// (`MatchBySSSetDistance` with the `Centroid` distance and a threshold),
/// on basins computed afresh at every value: between values k and
/// k + 1, every pair (attractor at k + 1, attractor at k) whose strobe
/// orbits have a relative centroid distance ([`centroid_distance`]) of at
/// most `match_tol` is a candidate. Candidates are taken greedily, pairs of
/// periodic orbits of one period first, then any other (which follows a
/// branch through a period doubling or into chaos), the nearest first
/// within each tier ([`continuation_distance`]), each attractor used at
/// most once on either side (ties broken by label order). Unmatched
/// attractors at k + 1 get fresh labels in their label order. Outcomes are
/// relabelled to match and the attractors sorted by label.
///
/// # References
/// G. Datseris, K. L. Rossi, A. Wagemakers, *Framework for global stability
/// analysis of dynamical systems*, Chaos 33 (2023) 073151.
pub fn continue_labels<P>(basins: &mut [Basin<P>], match_tol: f64) {
    let Some(first) = basins.first() else {
        return;
    };
    let mut next = first.attractors.iter().map(|a| a.label).max().unwrap_or(0) + 1;
    for k in 1..basins.len() {
        let (done, rest) = basins.split_at_mut(k);
        let prev = &done[k - 1];
        let cur = &mut rest[0];
        let mut pairs = Vec::new();
        for (j, a) in cur.attractors.iter().enumerate() {
            for (i, b) in prev.attractors.iter().enumerate() {
                let (tier, d) = continuation_distance(a, b);
                if d <= match_tol {
                    pairs.push((tier, d, j, i));
                }
            }
        }
        pairs.sort_by(|x, y| {
            (x.0.cmp(&y.0))
                .then(x.1.total_cmp(&y.1))
                .then((x.2, x.3).cmp(&(y.2, y.3)))
        });
        let mut new: Vec<Option<i64>> = vec![None; cur.attractors.len()];
        let mut used = vec![false; prev.attractors.len()];
        for (_, _, j, i) in pairs {
            if new[j].is_none() && !used[i] {
                new[j] = Some(prev.attractors[i].label);
                used[i] = true;
            }
        }
        let map: Vec<(i64, i64)> = cur
            .attractors
            .iter()
            .zip(new)
            .map(|(a, n)| {
                let l = n.unwrap_or_else(|| {
                    next += 1;
                    next - 1
                });
                (a.label, l)
            })
            .collect();
        let relabel = |l: i64| map.iter().find(|m| m.0 == l).map_or(l, |m| m.1);
        for o in &mut cur.outcomes {
            o.label = relabel(o.label);
        }
        for a in &mut cur.attractors {
            a.label = relabel(a.label);
        }
        cur.attractors.sort_by_key(|a| a.label);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn grids_are_row_major_and_indexed_by_cell() {
        let g = IcGrid {
            x0: Range::parse("x0", "0:1:3").unwrap(),
            v0: Range::parse("v0", "-1:1:2").unwrap(),
        };
        assert_eq!(g.len(), 6);
        assert_eq!(g.points()[..3], [(0.0, -1.0), (0.0, 1.0), (0.5, -1.0)]);
        assert_eq!(g.cell(3), (1, 1));
    }
}
