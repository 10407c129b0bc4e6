//! The published ensemble protocols scaled down: DiffEqGPU's Lorenz ensemble
//! with 1/16 of its 524,288 trajectories (fixed-step RK4, 1000 steps) and
//! pyBasin's driven pendulum with 1/100 of its 100,000 initial conditions
//! (adaptive DP5(4), t ∈ [0, 1000]); scalar, f64x4 and f64x8 lanes on one
//! thread, then the build's lanes on 1 and 2 threads. Throughput is in
//! trajectories, so the reports read cases per second.
//!
//! `cargo bench --bench protocols` (about a minute on two cores). The full
//! protocols run from the command line: `gearscan ensemble lorenz`,
//! `gearscan ensemble pendulum`.

use std::hint::black_box;
use std::time::Duration;

use criterion::{BenchmarkId, Criterion, Throughput, criterion_group, criterion_main};
use gearscan::engine::flow::{Case, Flow, FlowMethod, integrate};
use gearscan::lanes::{Real, Wide, Wide4, Wide8};
use gearscan::models::pendulum::{Pendulum, PendulumParams};
use gearscan::models::protocols as protocol;

/// Lanes of `R` on `threads` threads, one benchmark.
#[allow(clippy::too_many_arguments)]
fn one<R: Real, F: Flow<N>, const N: usize>(
    c: &mut Criterion,
    group: &str,
    name: &str,
    flow: &F,
    cases: &[Case<F::Params, N>],
    span: (f64, f64),
    method: FlowMethod,
    threads: usize,
) {
    let mut g = c.benchmark_group(group);
    g.throughput(Throughput::Elements(cases.len() as u64));
    g.bench_function(BenchmarkId::new(name, threads), |b| {
        b.iter(|| integrate::<R, F, N>(flow, black_box(cases), span, method, threads))
    });
    g.finish();
}

fn lorenz(c: &mut Criterion) {
    let cases = protocol::lorenz_cases(protocol::LORENZ_N / 16);
    let (f, span) = (protocol::LORENZ, protocol::LORENZ_SPAN);
    let m = FlowMethod::Rk4 {
        steps: protocol::LORENZ_STEPS,
    };
    let g = "lorenz_rk4_32768";
    one::<f64, _, 3>(c, g, "f64", &f, &cases, span, m, 1);
    one::<Wide4, _, 3>(c, g, "f64x4", &f, &cases, span, m, 1);
    one::<Wide8, _, 3>(c, g, "f64x8", &f, &cases, span, m, 1);
    one::<Wide, _, 3>(c, g, "Wide", &f, &cases, span, m, 2);
}

fn pendulum(c: &mut Criterion) {
    let cases = protocol::pendulum_cases(protocol::PENDULUM_N / 100, 42, PendulumParams::BSTAB);
    let (m, span) = (protocol::PENDULUM_METHOD, protocol::PENDULUM_SPAN);
    let g = "pendulum_dp54_1000";
    one::<f64, _, 2>(c, g, "f64", &Pendulum, &cases, span, m, 1);
    one::<Wide4, _, 2>(c, g, "f64x4", &Pendulum, &cases, span, m, 1);
    one::<Wide8, _, 2>(c, g, "f64x8", &Pendulum, &cases, span, m, 1);
    one::<Wide, _, 2>(c, g, "Wide", &Pendulum, &cases, span, m, 2);
}

criterion_group! {
    name = protocols;
    config = Criterion::default()
        .sample_size(10)
        .warm_up_time(Duration::from_secs(1))
        .measurement_time(Duration::from_secs(4));
    targets = lorenz, pendulum
}
criterion_main!(protocols);
