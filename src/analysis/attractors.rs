//! Whether two cases at the same parameters settled on the same attractor.
//!
//! Used to compare the up and down sweeps point by point (coexistence
//! windows, [`super::windows`]) and, through [`orbit_distance`], to label
//! basins of attraction by the orbit a start converges to.

use crate::engine::record::{CaseRecord, Status};

/// Smallest intersection-over-union of the strobe boxes of two non-periodic
/// cases that still counts as the same attractor (see [`same_attractor`]).
/// Lenient: 64–100 strobe samples of a chaotic attractor cover its box only
/// roughly.
pub const BOX_IOU: f64 = 0.3;

/// Largest relative difference of x_rms of two non-periodic cases that still
/// counts as the same attractor (see [`same_attractor`]). The x_rms of a
/// chaotic attractor over 100 periods scatters by several per cent from
/// record to record (the reference's 1000-period tolerance is 3 %).
pub const RMS_REL: f64 = 0.1;

/// Distance between two periodic strobe orbits given as one period each.
///
/// Returns the minimum over cyclic shifts `s` of
/// `max_i ‖a[i] − b[(i + s) mod n]‖∞`, where `‖(x, x′)‖∞ = max(|x|, |x′|)`:
/// the smallest tolerance under which the two orbits are the same sequence
/// of points up to where the recording started. Both slices empty: 0.
/// Different lengths, or a non-finite coordinate anywhere: `f64::INFINITY`
/// (such orbits are never "the same").
///
/// # Method
/// Brute force over the `n` shifts with an early exit once a shift can no
/// longer beat the best so far: O(n²) for an orbit of period n, which is
/// nothing for the periods ≤ 32 the period detector reports.
pub fn orbit_distance(a: &[(f64, f64)], b: &[(f64, f64)]) -> f64 {
    if a.len() != b.len() {
        return f64::INFINITY;
    }
    let finite = |s: &[(f64, f64)]| s.iter().all(|(x, v)| x.is_finite() && v.is_finite());
    if !(finite(a) && finite(b)) {
        return f64::INFINITY;
    }
    let n = a.len();
    let mut best = if n == 0 { 0.0 } else { f64::INFINITY };
    for s in 0..n {
        let mut worst = 0.0f64;
        for (i, p) in a.iter().enumerate() {
            let q = b[(i + s) % n];
            worst = worst.max((p.0 - q.0).abs()).max((p.1 - q.1).abs());
            if worst >= best {
                break;
            }
        }
        best = best.min(worst);
    }
    best
}

/// Largest |coordinate| of a set of strobe samples, at least 1: the scale
/// that turns a relative tolerance into an absolute one (as in
/// [`crate::engine::period::detect_period`]).
pub fn orbit_scale(samples: &[(f64, f64)]) -> f64 {
    samples
        .iter()
        .fold(1.0f64, |m, &(x, v)| m.max(x.abs()).max(v.abs()))
}

/// Whether two cases computed at the SAME parameters (e.g. the up- and the
/// down-sweep case at one ω, or two initial conditions) settled on the same
/// attractor, judged by their stroboscopic orbits rather than x_rms alone.
///
/// `tol` is relative to `scale = max(1, max |coordinate| of both orbits)`;
/// it should be well above the period detector's tolerance (which decides
/// whether a case is periodic at all) and well below the spacing between
/// coexisting orbits: 1e-3 is a reasonable choice.
///
/// # Method
/// - Either case not `ok`: the same iff both have the same status (two
///   diverged cases "agree": there is no bounded attractor to tell apart).
/// - Both periodic (`period > 0`): the same iff the periods are equal, both
///   have at least `n` strobe samples, and the last `n` samples of one match
///   the last `n` of the other up to a cyclic shift, every point within
///   `tol · scale` in both coordinates ([`orbit_distance`]).
/// - One periodic and one not: different.
/// - Both non-periodic (chaotic, quasi-periodic, unconverged, aperiodic):
///   there is no point-to-point correspondence, so the regions the strobe
///   samples occupy are compared. Each case's box `[min x, max x] ×
///   [min x′, max x′]` over all its samples is widened by `tol · scale` on
///   every side (so a degenerate box still has an area), and the two cases
///   are the same iff the boxes' intersection-over-union is at least
///   [`BOX_IOU`] (0.3) AND their x_rms differ by at most [`RMS_REL`] (10 %)
///   of the larger. When neither case has strobe samples only the x_rms test
///   applies; when just one has, they are different.
pub fn same_attractor<P>(a: &CaseRecord<P>, b: &CaseRecord<P>, tol: f64) -> bool {
    if a.status != Status::Ok || b.status != Status::Ok {
        return a.status == b.status;
    }
    match (a.period, b.period) {
        (0, 0) => same_cloud(a, b, tol),
        (na, nb) if na != nb => false,
        (n, _) => {
            let n = n as usize;
            if a.strobe.len() < n || b.strobe.len() < n {
                return false;
            }
            let oa = &a.strobe[a.strobe.len() - n..];
            let ob = &b.strobe[b.strobe.len() - n..];
            let scale = orbit_scale(oa).max(orbit_scale(ob));
            orbit_distance(oa, ob) <= tol * scale
        }
    }
}

