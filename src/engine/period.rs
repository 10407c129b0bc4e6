//! Period of a stroboscopic sequence.

/// The smallest `n ≤ n_max` with `|s[k+n] − s[k]| ≤ tol` for every k, where
/// `tol = rtol · max(1, max |x|, max |x′|)`; 0 when there is none.
///
/// Every sample takes part, so a case whose transient has not died out
/// within the tolerance is reported as not periodic (at least `2n` samples
/// are needed to call a sequence period n).
///
/// # Method
/// Direct comparison of samples n apart, the stroboscopic analogue of
/// checking a Poincaré map's fixed points of order n.
pub fn detect_period(samples: &[(f64, f64)], n_max: usize, rtol: f64) -> u32 {
    if samples
        .iter()
        .any(|(x, v)| !x.is_finite() || !v.is_finite())
    {
        return 0;
    }
    let scale = samples
        .iter()
        .fold(1.0f64, |m, &(x, v)| m.max(x.abs()).max(v.abs()));
    let tol = rtol * scale;
    (1..=n_max.min(samples.len() / 2))
        .find(|&n| {
            samples
                .iter()
                .zip(&samples[n..])
                .all(|(a, b)| (a.0 - b.0).abs() <= tol && (a.1 - b.1).abs() <= tol)
        })
        .map_or(0, |n| n as u32)
}

/// Whether a sequence that [`detect_period`] finds not periodic is still
/// closing in on an orbit: for the `n ≤ n_max` (and at most a quarter of
/// the samples) whose samples `n` apart
/// end closest, the largest distance in each quarter of those pairs
/// falls from quarter to quarter, to under half of the first quarter's
/// and under 100 times the period test's tolerance. A slow transient
/// passes; chaos, quasi-periodic motion and the integration's own noise
/// about an orbit, whose distances do not keep falling, do not.
pub fn closing_in(samples: &[(f64, f64)], n_max: usize, rtol: f64) -> bool {
    let scale = samples
        .iter()
        .fold(1.0f64, |m, &(x, v)| m.max(x.abs()).max(v.abs()));
    let tol = rtol * scale;
    let quarters = |n: usize| {
        let d: Vec<f64> = samples
            .iter()
            .zip(&samples[n..])
            .map(|(a, b)| (a.0 - b.0).abs().max((a.1 - b.1).abs()))
            .collect();
        let q = d.len() / 4;
        let max = |s: &[f64]| s.iter().fold(0.0f64, |m, &x| m.max(x));
        [0, 1, 2, 3].map(|k| max(&d[d.len() - (4 - k) * q..d.len() - (3 - k) * q]))
    };
    let Some(q) = (1..=n_max.min(samples.len() / 4))
        .map(quarters)
        .min_by(|a, b| a[3].total_cmp(&b[3]))
    else {
        return false;
    };
    q[0] > q[1] && q[1] > q[2] && q[2] > q[3] && q[3] < 0.5 * q[0] && q[3] < 100.0 * tol
}

#[cfg(test)]
mod tests {
    use super::{closing_in, detect_period};

    fn seq(n: usize, len: usize) -> Vec<(f64, f64)> {
        (0..len)
            .map(|k| {
                let p = (k % n) as f64;
                (1.0 + p * 0.37 + (p * 1.3).sin(), -0.5 * p)
            })
            .collect()
    }

    #[test]
    fn finds_periods_of_synthetic_sequences() {
        for n in [1, 2, 3, 4, 8, 16, 32] {
            assert_eq!(
                detect_period(&seq(n, 100), 32, 1e-6),
                n as u32,
                "period {n}"
            );
        }
        // Period 33 is beyond n_max.
        assert_eq!(detect_period(&seq(33, 100), 32, 1e-6), 0);
    }

    #[test]
    fn small_noise_is_tolerated_and_large_is_not() {
        let mut s = seq(2, 100);
        for (k, p) in s.iter_mut().enumerate() {
            p.0 += 1e-9 * (k as f64).sin();
        }
        assert_eq!(detect_period(&s, 32, 1e-6), 2);
        s[50].0 += 1e-3;
        assert_eq!(detect_period(&s, 32, 1e-6), 0);
    }

    /// `n` iterates of the logistic map at r = 4: chaos.
    fn logistic(n: usize) -> Vec<(f64, f64)> {
        let mut x = 0.2f64;
        (0..n)
            .map(|_| {
                x = 4.0 * x * (1.0 - x);
                (x, 0.0)
            })
            .collect()
    }

    #[test]
    fn chaos_and_a_decaying_transient_are_not_periodic() {
        assert_eq!(detect_period(&logistic(100), 32, 1e-6), 0);
        let slow: Vec<_> = (0..100).map(|k| (1.0 + 0.9f64.powi(k), 0.0)).collect();
        assert_eq!(detect_period(&slow, 32, 1e-6), 0);
        assert_eq!(detect_period(&[], 32, 1e-6), 0);
        assert_eq!(detect_period(&[(f64::NAN, 0.0); 10], 32, 1e-6), 0);
    }

    #[test]
    fn a_slow_transient_closes_in_and_chaos_and_noise_do_not() {
        // Period 2 about (1, 0), its distance to the orbit shrinking 0.93×
        // a period: from 1e-4 to 3e-6 over 50 samples, not yet periodic.
        let slow: Vec<_> = (0..50)
            .map(|k| {
                let d = 1e-4 * 0.93f64.powi(k);
                (1.0 + if k % 2 == 0 { 0.3 } else { -0.3 } + d, -d)
            })
            .collect();
        assert_eq!(detect_period(&slow, 32, 1e-6), 0);
        assert!(closing_in(&slow, 32, 1e-6));
        // Against a 1000 times tighter test the end is still too far off
        // for another record to settle it.
        assert!(!closing_in(&slow, 32, 1e-9));
        assert!(!closing_in(&logistic(50), 32, 1e-6));
        // Noise about a fixed point, above the tolerance but not shrinking.
        let noise: Vec<_> = (0..50)
            .map(|k| (1.0 + 3e-5 * ((k * k) as f64).sin(), 0.0))
            .collect();
        assert_eq!(detect_period(&noise, 32, 1e-5), 0);
        assert!(!closing_in(&noise, 32, 1e-5));
        assert!(!closing_in(&[], 32, 1e-5));
    }
}
