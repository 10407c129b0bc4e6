//! Engine benchmarks: one DP5 step of the gear model, a batch of cases, and
//! the thread scaling of a case grid; each scalar and lane-wise or 1 and 2
//! threads side by side. Throughput is in cases (×steps for the step bench),
//! so the reports read cases per second.
//!
//! `cargo bench --bench engine` (about two minutes on two cores).

use std::hint::black_box;
use std::time::Duration;

use criterion::{BenchmarkId, Criterion, Throughput, criterion_group, criterion_main};
use gearscan::engine::batch::{Chain, Periods, Settings, collect};
use gearscan::engine::oscillator::Oscillator;
use gearscan::engine::tableau::dp5_step;
use gearscan::lanes::{Real, Wide, Wide4};
use gearscan::models::gear::{Form, Gear, GearLanes, Params, Ste};

/// The integrated state of `run.rs` with Lyapunov exponents on:
/// `[y, y′, δy₁, δy₁′, δy₂, δy₂′, Q₁, Q₂]`.
const N: usize = 8;

/// The right-hand side of that state, as `run.rs` forms it.
#[inline(always)]
fn rhs<R: Real>(g: &Gear, l: &GearLanes<R>, shift: R, t: R, s: &[R; N]) -> ([R; N], R) {
    let e = g.eval(l, t, s[0], s[1]);
    let dx = e.x - shift;
    let d = [
        s[1],
        e.acc,
        s[3],
        e.dacc_dy.mul_add(s[2], e.dacc_dv * s[3]),
        s[5],
        e.dacc_dy.mul_add(s[4], e.dacc_dv * s[5]),
        dx,
        dx * dx,
    ];
    (d, e.x)
}

/// ω spread over [0.3, 0.9].
fn omega(k: usize, n: usize) -> f64 {
    0.3 + 0.6 * k as f64 / (n.max(2) - 1) as f64
}

/// The relative-form gear model with lane `i` holding the paper preset at
/// ω = `omega(i, 8)`.
fn gear_lanes<R: Real>() -> (Gear, GearLanes<R>) {
    let g = Gear::new(Form::Relative, Ste::Sine, [&Params::paper()]);
    let mut l = g.new_lanes::<R>();
    for i in 0..R::LANES {
        let p = Params {
            omega: omega(i, 8),
            ..Params::paper()
        };
        g.load(&mut l, i, &p);
    }
    (g, l)
}

/// One DP5 step over `R::LANES` cases (each lane its own ω), state near the
/// backlash edge so some lanes are in contact and some not.
fn step<R: Real>(c: &mut Criterion, name: &str) {
    let (g, l) = gear_lanes::<R>();
    let z = R::splat(0.0);
    let y: [R; N] = [
        R::from_fn(|i| 0.5 + 0.3 * i as f64),
        R::splat(0.2),
        R::splat(1.0),
        z,
        z,
        R::splat(1.0),
        z,
        z,
    ];
    let (t, h) = (R::splat(0.3), R::splat(0.05));
    let mut f = |t: R, s: &[R; N]| rhs(&g, &l, z, t, s);
    let k1 = f(t, &y).0;
    let mut grp = c.benchmark_group("dp5_step");
    grp.throughput(Throughput::Elements(R::LANES as u64));
    grp.bench_function(name, |b| {
        b.iter(|| {
            let e = dp5_step(
                &mut f,
                black_box(t),
                black_box(h),
                t + h,
                black_box(&y),
                &k1,
            );
            black_box((e.y, e.err))
        })
    });
    grp.finish();
}