/// The non-periodic rule of [`same_attractor`].
fn same_cloud<P>(a: &CaseRecord<P>, b: &CaseRecord<P>, tol: f64) -> bool {
    let rms_close = (a.x_rms - b.x_rms).abs() <= RMS_REL * a.x_rms.abs().max(b.x_rms.abs());
    match (a.strobe.is_empty(), b.strobe.is_empty()) {
        (true, true) => rms_close,
        (false, false) => {
            let pad = tol * orbit_scale(&a.strobe).max(orbit_scale(&b.strobe));
            let ba = bounding_box(&a.strobe, pad);
            let bb = bounding_box(&b.strobe, pad);
            rms_close && box_iou(ba, bb) >= BOX_IOU
        }
        _ => false,
    }
}

/// `[x_lo, x_hi, v_lo, v_hi]` of the samples, widened by `pad` on each side.
fn bounding_box(s: &[(f64, f64)], pad: f64) -> [f64; 4] {
    let [xl, xh, vl, vh] = s.iter().fold(
        [
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::INFINITY,
            f64::NEG_INFINITY,
        ],
        |[xl, xh, vl, vh], &(x, v)| [xl.min(x), xh.max(x), vl.min(v), vh.max(v)],
    );
    [xl - pad, xh + pad, vl - pad, vh + pad]
}

/// Intersection over union of two boxes; 0 when either is empty or invalid.
fn box_iou(a: [f64; 4], b: [f64; 4]) -> f64 {
    let area = |b: [f64; 4]| (b[1] - b[0]).max(0.0) * (b[3] - b[2]).max(0.0);
    let inter = [
        a[0].max(b[0]),
        a[1].min(b[1]),
        a[2].max(b[2]),
        a[3].min(b[3]),
    ];
    let i = area(inter);
    let u = area(a) + area(b) - i;
    if u > 0.0 && u.is_finite() { i / u } else { 0.0 }
}

/// The shortest period of a periodic strobe orbit at a coarse tolerance:
/// the last `d` points of `orbit` (one period, n points) for the smallest
/// divisor `d` of n with `‖orbit[i] − orbit[(i + d) mod n]‖∞ ≤ tol · scale`
/// for every i (`scale` = [`orbit_scale`] of the orbit), else the whole
/// orbit.
///
/// The period detector works at a tight tolerance over a whole record
/// window, so a case still converging onto a period-2 orbit along a
/// negative Floquet multiplier μ (its deviation alternating in sign, so
/// that samples 4 apart differ by |μ² − 1| and 2 apart by |μ − 1| of it)
/// can pass as period 4 first. At the tolerance of attractor comparison the
/// two are one orbit; reducing before comparing makes them one attractor.
pub fn reduce_orbit(orbit: &[(f64, f64)], tol: f64) -> &[(f64, f64)] {
    let n = orbit.len();
    let lim = tol * orbit_scale(orbit);
    let close = |p: (f64, f64), q: (f64, f64)| (p.0 - q.0).abs() <= lim && (p.1 - q.1).abs() <= lim;
    (1..n)
        .filter(|d| n.is_multiple_of(*d))
        .find(|&d| (0..n).all(|i| close(orbit[i], orbit[(i + d) % n])))
        .map_or(orbit, |d| &orbit[n - d..])
}

/// The mean point of a set of strobe samples; NaN for an empty set.
pub fn centroid(samples: &[(f64, f64)]) -> (f64, f64) {
    let n = samples.len() as f64;
    let (sx, sv) = samples
        .iter()
        .fold((0.0, 0.0), |(a, b), &(x, v)| (a + x, b + v));
    (sx / n, sv / n)
}

