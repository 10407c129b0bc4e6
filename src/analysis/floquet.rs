//! Floquet multipliers of a periodic orbit of a one-degree-of-freedom
//! forced oscillator: the eigenvalues of its 2×2 monodromy matrix, the
//! product of the stroboscopic map's Jacobians over the orbit's periods.
//!
//! The 2×2 algebra is written out by hand: it is closed-form, and the
//! product check det M = exp(∫ ∂y″/∂y′ dt) follows from it. A damped
//! one-degree-of-freedom map has |μ₁μ₂| = det M < 1, so a complex pair has
//! modulus √det M < 1: it can never cross the unit circle, and there is no
//! Neimark–Sacker bifurcation to look for ([`Floquet::neimark_sacker_possible`]).

/// A Floquet multiplier μ = re + i·im.
pub type Multiplier = (f64, f64);

/// A 2×2 matrix, rows first.
pub type Mat2 = [[f64; 2]; 2];

/// The identity.
pub const IDENTITY: Mat2 = [[1.0, 0.0], [0.0, 1.0]];

/// a·b.
pub fn mul(a: &Mat2, b: &Mat2) -> Mat2 {
    let mut c = [[0.0; 2]; 2];
    for (i, row) in c.iter_mut().enumerate() {
        for (j, cij) in row.iter_mut().enumerate() {
            *cij = a[i][0] * b[0][j] + a[i][1] * b[1][j];
        }
    }
    c
}

/// a·v.
pub fn apply(a: &Mat2, v: [f64; 2]) -> [f64; 2] {
    [
        a[0][0] * v[0] + a[0][1] * v[1],
        a[1][0] * v[0] + a[1][1] * v[1],
    ]
}

/// The Jacobian of one period from the tangent vectors a case started at
/// the identity carries at its end ([`crate::engine::record::CaseRecord::tangent`]).
pub fn from_tangent(t: [f64; 4]) -> Mat2 {
    [[t[0], t[2]], [t[1], t[3]]]
}

/// The monodromy matrix J_{n−1}···J₁J₀ of the per-period Jacobians `js`,
/// first period first.
pub fn monodromy(js: &[Mat2]) -> Mat2 {
    js.iter().fold(IDENTITY, |m, j| mul(j, &m))
}

/// The multipliers of a monodromy matrix and what they say.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Floquet {
    /// Largest modulus first.
    pub multipliers: [Multiplier; 2],
    /// tr M.
    pub trace: f64,
    /// det M = μ₁μ₂.
    pub det: f64,
}

impl Floquet {
    /// The multipliers of `m`.
    pub fn of(m: &Mat2) -> Self {
        Self::with_det(m, m[0][0] * m[1][1] - m[0][1] * m[1][0])
    }

    /// The multipliers of `m` whose determinant is known to be `det`: for
    /// a product of Jacobians, the product of theirs, which stays accurate
    /// where the entries of a strongly unstable orbit's M (1e12) would
    /// cancel.
    pub fn with_det(m: &Mat2, det: f64) -> Self {
        let trace = m[0][0] + m[1][1];
        let half = 0.5 * trace;
        let disc = half * half - det;
        let multipliers = if disc >= 0.0 {
            // The root of larger modulus without cancellation, the other
            // from the product.
            let big = half + half.signum() * disc.sqrt();
            let small = if big != 0.0 { det / big } else { 0.0 };
            [(big, 0.0), (small, 0.0)]
        } else {
            let im = (-disc).sqrt();
            [(half, im), (half, -im)]
        };
        Floquet {
            multipliers,
            trace,
            det,
        }
    }

    /// Both multipliers inside the unit circle.
    pub fn stable(&self) -> bool {
        modulus(self.multipliers[0]) < 1.0
    }

    /// det(M − I) = (1 − μ₁)(1 − μ₂): changes sign where a real multiplier
    /// passes through +1 (a fold, or a branch point).
    pub fn fold_test(&self) -> f64 {
        1.0 - self.trace + self.det
    }

    /// det(M + I) = (1 + μ₁)(1 + μ₂): changes sign where a real multiplier
    /// passes through −1 (a period doubling); positive for a complex pair.
    pub fn doubling_test(&self) -> f64 {
        1.0 + self.trace + self.det
    }

    /// True if a complex pair could reach the unit circle, which needs
    /// det M = |μ|² ≥ 1: never for a damped oscillator.
    pub fn neimark_sacker_possible(&self) -> bool {
        self.det >= 1.0
    }
}

/// |μ|.
pub fn modulus(m: Multiplier) -> f64 {
    m.0.hypot(m.1)
}

/// A unit vector w with (M + I)w ≈ 0: the direction the period-2n orbit
/// branches off in at a period doubling of `m`.
pub fn doubling_direction(m: &Mat2) -> [f64; 2] {
    let a = [[m[0][0] + 1.0, m[0][1]], [m[1][0], m[1][1] + 1.0]];
    // The null vector is orthogonal to the larger row of M + I.
    let r = if a[0][0].hypot(a[0][1]) >= a[1][0].hypot(a[1][1]) {
        a[0]
    } else {
        a[1]
    };
    let w = [-r[1], r[0]];
    let n = w[0].hypot(w[1]);
    if n > 0.0 {
        [w[0] / n, w[1] / n]
    } else {
        [1.0, 0.0]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn real_and_complex_pairs() {
        let f = Floquet::of(&[[-0.81, 0.0], [0.0, -0.5]]);
        assert_eq!(f.multipliers, [(-0.81, 0.0), (-0.5, 0.0)]);
        assert!(f.stable());
        assert!(f.doubling_test() > 0.0 && f.fold_test() > 0.0);
        // A rotation scaled by 0.6: a complex pair of modulus 0.6.
        let (c, s) = (0.6 * 0.3f64.cos(), 0.6 * 0.3f64.sin());
        let f = Floquet::of(&[[c, -s], [s, c]]);
        assert!((modulus(f.multipliers[0]) - 0.6).abs() < 1e-15);
        assert!((f.det.sqrt() - 0.6).abs() < 1e-15);
        assert!(!f.neimark_sacker_possible());
        // Product and trace are kept through a large, strongly unstable pair.
        let f = Floquet::of(&[[1e12, 3.0], [0.0, 1e-14]]);
        assert_eq!(f.multipliers[0].0, 1e12);
        assert!((f.multipliers[1].0 - 1e-14).abs() < 1e-28);
    }

    #[test]
    fn monodromy_is_the_product_in_time_order() {
        let a = [[1.0, 2.0], [0.0, 1.0]];
        let b = [[1.0, 0.0], [3.0, 1.0]];
        assert_eq!(monodromy(&[a, b]), mul(&b, &a));
        let m = [[-1.5, 0.4], [0.3, -0.2]];
        let w = doubling_direction(&[[-1.0, 0.0], [0.0, 0.3]]);
        assert_eq!(w.map(f64::abs), [1.0, 0.0]);
        let _ = apply(&m, w);
    }
}
