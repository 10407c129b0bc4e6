//! The published ensemble protocols, with their reference set-ups: the
//! Lorenz ensemble of the DiffEqGPU paper and the pendulum basin-stability
//! run of bSTAB and pyBasin.

use crate::engine::flow::{Case, FlowMethod};
use crate::models::lorenz::Lorenz;
use crate::models::pendulum::PendulumParams;

/// DiffEqGPU's Lorenz ensemble: σ = 10, u₀ = (1, 0, 0), t ∈ [0, 1],
/// 1000 fixed steps. The benchmark script (GPUODEBenchmarks,
/// `GPU_ODE_Julia/bench_cpu.jl`) writes β as the literal 2.666.
pub const LORENZ: Lorenz = Lorenz {
    sigma: 10.0,
    beta: 2.666,
};
/// Trajectories of the published Lorenz run (2¹⁹).
pub const LORENZ_N: usize = 524_288;
/// Time span of the Lorenz protocol.
pub const LORENZ_SPAN: (f64, f64) = (0.0, 1.0);
/// Fixed steps of the Lorenz protocol (dt = 0.001).
pub const LORENZ_STEPS: u64 = 1000;
/// Largest ρ; case i of n has ρ = 21·i/(n − 1), as Julia's
/// `range(0.0, stop = 21.0, length = n)`.
pub const RHO_MAX: f64 = 21.0;

/// The Lorenz cases: ρ evenly spaced over [0, 21], both ends included.
pub fn lorenz_cases(n: usize) -> Vec<Case<f64, 3>> {
    let d = (n.max(2) - 1) as f64;
    (0..n)
        .map(|i| Case {
            params: RHO_MAX * i as f64 / d,
            y0: [1.0, 0.0, 0.0],
        })
        .collect()
}

/// Initial conditions of the published pendulum run.
pub const PENDULUM_N: usize = 100_000;
/// Time span of the pendulum protocol.
pub const PENDULUM_SPAN: (f64, f64) = (0.0, 1000.0);
/// pyBasin's solver settings: Dopri5, rtol 1e-8, atol 1e-6, dt0 0.1
/// (`benchmarks/solver_comparison/benchmark_solver_comparison.py`).
pub const PENDULUM_METHOD: FlowMethod = FlowMethod::Dp54 {
    rtol: 1e-8,
    atol: 1e-6,
    h0: 0.1,
    max_steps: 1 << 20,
};

/// The sampling box: θ ∈ [−π + asin(T/K), π + asin(T/K)], ω ∈ [−10, 10].
pub fn pendulum_box(p: &PendulumParams) -> [(f64, f64); 2] {
    let s = (p.torque / p.k).asin();
    let pi = std::f64::consts::PI;
    [(-pi + s, pi + s), (-10.0, 10.0)]
}

/// SplitMix64: a well-mixed 64-bit hash of `x`.
fn splitmix(mut x: u64) -> u64 {
    x = x.wrapping_add(0x9e37_79b9_7f4a_7c15);
    x = (x ^ (x >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    x = (x ^ (x >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    x ^ (x >> 31)
}

/// A uniform number in [0, 1) from `x`.
fn unit(x: u64) -> f64 {
    (splitmix(x) >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
}

/// `n` initial conditions uniform in [`pendulum_box`]; case i depends
/// only on (`seed`, i).
pub fn pendulum_cases(n: usize, seed: u64, p: PendulumParams) -> Vec<Case<PendulumParams, 2>> {
    let [(a0, a1), (b0, b1)] = pendulum_box(&p);
    let base = splitmix(seed);
    (0..n as u64)
        .map(|i| {
            let key = base ^ i.wrapping_mul(0xd1b5_4a32_d192_ed03);
            let (u, v) = (unit(key), unit(key ^ 0x5555_5555_5555_5555));
            Case {
                params: p,
                y0: [a0 + (a1 - a0) * u, b0 + (b1 - b0) * v],
            }
        })
        .collect()
}

/// The attractor a pendulum trajectory ended on.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Attractor {
    /// At rest: |ω| < 0.01 at the end time.
    FixedPoint,
    /// Rotating: |ω| > 1 (the running orbit circulates at ω ≈ T/α).
    LimitCycle,
    /// Neither (not settled) or a failed trajectory.
    Other,
}

impl Attractor {
    /// The label used in tables and summaries.
    pub fn as_str(self) -> &'static str {
        match self {
            Attractor::FixedPoint => "FP",
            Attractor::LimitCycle => "LC",
            Attractor::Other => "other",
        }
    }
}

/// Classify by the final state. pyBasin's own criterion,
/// |max ω − mean ω| < 0.01 over t ∈ [950, 1000], separates the same two
/// sets: at rest ω decays like e^(−αt/2) (≈ e^(−50) by t = 1000), while
/// the rotating orbit keeps ω near T/α = 5 and never comes near zero.
pub fn classify(y: [f64; 2]) -> Attractor {
    let w = y[1].abs();
    if w < 0.01 {
        Attractor::FixedPoint
    } else if w > 1.0 {
        Attractor::LimitCycle
    } else {
        Attractor::Other
    }
}
