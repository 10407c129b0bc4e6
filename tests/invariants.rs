//! Properties of the lane engine: the vector path agrees with the scalar
//! oracle, and a case's record depends only on the case (not on its lane,
//! its neighbours, the lane width or the thread count).

use gearscan::engine::batch::{Chain, Settings};
use gearscan::engine::record::{Class, Status};
use gearscan::lanes::{Real, Wide, Wide4, Wide8};
use gearscan::models::gear::Params;
use proptest::prelude::*;
use proptest::test_runner::FileFailurePersistence;

use crate::common::{
    Record, assert_all_bitwise, assert_bitwise, assert_close, params, run_rel, settings, single,
};

/// P11's start on the chaotic attractor of paper-light at ω = 0.97.
const CHAOS_START: (f64, f64) = (0.23024124624396342, 0.26900613551285485);
/// P14 / P15: the two coexisting attractors of paper-light at ω = 0.78.
const P14_START: (f64, f64) = (4.636967379971049, 1.4554364852539672);
const P15_START: (f64, f64) = (-0.42387742013079865, 0.30587175083193024);

/// Non-chaotic cases: the paper preset across ω ∈ [0.1, 0.9] (period 1,
/// no impact to double-sided) and paper-light periodic points.
fn periodic_cases() -> Vec<Chain<Params>> {
    let mut v: Vec<_> = (1..=9)
        .map(|k| single(k, params("paper", &[("omega", 0.1 * k as f64)]), None))
        .collect();
    let light = |w| params("paper-light", &[("omega", w)]);
    v.push(single(10, light(0.6), None));
    v.push(single(11, light(0.78), Some(P14_START)));
    v.push(single(12, light(0.78), Some(P15_START)));
    v
}

/// Lanes vs scalar: the same observables within a stated tolerance.
///
/// The two paths are not bitwise equal by design: `wide`'s `sin_cos`, `ln`
/// and `exp` are polynomials (within a few ulp of `std`'s), and `ln`/`exp`
/// set the step-size factor, so an accept/reject decision near err ≈ 1 can
/// go the other way and the step sequences part (the step counts differ by
/// ~0.5 %). What is left is the difference of two integrations at rtol 1e-8
/// of an attracting orbit: measured ≈ 1e-9 of max(1, |x|) for x. The finite-
/// time exponents of these orbits nearly coincide (complex Floquet pair), so
/// how their sum splits between λ₁ and λ₂ is ill-conditioned: measured 3e-7,
/// while the sum agrees to ~1e-11. Hence 1e-6 for x (room for other CPUs and
/// still far below a lane mix-up, which shows at 1e-2 or worse), 1e-5 for
/// each exponent, 1e-8 for their sum.
#[test]
fn lanes_agree_with_the_scalar_path() {
    // λ₁ is as slow as −0.03 here: 100 periods settle every case.
    let s = settings(100, 20);
    let chains = periodic_cases();
    let scalar = run_rel::<f64>(&s, &chains, 1);
    let lanes = run_rel::<Wide>(&s, &chains, 1);
    assert_eq!(scalar.len(), chains.len());
    assert_eq!(lanes.len(), chains.len());
    let mut worst = 0.0f64;
    for (a, b) in scalar.iter().zip(&lanes) {
        assert_eq!(a.status, Status::Ok, "ω = {}", a.params.omega);
        let periodic = a.class == Class::Periodic;
        assert!(
            periodic,
            "ω = {}: the cases are meant periodic",
            a.params.omega
        );
        worst = worst.max(assert_close(a, b, 1e-6, 1e-5, "f64 vs lanes"));
    }
    eprintln!("lanes vs scalar: largest difference {worst:.1e} of max(1, |x|)");
}

/// A mix for the exact checks: impacts, no impacts, a long chaotic record
/// (which turns a rounding-level leak into an O(1) difference) and a chain.
fn mix() -> Vec<Chain<Params>> {
    let paper = |w| params("paper", &[("omega", w)]);
    let light = |w| params("paper-light", &[("omega", w)]);
    vec![
        single(0, light(0.97), Some(CHAOS_START)),
        single(1, paper(0.55), None),
        single(2, paper(0.3), None),
        single(3, light(0.78), Some(P15_START)),
        Chain {
            id: 4,
            points: vec![paper(0.8), paper(0.82), paper(0.84)],
            start: None,
        },
        single(5, light(0.6), None),
        single(6, paper(0.9), None),
        single(7, light(0.85), None),
        single(8, paper(0.1), None),
        single(9, light(0.7), None),
        single(10, paper(0.45), None),
    ]
}

/// Settings of the exact checks: 100 recorded periods so the chaotic case
/// has time to amplify any difference.
fn exact_settings() -> Settings {
    settings(10, 100)
}

/// Records of `chains`, each chain run alone.
fn alone<R: Real>(s: &Settings, chains: &[Chain<Params>]) -> Vec<Record> {
    chains
        .iter()
        .flat_map(|c| run_rel::<R>(s, std::slice::from_ref(c), 1))
        .collect()
}

