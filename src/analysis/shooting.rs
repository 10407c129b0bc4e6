//! Multiple shooting for periodic orbits: a period-n orbit is a fixed point
//! of P^n, P the stroboscopic map over one forcing period (τ = 0 to τ = 0).
//!
//! The unknowns are the strobe states u₀ … u_{n−1} of the orbit's n periods
//! and the continuation parameter λ, z = (u₀, …, u_{n−1}, λ); the residual
//! is G_k = P_λ(u_k) − u_{k+1 mod n}. One Newton step solves the bordered
//! block-cyclic system
//!
//! ```text
//! ⎡ J₀  −I             ∂P/∂λ(u₀)     ⎤
//! ⎢      J₁  −I        ∂P/∂λ(u₁)     ⎥
//! ⎢           ⋱    ⋱   ⋮             ⎥  δz = −(G, c·z − r)
//! ⎢ −I          J_{n−1} ∂P/∂λ(u_{n−1})⎥
//! ⎣         c (the border)            ⎦
//! ```
//!
//! with `faer`'s LU: segments of one period each keep every block of the
//! size of one period's growth, so strongly unstable orbits (multipliers of
//! 1e12, the saddles inside chaotic bands) still converge, where single
//! shooting on P^n would not. The Jacobians J_k come from the variational
//! equation started from the identity, integrated by the engine's
//! crossing-aware DP5 with the segment; the saltation matrices at the
//! backlash edges and at the parabolic STE's velocity jump are the identity
//! (the dead zone is continuous and the jump does not depend on the state).
//! ∂P/∂λ is a forward difference.

use faer::Mat;
use faer::prelude::Solve;

use crate::analysis::floquet::{Floquet, Mat2, from_tangent, monodromy};
use crate::engine::batch::{Chain, Method, Periods, Settings, collect};
use crate::engine::record::{Regime, Status};
use crate::engine::regime::regime;
use crate::error::Result;
use crate::lanes::Wide;
use crate::models::{Model, Named};

/// The end of one period integrated from a strobe state.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SegmentEnd {
    /// The strobe state one period later.
    pub end: (f64, f64),
    /// ∂end/∂start.
    pub jac: Mat2,
    /// x_rms, x_min, x_max over the period.
    pub x_rms: f64,
    pub x_min: f64,
    pub x_max: f64,
    /// ∫ ∂y″/∂y′ over the period (exact, from the model).
    pub trace_integral: f64,
    /// Integrated to the end with finite values.
    pub ok: bool,
}

/// Integrates one-period segments of a model in the engine's lane batches,
/// at a tolerance tight enough for Newton.
pub struct Shooter<'a, M: Model> {
    pub model: &'a M,
    settings: Settings,
    threads: usize,
    /// The continuation parameter's name.
    pub param: String,
}

impl<'a, M: Model> Shooter<'a, M> {
    /// A shooter for `model` continuing `param`, integrating at relative and
    /// absolute tolerance `tol` on `threads` threads (0: all cores).
    pub fn new(model: &'a M, param: &str, tol: f64, threads: usize) -> Self {
        let settings = Settings {
            method: Method::Dp54 {
                rtol: tol,
                atol: tol,
            },
            transient: Periods::Fixed(0),
            record: Periods::Fixed(1),
            lyapunov: true,
            max_period: 1,
            // One period is the segment, never more.
            extend: 0,
            ..Settings::default()
        };
        Shooter {
            model,
            settings,
            threads,
            param: param.to_string(),
        }
    }

    /// The parameters `base` with the continuation parameter at `lambda`.
    pub fn at(&self, base: &M::Params, lambda: f64) -> Result<M::Params> {
        let mut p = base.clone();
        p.set(&self.param, lambda)?;
        Ok(p)
    }

