//! Attractor labels: which records settled on one attractor. Periodic
//! orbits are matched up to cyclic shifts, non-periodic ones by the region
//! their strobe samples fill; labels are numbered by first appearance, so
//! they are a function of the records alone. Shared by basins
//! ([`crate::analysis::basin`]) and multi-start ([`crate::analysis::starts`]).

use crate::analysis::attractors::{orbit_distance, orbit_scale, reduce_orbit, same_attractor};
use crate::engine::record::{CaseRecord, Class, Status};

/// Tolerance of attractor matching, relative to the orbit's size (as
/// [`crate::analysis::sweep::ATTRACTOR_TOL`]).
pub const TOL: f64 = 1e-3;

/// The label of an initial condition that did not settle.
pub const UNSETTLED: i64 = -1;

/// The strobe orbit an attractor is known by: for a periodic record its
/// last period, reduced to its shortest period at tolerance `tol`
/// ([`reduce_orbit`]); otherwise every sample.
pub fn attractor_orbit<P>(r: &CaseRecord<P>, tol: f64) -> Vec<(f64, f64)> {
    let n = r.period as usize;
    if n > 0 && r.strobe.len() >= n {
        reduce_orbit(&r.strobe[r.strobe.len() - n..], tol).to_vec()
    } else {
        r.strobe.clone()
    }
}

/// The period of a record's attractor: the length of its reduced orbit
/// ([`attractor_orbit`]) when periodic, else 0.
pub fn period_of<P>(r: &CaseRecord<P>, tol: f64) -> u32 {
    if r.period > 0 {
        attractor_orbit(r, tol).len() as u32
    } else {
        0
    }
}

/// Whether two settled records with orbits `oa`, `ob` ([`attractor_orbit`])
/// are one attractor (see [`label`]).
pub(crate) fn same<P>(
    a: &CaseRecord<P>,
    oa: &[(f64, f64)],
    b: &CaseRecord<P>,
    ob: &[(f64, f64)],
    tol: f64,
) -> bool {
    match (a.period > 0, b.period > 0) {
        (true, true) => {
            oa.len() == ob.len()
                && orbit_distance(oa, ob) <= tol * orbit_scale(oa).max(orbit_scale(ob))
        }
        (false, false) => same_attractor(a, b, tol),
        _ => false,
    }
}

/// Whether a record has settled on something that can be labelled: `ok` and
/// periodic, or `ok` and chaotic, quasi-periodic or aperiodic (Lyapunov
/// exponents off). Unconverged, diverged and stalled cases have not.
pub fn settled<P>(r: &CaseRecord<P>) -> bool {
    r.status == Status::Ok
        && (r.period > 0
            || matches!(
                r.class,
                Class::Chaotic | Class::QuasiPeriodic | Class::Aperiodic
            ))
}

/// Attractor labels of `records` (one per initial condition, in their
/// order) and the index of each label's first record.
///
/// Returns `(labels, first)` with `labels[i]` ∈ {[`UNSETTLED`], 1, 2, …} and
/// `first[l − 1]` the first record labelled `l`.
///
/// # Method
/// In record order, each [`settled`] record is compared with the first
/// record of every label so far, in label order, at relative tolerance
/// `tol`. Periodic records are compared by their orbits
/// ([`attractor_orbit`]: the last period, reduced to its shortest period at
/// `tol`): they match when the orbits have the same length and agree point
/// by point up to a cyclic shift within `tol · scale` ([`orbit_distance`]),
/// so the n phases of a period-n orbit are one attractor. Non-periodic
/// records match as in [`same_attractor`]: the boxes their strobe samples
/// fill overlap (IoU ≥ [`BOX_IOU`](crate::analysis::attractors::BOX_IOU))
/// and their x_rms agree within
/// [`RMS_REL`](crate::analysis::attractors::RMS_REL). A periodic and a
/// non-periodic record never match. It takes the first label that matches,
/// or opens a new one. Labels are thus numbered by first appearance, which
/// makes them a function of the records alone: the same for any thread
/// count or lane width.
pub fn label<P>(records: &[CaseRecord<P>], tol: f64) -> (Vec<i64>, Vec<usize>) {
    let mut first: Vec<(usize, Vec<(f64, f64)>)> = Vec::new();
    let labels = records
        .iter()
        .enumerate()
        .map(|(i, r)| {
            if !settled(r) {
                return UNSETTLED;
            }
            let o = attractor_orbit(r, tol);
            match first
                .iter()
                .position(|(f, of)| same(&records[*f], of, r, &o, tol))
            {
                Some(k) => k as i64 + 1,
                None => {
                    first.push((i, o));
                    first.len() as i64
                }
            }
        })
        .collect();
    (labels, first.into_iter().map(|f| f.0).collect())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::analysis::attractors::tests::case;

    #[test]
    fn labels_by_orbit_up_to_shifts_and_reduction() {
        let p2 = [(1.0, 0.5), (-1.0, 0.2)];
        let reps = |o: &[(f64, f64)], n: usize, shift: usize| -> Vec<(f64, f64)> {
            (0..n).map(|k| o[(k + shift) % o.len()]).collect()
        };
        let mut slow = reps(&p2, 32, 1);
        // Converging along a multiplier near −1: passes as period 4.
        for (k, q) in slow.iter_mut().enumerate() {
            q.0 += if k % 4 < 2 { 1e-5 } else { -1e-5 };
        }
        let mut unconverged = case(0.8, 0, reps(&p2, 32, 0));
        unconverged.class = Class::Unconverged;
        let mut diverged = case(0.8, 1, reps(&p2, 32, 0));
        diverged.status = Status::Diverged;
        let cloud: Vec<(f64, f64)> = (0..32)
            .map(|k| (3.0 + (k as f64 * 0.37).sin(), (k as f64 * 0.91).cos()))
            .collect();
        let records = [
            case(0.8, 2, reps(&p2, 32, 0)),
            case(0.8, 2, reps(&p2, 32, 1)),
            case(0.8, 4, slow),
            unconverged,
            case(0.8, 1, vec![(4.0, 1.0); 32]),
            diverged,
            case(0.8, 0, cloud.clone()),
            case(0.8, 0, cloud.iter().rev().copied().collect()),
        ];
        let (labels, first) = label(&records, TOL);
        assert_eq!(labels, [1, 1, 1, -1, 2, -1, 3, 3]);
        assert_eq!(first, [0, 4, 6]);
        assert_eq!(period_of(&records[2], TOL), 2);
        assert_eq!(attractor_orbit(&records[4], TOL), [(4.0, 1.0)]);
        assert_eq!(attractor_orbit(&records[6], TOL).len(), 32);
    }
}
