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

#[cfg(test)]
mod tests {
    use super::detect_period;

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

    #[test]
    fn chaos_and_a_decaying_transient_are_not_periodic() {
        // Logistic map at r = 4.
        let mut x = 0.2f64;
        let chaos: Vec<_> = (0..100)
            .map(|_| {
                x = 4.0 * x * (1.0 - x);
                (x, 0.0)
            })
            .collect();
        assert_eq!(detect_period(&chaos, 32, 1e-6), 0);
        let slow: Vec<_> = (0..100).map(|k| (1.0 + 0.9f64.powi(k), 0.0)).collect();
        assert_eq!(detect_period(&slow, 32, 1e-6), 0);
        assert_eq!(detect_period(&[], 32, 1e-6), 0);
        assert_eq!(detect_period(&[(f64::NAN, 0.0); 10], 32, 1e-6), 0);
    }
}