/// Fillers: other cases to share batches with, ids from 100.
fn fillers(n: usize, w0: f64) -> Vec<Chain<Params>> {
    (0..n)
        .map(|k| {
            let w = w0 + 0.037 * k as f64;
            let preset = if k % 2 == 0 { "paper" } else { "paper-light" };
            single(100 + k as u64, params(preset, &[("omega", w)]), None)
        })
        .collect()
}

/// The records of ids `< 100`, sorted by (chain, index).
fn own(mut v: Vec<Record>) -> Vec<Record> {
    v.retain(|r| r.chain < 100);
    v.sort_by_key(|r| (r.chain, r.index));
    v
}

#[test]
fn a_case_does_not_depend_on_its_lane_neighbours_width_or_threads() {
    let s = exact_settings();
    let cases = mix();
    let reference = alone::<Wide8>(&s, &cases);
    assert_eq!(
        reference.len(),
        cases.iter().map(|c| c.points.len()).sum::<usize>()
    );
    assert_eq!(
        reference[0].class,
        Class::Chaotic,
        "case 0 is the chaotic one"
    );
    // The chaotic case gives these checks their teeth: a few ulp in its start
    // (1e-15; a single ulp of x0 can be rounded away in the first step's
    // sum) change its record by O(1) within the 110 periods.
    let nudged = (CHAOS_START.0 + 1e-15, CHAOS_START.1);
    let mut c0 = cases[0].clone();
    c0.start = Some(nudged);
    let r = &run_rel::<Wide8>(&s, &[c0], 1)[0];
    let d = (r.x_end - reference[0].x_end).abs() + (r.v_end - reference[0].v_end).abs();
    assert!(
        d > 1e-3,
        "1e-15 in x0 moved the chaotic end state by only {d:e}"
    );

    // All together, in order and reversed, on both widths and thread counts.
    let mut rev = cases.clone();
    rev.reverse();
    for (what, recs) in [
        ("together, Wide8, 1 thread", run_rel::<Wide8>(&s, &cases, 1)),
        ("together, Wide4, 1 thread", run_rel::<Wide4>(&s, &cases, 1)),
        (
            "together, Wide8, 2 threads",
            run_rel::<Wide8>(&s, &cases, 2),
        ),
        (
            "together, Wide4, 2 threads",
            run_rel::<Wide4>(&s, &cases, 2),
        ),
        ("reversed, Wide8, 1 thread", run_rel::<Wide8>(&s, &rev, 1)),
        ("reversed, Wide4, 2 threads", run_rel::<Wide4>(&s, &rev, 2)),
        ("alone, Wide4", alone::<Wide4>(&s, &cases)),
    ] {
        assert_all_bitwise(&reference, &own(recs), what);
    }

    // Different neighbours: interleaved with two different filler sets.
    for (k, fill) in [fillers(13, 0.25), fillers(7, 0.52)]
        .into_iter()
        .enumerate()
    {
        let mut mixed = Vec::new();
        let mut f = fill.into_iter();
        for c in cases.iter().rev() {
            mixed.push(c.clone());
            mixed.extend(f.next());
        }
        mixed.extend(f);
        for (what, recs) in [
            (
                "among fillers, Wide8, 1 thread",
                run_rel::<Wide8>(&s, &mixed, 1),
            ),
            (
                "among fillers, Wide4, 2 threads",
                run_rel::<Wide4>(&s, &mixed, 2),
            ),
        ] {
            assert_all_bitwise(&reference, &own(recs), &format!("{what} (set {k})"));
        }
    }
}

#[test]
fn padding_lanes_never_leak() {
    // Three chains in an eight-lane batch: five lanes idle from the start.
    let s = exact_settings();
    let three: Vec<_> = mix().into_iter().take(3).collect();
    let padded = run_rel::<Wide8>(&s, &three, 1);
    assert_eq!(
        padded.len(),
        3,
        "one record per case, none from padding lanes"
    );
    assert_eq!(
        padded.iter().map(|r| r.chain).collect::<Vec<_>>(),
        [0, 1, 2]
    );
    // The same three among thirteen others: two full batches.
    let mut full = three.clone();
    full.extend(fillers(13, 0.3));
    let together = run_rel::<Wide8>(&s, &full, 1);
    assert_eq!(together.len(), 16);
    assert_all_bitwise(&padded, &own(together), "3 alone vs 3 among 13");
    // And with one lane type narrower than the case count.
    assert_all_bitwise(&padded, &run_rel::<Wide4>(&s, &three, 1), "3 on Wide4");
}

