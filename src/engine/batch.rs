//! Runs of chains of cases over rayon, in lane batches
//! ([`crate::engine::stepper`]).
//!
//! A worker thread owns two batches of `R::LANES` lanes and pulls chains
//! from a shared queue; when a lane's chain ends it takes the next one, so
//! batches stay full until the queue is empty. A case's result depends only
//! on its own lane, never on the lane type's width, the thread count or its
//! neighbours.

use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};

use crate::engine::oscillator::Oscillator;
use crate::engine::record::CaseRecord;
pub use crate::engine::settings::{Chain, Coarse, Method, Periods, Settings};
use crate::engine::state::{WITH_TANGENTS, WITHOUT_TANGENTS};
use crate::engine::stepper::{Batch, with_pair};
use crate::lanes::{Mask, Real, Wide};

/// Run `chains` on `threads` threads (0: all cores) with the build's lane
/// width, handing every finished case to `sink` as it completes.
pub fn run<M: Oscillator>(
    model: &M,
    settings: &Settings,
    chains: &[Chain<M::Params>],
    threads: usize,
    sink: &(dyn Fn(CaseRecord<M::Params>) + Sync),
) {
    run_with::<Wide, M>(model, settings, chains, threads, sink)
}

/// [`run`] with an explicit lane type (`f64` for the scalar path).
pub fn run_with<R: Real, M: Oscillator>(
    model: &M,
    settings: &Settings,
    chains: &[Chain<M::Params>],
    threads: usize,
    sink: &(dyn Fn(CaseRecord<M::Params>) + Sync),
) {
    run_until::<R, M>(
        model,
        settings,
        chains,
        threads,
        sink,
        &AtomicBool::new(false),
    );
}

/// [`run_with`] that returns early, leaving chains unfinished, once `stop`
/// is set (checked every few thousand steps, so within milliseconds).
/// Returns false if it stopped early.
pub fn run_until<R: Real, M: Oscillator>(
    model: &M,
    settings: &Settings,
    chains: &[Chain<M::Params>],
    threads: usize,
    sink: &(dyn Fn(CaseRecord<M::Params>) + Sync),
    stop: &AtomicBool,
) -> bool {
    let next = AtomicUsize::new(0);
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .expect("a rayon pool of the requested size");
    let workers = pool.current_num_threads().min(chains.len()).max(1);
    // Two batches per worker. The first batches take the chains first, one
    // worker's share each, so that a few chains (a sweep of one line has
    // two) are spread over the workers; the second batches start with what
    // the first leave beyond a refill of every first batch (`reserve`), and
    // otherwise wait idle (a batch without active lanes never steps, so
    // never takes a chain). The batches take their first chains here, in
    // that order, before any worker runs: taken by the workers themselves,
    // the one that started first could hold two batches of chains while
    // the other held one and nothing to refill it from (a 2.6 s tail of an
    // 8 s default scan on 2 threads).
    let n = chains.len();
    let reserve = workers * R::LANES;
    let fill = (
        n.div_ceil(workers).min(R::LANES),
        n.saturating_sub(workers * R::LANES)
            .div_ceil(workers)
            .min(R::LANES),
    );
    macro_rules! run {
        ($n:expr) => {{
            let new = || Batch::<R, M, { $n }>::new(model, settings, chains, &next, sink);
            let mut pairs: Vec<_> = (0..workers)
                .map(|_| (new(), Batch { reserve, ..new() }))
                .collect();
            pairs.iter_mut().for_each(|(a, _)| a.start(fill.0));
            pairs.iter_mut().for_each(|(_, b)| b.start(fill.1));
            pool.scope(|s| {
                for (a, b) in pairs {
                    s.spawn(move |_| Batch::run_pair(a, b, stop));
                }
            });
        }};
    }
    if settings.lyapunov {
        run!(WITH_TANGENTS)
    } else {
        run!(WITHOUT_TANGENTS)
    }
    !stop.load(Ordering::Relaxed)
}

/// Run and collect the records in (chain, index) order.
pub fn collect<R: Real, M: Oscillator>(
    model: &M,
    settings: &Settings,
    chains: &[Chain<M::Params>],
    threads: usize,
) -> Vec<CaseRecord<M::Params>> {
    let out = std::sync::Mutex::new(Vec::new());
    run_with::<R, M>(model, settings, chains, threads, &|r| {
        out.lock()
            .expect("no panics while holding the lock")
            .push(r)
    });
    let mut v = out.into_inner().expect("no panics while holding the lock");
    v.sort_by_key(|r| (r.chain, r.index));
    v
}

/// For `benches/kernel.rs`: one batch of `R::LANES` lanes over `chains`
/// (one chain a lane, the rest idle), stepped `warm` times, then `steps`
/// times between two calls of `clock`, with the run's stepper (plain or
/// crossing-aware, as `settings` and the model say) or, with `pair`, two
/// such batches stepped alternately as [`run`] does. Returns the clock's
/// difference and the attempted lane-steps timed.
#[doc(hidden)]
pub fn bench_steps<R: Real, M: Oscillator>(
    model: &M,
    settings: &Settings,
    chains: &[Chain<M::Params>],
    (warm, steps): (u64, u64),
    pair: bool,
    clock: &dyn Fn() -> f64,
) -> (f64, u64) {
    if settings.lyapunov {
        bench_n::<R, M, WITH_TANGENTS>(model, settings, chains, (warm, steps), pair, clock)
    } else {
        bench_n::<R, M, WITHOUT_TANGENTS>(model, settings, chains, (warm, steps), pair, clock)
    }
}

fn bench_n<R: Real, M: Oscillator, const N: usize>(
    model: &M,
    settings: &Settings,
    chains: &[Chain<M::Params>],
    (warm, steps): (u64, u64),
    pair: bool,
    clock: &dyn Fn() -> f64,
) -> (f64, u64) {
    let next = AtomicUsize::new(0);
    let sink = |_: CaseRecord<M::Params>| {};
    let mut a = Batch::<R, M, N>::new(model, settings, chains, &next, &sink);
    let mut b = Batch::<R, M, N>::new(model, settings, chains, &next, &sink);
    a.start(R::LANES);
    b.start(if pair { R::LANES } else { 0 });
    // One loop per stepper and pairing, as in `Batch::run_pair`.
    macro_rules! timed {
        ($step:ident, $pair:ty) => {{
            let mut go = |n: u64| {
                let mut lanes = 0;
                for _ in 0..n {
                    lanes += u64::from(a.active.bits().count_ones());
                    a.$step::<false, $pair>();
                    if pair {
                        lanes += u64::from(b.active.bits().count_ones());
                        b.$step::<false, $pair>();
                    }
                }
                lanes
            };
            go(warm);
            let t0 = clock();
            let lanes = go(steps);
            (clock() - t0, lanes)
        }};
    }
    with_pair!(a.cross, settings.method, timed)
}
