//! Coexistence by multi-start (`--starts N`): every parameter point of a
//! sweep or grid is also run from N more initial conditions, and the
//! attractors reached there are counted.
//!
//! A sweep finds a second attractor only where the up- and down-sweep happen
//! to fall onto different branches; an attractor with a small basin off both
//! sweeps' paths stays hidden. Multi-start samples the state space around
//! the response at each point instead.
//!
//! # Sampling
//! The starts of a point are the first N points (k = 1, …, N) of the Halton
//! sequence in bases 2 and 3, mapped to a box around the response of the
//! point's own cases (its anchors: the up- and down-sweep cases, or the grid
//! case): with `[x_lo, x_hi]` the range of x over the anchors that ended
//! `ok`, `s = max(x_hi − x_lo, 1)` and `c` the box centre,
//! `x0 ∈ [x_lo − s/2, x_hi + s/2]` and `x0′ ∈ [−ω·w, ω·w]` with `w` the half
//! width of the x0 interval (the speed of a harmonic motion of that
//! amplitude). Without an `ok` anchor the box is `[x_r − 2, x_r + 2] × [−2, 2]`
//! around the rest state `x_r`. Every start is taken at phase 0 and runs the
//! scenario's settings as a one-case chain; the sampling depends only on the
//! anchors, so results are the same for any lane width or thread count.
//!
//! # Counting
//! The anchors and then the starts of a point are labelled together by
//! [`crate::analysis::labels::label`] (periodic orbits matched up to cyclic shifts,
//! non-periodic ones by the region of their strobe samples); the number of
//! distinct labels is the point's attractor count. Starts that did not
//! settle within the settings' periods are counted apart and open no label.

use std::sync::Mutex;
use std::sync::atomic::AtomicBool;

use crate::analysis::labels::{TOL, UNSETTLED, label};
use crate::engine::batch::{Chain, Settings, run_until};
use crate::engine::oscillator::Oscillator;
use crate::engine::record::{CaseRecord, Status};
use crate::lanes::Wide;

/// The radical inverse of `k` in `base`: the k-th point of the van der
/// Corput sequence, in [0, 1).
pub fn radical_inverse(mut k: u64, base: u64) -> f64 {
    let (mut x, mut scale) = (0.0, 1.0 / base as f64);
    while k > 0 {
        x += (k % base) as f64 * scale;
        k /= base;
        scale /= base as f64;
    }
    x
}

/// The box of initial states (x range, x′ range) for the anchors `anchors`
/// of a point at forcing frequency `omega` with rest displacement `x_rest`
/// (see the module docs).
pub fn start_box<P>(anchors: &[&CaseRecord<P>], omega: f64, x_rest: f64) -> [(f64, f64); 2] {
    let ok = anchors
        .iter()
        .filter(|r| r.status == Status::Ok && r.x_min.is_finite() && r.x_max.is_finite());
    let (lo, hi) = ok.fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), r| {
        (lo.min(r.x_min), hi.max(r.x_max))
    });
    if lo.is_finite() && hi.is_finite() {
        let s = (hi - lo).max(1.0);
        let (a, b) = (lo - 0.5 * s, hi + 0.5 * s);
        let w = 0.5 * (b - a) * omega;
        [(a, b), (-w, w)]
    } else {
        [(x_rest - 2.0, x_rest + 2.0), (-2.0, 2.0)]
    }
}

/// The first `n` Halton points (bases 2 and 3) in the box `bx`.
pub fn sample(bx: [(f64, f64); 2], n: u32) -> Vec<(f64, f64)> {
    (1..=u64::from(n))
        .map(|k| {
            let (x, v) = (radical_inverse(k, 2), radical_inverse(k, 3));
            (
                bx[0].0 + (bx[0].1 - bx[0].0) * x,
                bx[1].0 + (bx[1].1 - bx[1].0) * v,
            )
        })
        .collect()
}

/// A parameter point to start from: its parameters and the cases already
/// run there (the sweep cases, or the grid case).
pub struct Point<'a, P> {
    pub params: P,
    pub anchors: Vec<&'a CaseRecord<P>>,
}

/// One start of a point.
#[derive(Clone, Debug)]
pub struct Start<P> {
    /// The initial (x, x′) at phase 0.
    pub x0: f64,
    pub v0: f64,
    /// Its attractor label at the point ([`UNSETTLED`]: did not settle).
    pub label: i64,
    pub record: CaseRecord<P>,
}