#[test]
fn a_diverging_lane_does_not_disturb_its_neighbours() {
    let s = exact_settings();
    let diverging = single(50, params("paper", &[("omega", 1.9)]), None);
    let cases = mix();
    let reference = alone::<Wide8>(&s, &cases);
    // The diverging case first, so its lane is refilled from the queue.
    let mut batch = vec![diverging.clone()];
    batch.extend(cases.iter().cloned());
    batch.push(single(51, params("paper", &[("omega", 2.0)]), None));
    let recs = run_rel::<Wide8>(&s, &batch, 1);
    for id in [50, 51] {
        let d = recs
            .iter()
            .find(|r| r.chain == id)
            .expect("a record for the diverging case");
        assert_eq!(d.status, Status::Diverged, "ω = {}", d.params.omega);
    }
    let mut ok: Vec<_> = recs.into_iter().filter(|r| r.chain < 50).collect();
    ok.sort_by_key(|r| (r.chain, r.index));
    assert_all_bitwise(&reference, &ok, "next to diverging lanes");
}

/// ω of the permutation property.
const PROP_OMEGA: std::ops::Range<f64> = 0.2..0.95;
/// Number of cases: from under one batch to over two of `Wide`.
const PROP_CASES: std::ops::RangeInclusive<usize> = 2..=19;

proptest! {
    // Few cases: each integrates up to 19 cases twice. Failures are kept in
    // tests/proptest-regressions/ (cargo runs tests from the package root;
    // the default location needs a lib.rs beside the test source).
    #![proptest_config(ProptestConfig {
        failure_persistence: Some(Box::new(FileFailurePersistence::Direct(
            "tests/proptest-regressions/invariants.txt",
        ))),
        ..ProptestConfig::with_cases(8)
    })]

    /// Permuting the cases across lanes permutes the records, bit for bit.
    #[test]
    fn permuting_cases_permutes_records(
        (omegas, perm) in prop::collection::vec(PROP_OMEGA, PROP_CASES)
            .prop_flat_map(|w| {
                let idx: Vec<usize> = (0..w.len()).collect();
                (Just(w), Just(idx).prop_shuffle())
            }),
        light in any::<bool>(),
    ) {
        let s = settings(5, 10);
        let preset = if light { "paper-light" } else { "paper" };
        let chains: Vec<_> = omegas
            .iter()
            .enumerate()
            .map(|(k, &w)| single(k as u64, params(preset, &[("omega", w)]), None))
            .collect();
        let shuffled: Vec<_> = perm.iter().map(|&k| chains[k].clone()).collect();
        let a = run_rel::<Wide>(&s, &chains, 1);
        let b = run_rel::<Wide>(&s, &shuffled, 1);
        prop_assert_eq!(a.len(), chains.len());
        // Records come back sorted by chain id, which is the original index.
        assert_all_bitwise(&a, &b, "permuted");
    }
}

/// A chain of five cases on lane type `R`, and each case k > 0 run alone
/// from the end state of case k − 1.
///
/// Not bitwise: along a chain the lane keeps its step size (`run.rs`
/// `finish` hands `h` to the next case) while a case started alone begins at
/// h = 1e-3, so the two step sequences differ (by ~0.5 % in count) from the
/// first step on. Start state, transient and everything else are the same,
/// so what remains is the difference of two integrations of one orbit at
/// rtol 1e-8: measured ≤ 4e-9 of max(1, |x|) for x and 4e-7 for the
/// individual exponents. The check is 1e-7 and 1e-5; the first case of the
/// chain (no carried step) must match a lone run bit for bit.
fn check_chain<R: Real>() {
    let s = settings(60, 10);
    let points: Vec<_> = (0..5)
        .map(|k| params("paper", &[("omega", 0.5 + 0.025 * k as f64)]))
        .collect();
    let chain = Chain {
        id: 7,
        points: points.clone(),
        start: None,
    };
    let recs = run_rel::<R>(&s, &[chain], 1);
    assert_eq!(recs.len(), 5);
    for (k, r) in recs.iter().enumerate() {
        assert_eq!((r.chain, r.index as usize), (7, k));
        assert_eq!(r.params, points[k]);
        assert_eq!(r.status, Status::Ok);
        assert_eq!(r.class, Class::Periodic);
    }
    let first = run_rel::<R>(&s, &[single(7, points[0].clone(), None)], 1);
    assert_bitwise(&recs[0], &first[0], "the first case of the chain vs alone");
    let mut worst = 0.0f64;
    for k in 1..5 {
        let start = Some((recs[k - 1].x_end, recs[k - 1].v_end));
        let again = run_rel::<R>(&s, &[single(7, points[k].clone(), start)], 1);
        let what = format!("{} lanes: case {k} of the chain vs alone", R::LANES);
        worst = worst.max(assert_close(&recs[k], &again[0], 1e-7, 1e-5, &what));
    }
    eprintln!(
        "{} lanes: chain vs lone restarts differ by {worst:.1e} (carried h)",
        R::LANES
    );
}

#[test]
fn a_chain_continues_from_the_end_of_the_previous_case() {
    check_chain::<f64>();
    check_chain::<Wide>();
}
