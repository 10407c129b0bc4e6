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
    run_then::<R, M>(model, settings, chains, threads, sink, stop, &|| {})
}

/// [`run_until`] where each worker, once no chain is left for it, calls
/// `idle` before it ends (unless stopped): other work for a core that would
/// otherwise wait while the other workers finish their last chains, which
/// are serial. The run returns when every worker's `idle` has.
pub fn run_then<R: Real, M: Oscillator>(
    model: &M,
    settings: &Settings,
    chains: &[Chain<M::Params>],
    threads: usize,
    sink: &(dyn Fn(CaseRecord<M::Params>) + Sync),
    stop: &AtomicBool,
    idle: &(dyn Fn() + Sync),
) -> bool {
    let next = AtomicUsize::new(0);
    let pool = pool(threads);
    let workers = pool.current_num_threads().min(chains.len()).max(1);
    // Two batches per worker, started as [`fills`] says. They take their
    // first chains here, first batches before second ones, before any
    // worker runs: taken by the workers themselves, the one that started
    // first could hold two batches of chains while the other held one and
    // nothing to refill it from (a 2.6 s tail of an 8 s default scan on 2
    // threads).
    let reserve = workers * R::LANES;
    let fill = |i| fills(chains.len(), workers, R::LANES, i);
    macro_rules! run {
        ($n:expr) => {{
            let new = || Batch::<R, M, { $n }>::new(model, settings, chains, &next, sink);
            let mut pairs: Vec<_> = (0..workers)
                .map(|_| (new(), Batch { reserve, ..new() }))
                .collect();
            for (i, (a, _)) in pairs.iter_mut().enumerate() {
                a.start(fill(i).0);
            }
            for (i, (_, b)) in pairs.iter_mut().enumerate() {
                b.start(fill(i).1);
            }
            pool.scope(|s| {
                for (a, b) in pairs {
                    s.spawn(move |_| {
                        Batch::run_pair(a, b, stop);
                        if !stop.load(Ordering::Relaxed) {
                            idle();
                        }
                    });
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

/// A rayon pool of `threads` threads (0: one a core), for a run's workers.
pub fn pool(threads: usize) -> rayon::ThreadPool {
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .expect("a rayon pool of the requested size")
}

/// How many chains worker `i`'s first and second batch start with, of `n`
/// chains on `workers` workers of `lanes` lanes. The first batches take an
/// even share each, so that a few chains (a sweep of one line has two) are
/// spread over the workers. A second batch takes chains only while more
/// than a refill of every first batch is left (its `reserve`), so the
/// second batches share what is left beyond that: one taking all of it
/// would leave the others idle for good (a batch without active lanes
/// never steps, so never takes a chain).
fn fills(n: usize, workers: usize, lanes: usize, i: usize) -> (usize, usize) {
    let share = |k: usize| (k / workers + usize::from(i < k % workers)).min(lanes);
    (share(n), share(n.saturating_sub(2 * workers * lanes)))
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

#[cfg(test)]
mod tests {
    use super::fills;

    /// What each batch starts with when the batches take their chains in
    /// `run_until`'s order, a second batch only beyond the reserve.
    fn starts(n: usize, workers: usize, lanes: usize) -> (Vec<usize>, Vec<usize>) {
        let mut left = n;
        let mut take = |fill: usize, reserve: usize| {
            let k = fill.min(left.saturating_sub(reserve));
            left -= k;
            k
        };
        let first = (0..workers)
            .map(|i| take(fills(n, workers, lanes, i).0, 0))
            .collect();
        let second = (0..workers)
            .map(|i| take(fills(n, workers, lanes, i).1, workers * lanes))
            .collect();
        (first, second)
    }

    #[test]
    fn second_batches_share_what_is_left_beyond_the_reserve() {
        // 20 chains on 2 workers of 4 lanes: 8 in the first batches, 8 kept
        // to refill them, the other 4 shared by the second batches.
        assert_eq!(starts(20, 2, 4), (vec![4, 4], vec![2, 2]));
        assert_eq!(starts(16, 2, 4), (vec![4, 4], vec![0, 0]));
        assert_eq!(starts(40, 2, 4), (vec![4, 4], vec![4, 4]));
        assert_eq!(starts(3, 2, 4), (vec![2, 1], vec![0, 0]));
        assert_eq!(starts(10, 1, 4), (vec![4], vec![2]));
        assert_eq!(starts(28, 3, 4), (vec![4, 4, 4], vec![2, 1, 1]));
        for n in 0..100 {
            for w in 1..5 {
                let (a, b) = starts(n, w, 4);
                let spread = |v: &[usize]| v.iter().max().unwrap() - v.iter().min().unwrap();
                assert!(
                    spread(&a) <= 1 && spread(&b) <= 1,
                    "{n} on {w}: {a:?} {b:?}"
                );
                assert_eq!(a.iter().sum::<usize>(), n.min(4 * w));
                let beyond = n.saturating_sub(8 * w).min(4 * w);
                assert_eq!(b.iter().sum::<usize>(), beyond, "{n} on {w}: {b:?}");
            }
        }
    }
}