    /// One period from each (parameters, strobe state), in order.
    pub fn segments(&self, requests: &[(M::Params, (f64, f64))]) -> Vec<SegmentEnd> {
        let chains: Vec<_> = requests
            .iter()
            .enumerate()
            .map(|(i, (p, u))| Chain::single(i as u64, p.clone(), Some(*u)))
            .collect();
        let records = collect::<Wide, M>(self.model, &self.settings, &chains, self.threads);
        records
            .iter()
            .map(|r| {
                let omega = self.model.omega(&r.params);
                let ok = r.status == Status::Ok
                    && r.x_end.is_finite()
                    && r.v_end.is_finite()
                    && r.tangent.iter().all(|t| t.is_finite());
                SegmentEnd {
                    end: (r.x_end, r.v_end),
                    jac: from_tangent(r.tangent),
                    x_rms: r.x_rms,
                    x_min: r.x_min,
                    x_max: r.x_max,
                    trace_integral: 2.0 * std::f64::consts::PI / omega
                        * self.model.mean_trace(&r.params),
                    ok,
                }
            })
            .collect()
    }
}

/// What one orbit's segments say about it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct OrbitStats {
    pub floquet: Floquet,
    /// |det M − exp(∫ ∂y″/∂y′)| / exp(∫ ∂y″/∂y′), det M as the product
    /// of the periods' det J_k.
    pub det_residual: f64,
    pub x_rms: f64,
    pub x_min: f64,
    pub x_max: f64,
    pub regime: Regime,
}

/// The statistics of an orbit from its n segments (in period order).
pub fn orbit_stats(segs: &[SegmentEnd]) -> OrbitStats {
    let js: Vec<Mat2> = segs.iter().map(|s| s.jac).collect();
    let det = js
        .iter()
        .map(|j| j[0][0] * j[1][1] - j[0][1] * j[1][0])
        .product();
    let floquet = Floquet::with_det(&monodromy(&js), det);
    let exact = segs.iter().map(|s| s.trace_integral).sum::<f64>().exp();
    let n = segs.len() as f64;
    let x_min = segs.iter().map(|s| s.x_min).fold(f64::INFINITY, f64::min);
    let x_max = segs
        .iter()
        .map(|s| s.x_max)
        .fold(f64::NEG_INFINITY, f64::max);
    OrbitStats {
        floquet,
        det_residual: (floquet.det - exact).abs() / exact,
        x_rms: (segs.iter().map(|s| s.x_rms * s.x_rms).sum::<f64>() / n).sqrt(),
        x_min,
        x_max,
        regime: regime(x_min, x_max),
    }
}

/// The linear part of one Newton step at z = (u₀, …, u_{n−1}, λ): the
/// segments from every u_k at λ (`base`) and ∂P/∂λ at each u_k (`dp`).
pub struct Linearization<'s> {
    pub base: &'s [SegmentEnd],
    pub dp: &'s [(f64, f64)],
}

/// ∂P/∂λ at each segment's start by a forward difference: the segments
/// at λ (`base`) and at λ + `h` (`shifted`).
pub fn parameter_column(base: &[SegmentEnd], shifted: &[SegmentEnd], h: f64) -> Vec<(f64, f64)> {
    base.iter()
        .zip(shifted)
        .map(|(s, t)| ((t.end.0 - s.end.0) / h, (t.end.1 - s.end.1) / h))
        .collect()
}