/// One right-hand-side evaluation of the gear model, and its `sin_cos` alone
/// (what the step bench is made of). With AVX-512, LLVM's default
/// `prefer-256-bit` tuning copies an `f64x8` through `black_box` as two ymm
/// halves, and the zmm reload then misses store forwarding: these two
/// figures for `f64x8` halve with `-C target-feature=-prefer-256-bit`.
fn eval<R: Real>(c: &mut Criterion, name: &str) {
    let (g, l) = gear_lanes::<R>();
    let y = R::from_fn(|i| 0.5 + 0.3 * i as f64);
    let v = R::splat(0.2);
    let t = R::from_fn(|i| -2.0 + 0.5 * i as f64);
    let mut grp = c.benchmark_group("eval");
    grp.throughput(Throughput::Elements(R::LANES as u64));
    grp.bench_function(name, |b| {
        b.iter(|| {
            let e = g.eval(&l, black_box(t), black_box(y), black_box(v));
            black_box((e.acc, e.dacc_dy, e.x))
        })
    });
    grp.bench_function(format!("{name} sin_cos"), |b| {
        b.iter(|| black_box(black_box(t).sin_cos()))
    });
    grp.finish();
}

fn steps(c: &mut Criterion) {
    eval::<f64>(c, "f64");
    eval::<Wide4>(c, "f64x4");
    eval::<Wide>(c, &format!("Wide (f64x{})", <Wide as Real>::LANES));
    step::<f64>(c, "f64");
    step::<Wide4>(c, "f64x4");
    step::<Wide>(c, &format!("Wide (f64x{})", <Wide as Real>::LANES));
}

/// `n` single-case chains of the paper preset, ω over [0.3, 0.9].
fn grid(n: usize) -> Vec<Chain<Params>> {
    (0..n)
        .map(|k| Chain {
            id: k as u64,
            points: vec![Params {
                omega: omega(k, n),
                ..Params::paper()
            }],
            start: None,
        })
        .collect()
}

/// Lyapunov on, fixed transient 50 and record 50, plain DP5.
fn bench_settings() -> Settings {
    Settings {
        transient: Periods::Fixed(50),
        record: Periods::Fixed(50),
        crossings: false,
        ..Settings::default()
    }
}

fn batch(c: &mut Criterion) {
    let chains = grid(64);
    let g = Gear::new(
        Form::Relative,
        Ste::Sine,
        chains.iter().flat_map(|c| &c.points),
    );
    let s = bench_settings();
    let mut grp = c.benchmark_group("batch64");
    grp.throughput(Throughput::Elements(64));
    grp.bench_function("f64", |b| {
        b.iter(|| collect::<f64, _>(&g, &s, black_box(&chains), 1))
    });
    grp.bench_function(format!("Wide (f64x{})", <Wide as Real>::LANES), |b| {
        b.iter(|| collect::<Wide, _>(&g, &s, black_box(&chains), 1))
    });
    let c = Settings {
        crossings: true,
        ..s.clone()
    };
    grp.bench_function(
        format!("Wide (f64x{}) crossings", <Wide as Real>::LANES),
        |b| b.iter(|| collect::<Wide, _>(&g, &c, black_box(&chains), 1)),
    );
    grp.finish();
}

fn threads(c: &mut Criterion) {
    // 64 × 2 cases: eight lane batches per thread at two threads.
    let n = 128;
    let chains = grid(n);
    let g = Gear::new(
        Form::Relative,
        Ste::Sine,
        chains.iter().flat_map(|c| &c.points),
    );
    let s = bench_settings();
    let mut grp = c.benchmark_group("grid128_wide");
    grp.throughput(Throughput::Elements(n as u64));
    for t in [1, 2] {
        grp.bench_with_input(BenchmarkId::new("threads", t), &t, |b, &t| {
            b.iter(|| collect::<Wide, _>(&g, &s, black_box(&chains), t))
        });
    }
    grp.finish();
}

criterion_group! {
    name = step_benches;
    config = Criterion::default()
        .sample_size(50)
        .warm_up_time(Duration::from_secs(1))
        .measurement_time(Duration::from_secs(3));
    targets = steps
}
criterion_group! {
    name = run_benches;
    config = Criterion::default()
        .sample_size(10)
        .warm_up_time(Duration::from_secs(1))
        .measurement_time(Duration::from_secs(8));
    targets = batch, threads
}
criterion_main!(step_benches, run_benches);
