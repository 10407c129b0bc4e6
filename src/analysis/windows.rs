//! Coexistence windows: ω intervals where the up and down sweeps settle on
//! different attractors (docs/MODEL.md, "Sweeps").

use super::attractors::same_attractor;
use crate::engine::record::CaseRecord;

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
pub fn find_windows<P>(up: &[CaseRecord<P>], down: &[CaseRecord<P>], tol: f64) -> Vec<Window> {
    debug_assert_eq!(
        up.len(),
        down.len(),
        "up and down sweeps on different grids"
    );
    let mut out = Vec::new();
    let mut open: Option<usize> = None;
    for (k, (u, d)) in up.iter().zip(down).enumerate() {
        let differ = !same_attractor(u, d, tol);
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
        assert!(find_windows::<f64>(&[], &[], 1e-3).is_empty());
    }
}