impl Linearization<'_> {
    /// Number of unknowns, 2n + 1.
    pub fn size(&self) -> usize {
        2 * self.base.len() + 1
    }

    /// The residual G(z) (2n values).
    pub fn residual(&self, z: &[f64]) -> Vec<f64> {
        let n = self.base.len();
        let mut g = Vec::with_capacity(2 * n);
        for (k, s) in self.base.iter().enumerate() {
            let next = (k + 1) % n;
            g.push(s.end.0 - z[2 * next]);
            g.push(s.end.1 - z[2 * next + 1]);
        }
        g
    }

    /// The bordered matrix: DG (2n rows) and the border row `c`.
    fn matrix(&self, c: &[f64]) -> Mat<f64> {
        let n = self.base.len();
        let m = self.size();
        let mut a = Mat::<f64>::zeros(m, m);
        for (k, (s, d)) in self.base.iter().zip(self.dp).enumerate() {
            let next = (k + 1) % n;
            for r in 0..2 {
                for col in 0..2 {
                    a[(2 * k + r, 2 * k + col)] += s.jac[r][col];
                }
                a[(2 * k + r, 2 * next + r)] -= 1.0;
            }
            a[(2 * k, m - 1)] = d.0;
            a[(2 * k + 1, m - 1)] = d.1;
        }
        for (j, v) in c.iter().enumerate() {
            a[(m - 1, j)] = *v;
        }
        a
    }

    /// Solve [DG; c] x = b.
    pub fn solve(&self, c: &[f64], b: &[f64]) -> Vec<f64> {
        let a = self.matrix(c);
        let lu = a.partial_piv_lu();
        let mut rhs = Mat::<f64>::from_fn(b.len(), 1, |i, _| b[i]);
        lu.solve_in_place(&mut rhs);
        (0..b.len()).map(|i| rhs[(i, 0)]).collect()
    }

    /// The Newton step δz with G(z + δz) ≈ 0 and c·(z + δz) = r.
    pub fn step(&self, z: &[f64], c: &[f64], r: f64) -> Vec<f64> {
        let mut b: Vec<f64> = self.residual(z).iter().map(|g| -g).collect();
        let cz: f64 = c.iter().zip(z).map(|(a, b)| a * b).sum();
        b.push(r - cz);
        self.solve(c, &b)
    }

    /// The tangent of the solution curve: DG·t = 0, c·t = 1 (not normalized).
    pub fn tangent(&self, c: &[f64]) -> Vec<f64> {
        let mut b = vec![0.0; self.size()];
        b[self.size() - 1] = 1.0;
        self.solve(c, &b)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A linear map u ↦ A u + λ b with its exact Jacobians: one Newton step
    /// lands on the fixed point for every n.
    #[test]
    fn one_newton_step_solves_a_linear_map() {
        let a = [[0.5, 0.2], [-0.3, 0.4]];
        let b = [1.0, -2.0];
        for n in 1..4 {
            let z: Vec<f64> = (0..2 * n).map(|i| 0.1 * i as f64).chain([0.7]).collect();
            let seg = |u: (f64, f64), l: f64| SegmentEnd {
                end: (
                    a[0][0] * u.0 + a[0][1] * u.1 + l * b[0],
                    a[1][0] * u.0 + a[1][1] * u.1 + l * b[1],
                ),
                jac: a,
                x_rms: 0.0,
                x_min: 0.0,
                x_max: 0.0,
                trace_integral: 0.0,
                ok: true,
            };
            let us: Vec<(f64, f64)> = (0..n).map(|k| (z[2 * k], z[2 * k + 1])).collect();
            let base: Vec<_> = us.iter().map(|&u| seg(u, 0.7)).collect();
            let shifted: Vec<_> = us.iter().map(|&u| seg(u, 0.7 + 1e-3)).collect();
            let dp = parameter_column(&base, &shifted, 1e-3);
            let lin = Linearization {
                base: &base,
                dp: &dp,
            };
            let mut c = vec![0.0; 2 * n + 1];
            c[2 * n] = 1.0;
            let d = lin.step(&z, &c, 0.7);
            let z1: Vec<f64> = z.iter().zip(&d).map(|(a, b)| a + b).collect();
            // Fixed point of u = A u + λ b: (I − A)u = λ b.
            let det = (1.0 - a[0][0]) * (1.0 - a[1][1]) - a[0][1] * a[1][0];
            let ux = 0.7 * ((1.0 - a[1][1]) * b[0] + a[0][1] * b[1]) / det;
            let uv = 0.7 * (a[1][0] * b[0] + (1.0 - a[0][0]) * b[1]) / det;
            for k in 0..n {
                assert!((z1[2 * k] - ux).abs() < 1e-12, "n {n}: {z1:?}");
                assert!((z1[2 * k + 1] - uv).abs() < 1e-12);
            }
            assert!((z1[2 * n] - 0.7).abs() < 1e-15);
        }
    }
}