/// How far apart two attractors are, relative to their size: the distance
/// of their centroids in the max-norm, `‖c_a − c_b‖∞`, divided by
/// `max(orbit_scale(a), orbit_scale(b))`. Empty or non-finite sets:
/// `f64::INFINITY`.
///
/// Unlike [`orbit_distance`] it compares attractors of different periods
/// and chaotic clouds of any sampling, so it can follow one attractor from
/// one parameter value to the next through a period doubling: the matching
/// distance of basin continuation ([`crate::analysis::basin`]).
///
/// # Method
/// The centroid distance of Attractors.jl's `MatchBySSSetDistance` default,
/// made scale-free by [`orbit_scale`].
pub fn centroid_distance(a: &[(f64, f64)], b: &[(f64, f64)]) -> f64 {
    if a.is_empty() || b.is_empty() {
        return f64::INFINITY;
    }
    let (ca, cb) = (centroid(a), centroid(b));
    if ![ca.0, ca.1, cb.0, cb.1].iter().all(|c| c.is_finite()) {
        return f64::INFINITY;
    }
    let d = (ca.0 - cb.0).abs().max((ca.1 - cb.1).abs());
    let r = d / orbit_scale(a).max(orbit_scale(b));
    if r.is_finite() { r } else { f64::INFINITY }
}

/// Largest relative distance from a periodic orbit at which the last
/// samples of a non-periodic record count as on it ([`approaches`]): the
/// tolerance of attractor comparison.
pub const ON_ORBIT: f64 = 1e-3;

/// Largest relative distance from a periodic orbit at which the last
/// samples of a non-periodic record, still shrinking towards it, count as a
/// transient converging onto it ([`approaches`]).
pub const NEAR_ORBIT: f64 = 0.05;