/// What the starts found at one point.
#[derive(Clone, Debug)]
pub struct PointStarts<P> {
    /// Distinct attractors among the anchors and the starts.
    pub attractors: u32,
    /// Starts that did not settle.
    pub unsettled: u32,
    /// The label of each anchor, in anchor order.
    pub anchor_labels: Vec<i64>,
    pub starts: Vec<Start<P>>,
}

/// Run `n` starts at every point in lanes on `threads` threads, calling
/// `on_case` as each finishes; `None` if `stop` was set.
pub fn run<M: Oscillator>(
    model: &M,
    settings: &Settings,
    points: &[Point<M::Params>],
    n: u32,
    threads: usize,
    stop: &AtomicBool,
    on_case: &(dyn Fn() + Sync),
) -> Option<Vec<PointStarts<M::Params>>> {
    let ics: Vec<Vec<(f64, f64)>> = points
        .iter()
        .map(|p| {
            let w = model.omega(&p.params);
            sample(start_box(&p.anchors, w, model.rest(&p.params).0), n)
        })
        .collect();
    let chains: Vec<Chain<M::Params>> = points
        .iter()
        .zip(&ics)
        .enumerate()
        .flat_map(|(i, (p, ic))| {
            ic.iter().enumerate().map(move |(j, &st)| {
                Chain::single((i * n as usize + j) as u64, p.params.clone(), Some(st))
            })
        })
        .collect();
    let done = Mutex::new(Vec::with_capacity(chains.len()));
    let finished = run_until::<Wide, M>(
        model,
        settings,
        &chains,
        threads,
        &|r| {
            done.lock().expect("no panic holds the lock").push(r);
            on_case();
        },
        stop,
    );
    if !finished {
        return None;
    }
    let mut done = done.into_inner().expect("no panic holds the lock");
    done.sort_by_key(|r| r.chain);
    let mut done = done.into_iter();
    Some(
        points
            .iter()
            .zip(&ics)
            .map(|(p, ic)| {
                let starts: Vec<CaseRecord<M::Params>> = done.by_ref().take(ic.len()).collect();
                let all: Vec<CaseRecord<M::Params>> = p
                    .anchors
                    .iter()
                    .map(|&a| a.clone())
                    .chain(starts.iter().cloned())
                    .collect();
                let (labels, first) = label(&all, TOL);
                let (anchor_labels, start_labels) = labels.split_at(p.anchors.len());
                PointStarts {
                    attractors: first.len() as u32,
                    unsettled: start_labels.iter().filter(|&&l| l == UNSETTLED).count() as u32,
                    anchor_labels: anchor_labels.to_vec(),
                    starts: ic
                        .iter()
                        .zip(start_labels)
                        .zip(starts)
                        .map(|((&(x0, v0), &label), record)| Start {
                            x0,
                            v0,
                            label,
                            record,
                        })
                        .collect(),
                }
            })
            .collect(),
    )
}

/// A row of the `starts` table: one start of the point `point` of `group`
/// (a sweep line and its ω index, or a grid case and 0).
#[derive(Clone, Debug)]
pub struct StartRow<P> {
    pub group: u64,
    pub point: u32,
    pub start: u32,
    pub found: Start<P>,
}

/// The rows of `found` (one per point, keyed by `keys`).
pub fn rows<P: Clone>(keys: &[(u64, u32)], found: &[PointStarts<P>]) -> Vec<StartRow<P>> {
    keys.iter()
        .zip(found)
        .flat_map(|(&(group, point), f)| {
            f.starts.iter().enumerate().map(move |(j, s)| StartRow {
                group,
                point,
                start: j as u32,
                found: s.clone(),
            })
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn halton_points() {
        assert_eq!(radical_inverse(1, 2), 0.5);
        assert_eq!(radical_inverse(3, 2), 0.75);
        assert_eq!(radical_inverse(5, 3), 2.0 / 3.0 + 1.0 / 9.0);
        let pts = sample([(0.0, 1.0), (-1.0, 1.0)], 4);
        assert_eq!(pts.len(), 4);
        assert_eq!(pts[0], (0.5, -1.0 + 2.0 / 3.0));
        // Distinct and inside the box.
        for (i, a) in pts.iter().enumerate() {
            assert!((0.0..1.0).contains(&a.0) && (-1.0..1.0).contains(&a.1));
            assert!(pts[..i].iter().all(|b| b != a));
        }
    }
}
