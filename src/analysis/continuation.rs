//! Attractor labels carried across a range of ω: each attractor at one ω
//! continues the nearest one at the previous ω (by the centroid of their
//! strobe orbits), so a branch keeps its label along the range.

use crate::analysis::attractors::centroid_distance;
use crate::analysis::basin::{Attractor, Basin};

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