/// Whether a non-periodic record's strobe samples are a transient settling
/// onto the periodic strobe orbit `orbit` (one period) rather than another
/// attractor: a case still converging along a weakly damped direction
/// (|λ₁| near the quasi-periodic threshold, next to a bifurcation), whose
/// samples never repeat to the period tolerance within the record.
///
/// With d_k the distance of sample k from the nearest orbit point (max-norm,
/// relative to [`orbit_scale`] of both), `head` and `tail` the largest d_k
/// over the first and the last quarter of the samples: true iff
/// `tail ≤ ON_ORBIT`, or `tail ≤ NEAR_ORBIT` and `tail ≤ head / 2` (still
/// approaching). Fewer than 4 samples, an empty orbit or a non-finite
/// coordinate: false. A chaotic attractor beside the orbit keeps samples
/// far from it all along its record, so it is never taken for a transient.
pub fn approaches(samples: &[(f64, f64)], orbit: &[(f64, f64)]) -> bool {
    let finite = |s: &[(f64, f64)]| s.iter().all(|(x, v)| x.is_finite() && v.is_finite());
    if samples.len() < 4 || orbit.is_empty() || !finite(samples) || !finite(orbit) {
        return false;
    }
    let scale = orbit_scale(samples).max(orbit_scale(orbit));
    let d = |&(x, v): &(f64, f64)| {
        orbit
            .iter()
            .map(|o| (x - o.0).abs().max((v - o.1).abs()))
            .fold(f64::INFINITY, f64::min)
            / scale
    };
    let q = samples.len() / 4;
    let worst = |s: &[(f64, f64)]| s.iter().map(d).fold(0.0, f64::max);
    let (head, tail) = (worst(&samples[..q]), worst(&samples[samples.len() - q..]));
    tail <= ON_ORBIT || (tail <= NEAR_ORBIT && tail <= 0.5 * head)
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use crate::engine::record::{Class, Regime};

    /// A synthetic ok case at ω = `omega` with the given strobe samples;
    /// statistics from the samples, period and class as given.
    pub(crate) fn case(omega: f64, period: u32, strobe: Vec<(f64, f64)>) -> CaseRecord<f64> {
        let n = strobe.len().max(1) as f64;
        let mean = strobe.iter().map(|p| p.0).sum::<f64>() / n;
        let rms = (strobe.iter().map(|p| p.0 * p.0).sum::<f64>() / n).sqrt();
        let std = (strobe.iter().map(|p| (p.0 - mean).powi(2)).sum::<f64>() / n).sqrt();
        let (lo, hi) = strobe
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), p| {
                (l.min(p.0), h.max(p.0))
            });
        let last = strobe.last().copied().unwrap_or((0.0, 0.0));
        CaseRecord {
            chain: 0,
            index: 0,
            params: omega,
            x_mean: mean,
            x_rms: rms,
            x_std: std,
            x_min: lo,
            x_max: hi,
            regime: Regime::SingleSided,
            impacts_per_period: 1.0,
            period,
            lyap_1: if period > 0 { -0.1 } else { 0.05 },
            lyap_2: -0.2,
            lyap_sum_residual: 0.0,
            class: if period > 0 {
                Class::Periodic
            } else {
                Class::Chaotic
            },
            status: Status::Ok,
            transient: 100,
            record: strobe.len() as u32,
            steps: 1000,
            rejected: 0,
            retaken: 0,
            evals: 0,
            x_end: last.0,
            v_end: last.1,
            tangent: [f64::NAN; 4],
            strobe,
            reason: None,
        }
    }

    /// `reps` repetitions of `orbit`, starting `shift` points into it.
    fn periodic(orbit: &[(f64, f64)], reps: usize, shift: usize) -> Vec<(f64, f64)> {
        let n = orbit.len();
        (0..n * reps).map(|k| orbit[(k + shift) % n]).collect()
    }

    /// `len` points of a deterministic pseudo-random cloud filling
    /// `[x0, x0 + w] × [v0, v0 + w]`.
    fn cloud(x0: f64, v0: f64, w: f64, len: usize, seed: f64) -> Vec<(f64, f64)> {
        let mut u = seed;
        let mut next = || {
            u = 3.99 * u * (1.0 - u);
            u
        };
        (0..len)
            .map(|_| (x0 + w * next(), v0 + w * next()))
            .collect()
    }

    const P3: [(f64, f64); 3] = [(2.0, 0.5), (-1.5, 1.2), (0.7, -2.0)];

    #[test]
    fn period_1_orbit_matches_its_copy_and_not_a_period_2_orbit() {
        let a = case(0.8, 1, periodic(&[(1.3, -0.4)], 64, 0));
        let mut b = a.clone();
        b.strobe.iter_mut().for_each(|p| p.0 += 1e-7);
        assert!(same_attractor(&a, &a, 1e-3));
        assert!(same_attractor(&a, &b, 1e-3));
        let c = case(0.8, 2, periodic(&[(1.3, -0.4), (0.2, 0.9)], 32, 0));
        assert!(!same_attractor(&a, &c, 1e-3));
        assert!(!same_attractor(&c, &a, 1e-3));
        // Same period, different orbit.
        let d = case(0.8, 1, periodic(&[(1.5, -0.4)], 64, 0));
        assert!(!same_attractor(&a, &d, 1e-3));
    }

    #[test]
    fn period_3_orbit_matches_its_cyclic_shift() {
        let a = case(0.7, 3, periodic(&P3, 21, 0));
        for shift in 1..3 {
            let b = case(0.7, 3, periodic(&P3, 21, shift));
            assert!(same_attractor(&a, &b, 1e-3), "shift {shift}");
        }
        // The reversed orbit visits the same points in another order.
        let rev: Vec<_> = P3.iter().rev().copied().collect();
        let c = case(0.7, 3, periodic(&rev, 21, 0));
        assert!(!same_attractor(&a, &c, 1e-3));
    }

    #[test]
    fn orbit_distance_is_the_best_cyclic_shift() {
        let shifted: Vec<_> = (0..3).map(|k| P3[(k + 2) % 3]).collect();
        assert_eq!(orbit_distance(&P3, &shifted), 0.0);
        let mut off = shifted.clone();
        off[1].1 += 0.25;
        assert!((orbit_distance(&P3, &off) - 0.25).abs() < 1e-15);
        assert_eq!(orbit_distance(&P3, &P3[..2]), f64::INFINITY);
        assert_eq!(orbit_distance(&[], &[]), 0.0);
        assert_eq!(
            orbit_distance(&[(f64::NAN, 0.0)], &[(0.0, 0.0)]),
            f64::INFINITY
        );
    }

    #[test]
    fn periodic_and_non_periodic_differ() {
        let a = case(0.9, 1, periodic(&[(1.0, 0.0)], 64, 0));
        let b = case(0.9, 0, cloud(0.5, -0.5, 1.0, 64, 0.3));
        assert!(!same_attractor(&a, &b, 1e-3));
        assert!(!same_attractor(&b, &a, 1e-3));
    }

    #[test]
    fn chaotic_clouds_overlapping_are_same_and_disjoint_are_not() {
        let a = case(0.95, 0, cloud(2.0, -1.0, 2.0, 100, 0.31));
        // Another sampling of the same region.
        let b = case(0.95, 0, cloud(2.0, -1.0, 2.0, 100, 0.77));
        assert!((a.x_rms - b.x_rms).abs() < RMS_REL * a.x_rms);
        assert!(same_attractor(&a, &b, 1e-3));
        // A cloud elsewhere in the phase plane.
        let c = case(0.95, 0, cloud(2.0, 3.0, 2.0, 100, 0.77));
        assert!(!same_attractor(&a, &c, 1e-3));
        // Overlapping boxes but x_rms 20 % apart.
        let mut d = b.clone();
        d.x_rms *= 1.2;
        assert!(!same_attractor(&a, &d, 1e-3));
    }

    #[test]
    fn reduce_orbit_finds_the_shortest_period_at_the_tolerance() {
        // A period-2 orbit still converging along a multiplier near −1 can
        // be detected as period 4: the four points are two, up to 1e-5.
        let o = [
            (1.0, 0.5),
            (-1.0, 0.2),
            (1.0 + 1e-5, 0.5),
            (-1.0 - 1e-5, 0.2),
        ];
        assert_eq!(reduce_orbit(&o, 1e-3), &o[2..]);
        assert_eq!(reduce_orbit(&o, 1e-7), &o[..]);
        assert_eq!(reduce_orbit(&P3, 1e-3), &P3[..]);
        let p1 = [(2.0, 1.0); 3];
        assert_eq!(reduce_orbit(&p1, 1e-3).len(), 1);
        assert!(reduce_orbit(&[], 1e-3).is_empty());
    }

    #[test]
    fn centroid_distance_is_relative_and_compares_any_periods() {
        let a = [(4.0, 0.0), (2.0, 0.0)];
        let b = [(3.0, 0.5)];
        assert!((centroid_distance(&a, &b) - 0.5 / 4.0).abs() < 1e-15);
        assert_eq!(centroid_distance(&a, &b), centroid_distance(&b, &a));
        assert_eq!(centroid_distance(&a, &[]), f64::INFINITY);
        assert_eq!(centroid_distance(&a, &[(f64::NAN, 0.0)]), f64::INFINITY);
        // Never more than the orbit distance of a cyclic shift.
        let c = [(2.5, 0.1), (4.2, -0.1)];
        let scale = orbit_scale(&a).max(orbit_scale(&c));
        assert!(centroid_distance(&a, &c) <= orbit_distance(&a, &c) / scale);
    }

    #[test]
    fn status_decides_when_a_case_is_not_ok() {
        let a = case(2.0, 1, periodic(&[(1.0, 0.0)], 64, 0));
        let mut d1 = a.clone();
        d1.status = Status::Diverged;
        let mut d2 = a.clone();
        d2.status = Status::Diverged;
        let mut s = a.clone();
        s.status = Status::Stalled;
        assert!(same_attractor(&d1, &d2, 1e-3));
        assert!(!same_attractor(&a, &d1, 1e-3));
        assert!(!same_attractor(&d1, &s, 1e-3));
    }

    #[test]
    fn transients_approach_an_orbit_and_clouds_do_not() {
        let orbit = [(1.0, 0.5), (-1.0, -0.5)];
        // Alternating about the period-2 orbit, the deviation halving every
        // 10 samples: approaching. Held at 2 %: not (still 2 % off).
        let settle = |k: usize, d: f64| {
            let (x, v) = orbit[k % 2];
            (x + d, v - d)
        };
        let shrinking: Vec<_> = (0..100)
            .map(|k| settle(k, 0.04 * 0.5f64.powf(k as f64 / 10.0)))
            .collect();
        assert!(approaches(&shrinking, &orbit));
        let held: Vec<_> = (0..100).map(|k| settle(k, 0.02)).collect();
        assert!(!approaches(&held, &orbit));
        let on: Vec<_> = (0..100).map(|k| settle(k, 1e-4)).collect();
        assert!(approaches(&on, &orbit));
        // A cloud spread over the orbit's region never approaches it.
        let cloud: Vec<_> = (0..100)
            .map(|k| ((k as f64 * 0.7).sin(), 0.5 * (k as f64 * 1.3).cos()))
            .collect();
        assert!(!approaches(&cloud, &orbit));
        assert!(!approaches(&shrinking[..3], &orbit));
        assert!(!approaches(&shrinking, &[]));
    }
}
