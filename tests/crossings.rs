//! Crossing-aware DP5 (`Settings::crossings`) against plain DP5: the same
//! steady states, the same invariants, fewer right-hand-side evaluations.

use gearscan::engine::batch::{Coarse, Settings};
use gearscan::engine::record::{Class, Status};
use gearscan::lanes::{Wide, Wide4, Wide8};
use gearscan::models::gear::{Form, Params, Ste};

use crate::common::{
    Record, assert_all_bitwise, assert_close, params, run, run_rel, settings, settings_tol, single,
};

/// Starts on attractors (see tests/data/points.json): P05 (paper, ω = 0.8),
/// P11 (chaotic paper-light, ω = 0.97), P14/P15 (coexisting, paper-light
/// at ω = 0.78), P21 (parabolic STE, ω = 0.6).
const P05_START: (f64, f64) = (15.89336647415233, -0.6764445119340937);
const P11_START: (f64, f64) = (0.23024124624396342, 0.26900613551285485);
const P14_START: (f64, f64) = (4.636967379971049, 1.4554364852539672);
const P15_START: (f64, f64) = (-0.42387742013079865, 0.30587175083193024);
const P21_START: (f64, f64) = (7.74898469456857, 0.8012905486962826);

// Both with the whole transient at the tolerance: a coarse early transient
// leaves each integrator its own small offset of the tangents' direction,
// which on orbits with λ₁ ≈ λ₂ moves 20-period exponents by ~1e-6.
fn crossing(s: Settings) -> Settings {
    Settings {
        crossings: true,
        coarse: Coarse::Off,
        ..s
    }
}

fn plain(s: Settings) -> Settings {
    Settings {
        crossings: false,
        coarse: Coarse::Off,
        ..s
    }
}

/// Periodic cases from no impact to double-sided rattle.
fn periodic() -> Vec<gearscan::engine::batch::Chain<Params>> {
    let paper = |w| params("paper", &[("omega", w)]);
    let light = |w| params("paper-light", &[("omega", w)]);
    vec![
        single(0, paper(0.3), None),
        single(1, paper(0.5), None),
        single(2, paper(0.78), None),
        single(3, paper(0.8), Some(P05_START)),
        single(4, paper(0.9), None),
        single(5, light(0.6), None),
        single(6, light(0.78), Some(P14_START)),
        single(7, light(0.78), Some(P15_START)),
    ]
}

#[test]
fn crossing_aware_and_plain_agree_on_periodic_cases() {
    // Both at 1e-10: what is left is integration error of either.
    let s = settings_tol(60, 20, 1e-10);
    let chains = periodic();
    let plain = run_rel::<Wide>(&plain(s.clone()), &chains, 1);
    let cross = run_rel::<Wide>(&crossing(s), &chains, 1);
    let mut worst = 0.0f64;
    for (a, b) in plain.iter().zip(&cross) {
        assert_eq!(a.status, Status::Ok, "ω = {}", a.params.omega);
        assert_eq!(a.class, Class::Periodic, "ω = {}", a.params.omega);
        worst = worst.max(assert_close(a, b, 1e-7, 1e-6, "plain vs crossing-aware"));
    }
    eprintln!("plain vs crossing-aware: largest difference {worst:.1e} of max(1, |x|)");
}

#[test]
fn crossing_aware_forms_and_ste_shapes_agree_with_plain() {
    // The absolute form (x = y − e), and the parabolic STE with its velocity
    // jump at τ = T/2 (relative form), which turns lanes round on the edge.
    let s = settings_tol(10, 10, 1e-10);
    let cases = [
        (
            Form::Absolute,
            Ste::Sine,
            params("paper", &[("omega", 0.8)]),
            Some(P05_START),
        ),
        (
            Form::Relative,
            Ste::Parabolic,
            params("paper", &[("omega", 0.6), ("a", 10.0)]),
            Some(P21_START),
        ),
        (
            Form::Absolute,
            Ste::Parabolic,
            params("paper", &[("omega", 0.6), ("a", 10.0)]),
            Some(P21_START),
        ),
    ];
    for (form, ste, p, start) in cases {
        let chains = [single(0, p, start)];
        let a = &run::<Wide>(form, ste, &plain(s.clone()), &chains, 1)[0];
        let b = &run::<Wide>(form, ste, &crossing(s.clone()), &chains, 1)[0];
        assert_eq!(a.status, Status::Ok, "{form} {ste}");
        assert!(b.retaken > 0, "{form} {ste}: the case crosses the edge");
        assert_close(a, b, 1e-6, 1e-5, &format!("{form} {ste}"));
    }
}

#[test]
fn lyapunov_sum_holds_with_crossings() {
    // Identity saltation: the tangents cross the edge unchanged, and the
    // exponents still sum to −mean(D) = −0.10500525.
    let cases = [
        ("periodic", params("paper", &[("omega", 0.55)]), None),
        (
            "chaotic",
            params("paper-light", &[("omega", 0.97)]),
            Some(P11_START),
        ),
    ];
    let s = crossing(settings(20, 100));
    for (what, p, start) in cases {
        let r = &run_rel::<Wide>(&s, &[single(0, p, start)], 1)[0];
        assert_eq!(r.status, Status::Ok, "{what}");
        let class = if what == "chaotic" {
            Class::Chaotic
        } else {
            Class::Periodic
        };
        assert_eq!(r.class, class, "{what}: λ₁ = {}", r.lyap_1);
        let sum = r.lyap_1 + r.lyap_2;
        assert!((sum + 0.10500525).abs() < 1e-6, "{what}: λ₁ + λ₂ = {sum}");
        assert!(r.retaken > 0, "{what}: crossings were located");
    }
}

#[test]
fn crossing_aware_needs_fewer_evaluations_for_an_impacting_case() {
    // Paper preset at ω = 0.78: two edge crossings per period.
    let chains = [single(0, params("paper", &[("omega", 0.78)]), None)];
    let s = settings_tol(20, 20, 1e-8);
    let plain = &run_rel::<Wide>(&self::plain(s.clone()), &chains, 1)[0];
    let cross = &run_rel::<Wide>(&crossing(s), &chains, 1)[0];
    assert!(plain.impacts_per_period > 0.0);
    assert_eq!(plain.retaken, 0, "plain DP5 never retakes");
    // Six stages a step, and a fresh derivative at the start and after each
    // of the 40 periods' renormalisation of the tangents but the last.
    assert_eq!(plain.evals, 6 * (plain.steps + plain.rejected) + 40);
    assert!(
        (cross.evals as f64) < 0.7 * plain.evals as f64,
        "crossing-aware {} vs plain {} evaluations",
        cross.evals,
        plain.evals
    );
    eprintln!(
        "ω = 0.78 at 1e-8: plain {} evaluations ({} rejected), crossing-aware {} ({} rejected, {} retaken)",
        plain.evals, plain.rejected, cross.evals, cross.rejected, cross.retaken
    );
}

/// Cases for the bitwise checks: a chaotic one (which turns any leak into an
/// O(1) difference), impacting ones, a chain.
fn mix() -> Vec<gearscan::engine::batch::Chain<Params>> {
    let paper = |w| params("paper", &[("omega", w)]);
    let light = |w| params("paper-light", &[("omega", w)]);
    vec![
        single(0, light(0.97), Some(P11_START)),
        single(1, paper(0.55), None),
        single(2, light(0.78), Some(P15_START)),
        gearscan::engine::batch::Chain {
            id: 3,
            points: vec![paper(0.8), paper(0.82), paper(0.84)],
            start: None,
        },
        single(4, light(0.6), None),
        single(5, paper(0.3), None),
        single(6, light(0.85), None),
    ]
}

#[test]
fn with_crossings_a_case_does_not_depend_on_its_lane_neighbours_width_or_threads() {
    let s = crossing(settings(10, 100));
    let cases = mix();
    let alone: Vec<Record> = cases
        .iter()
        .flat_map(|c| run_rel::<Wide8>(&s, std::slice::from_ref(c), 1))
        .collect();
    assert_eq!(alone[0].class, Class::Chaotic, "case 0 is the chaotic one");
    let mut rev = cases.clone();
    rev.reverse();
    // Fillers between the cases: other neighbours in every lane.
    let mut mixed = Vec::new();
    for (k, c) in cases.iter().enumerate() {
        mixed.push(c.clone());
        let w = 0.41 + 0.053 * k as f64;
        mixed.push(single(
            100 + k as u64,
            params("paper", &[("omega", w)]),
            None,
        ));
    }
    let own = |mut v: Vec<Record>| {
        v.retain(|r| r.chain < 100);
        v.sort_by_key(|r| (r.chain, r.index));
        v
    };
    for (what, recs) in [
        ("together, Wide8", run_rel::<Wide8>(&s, &cases, 1)),
        (
            "together, Wide4, 2 threads",
            run_rel::<Wide4>(&s, &cases, 2),
        ),
        ("reversed, Wide8", run_rel::<Wide8>(&s, &rev, 1)),
        ("among fillers, Wide8", run_rel::<Wide8>(&s, &mixed, 1)),
        ("among fillers, Wide4", run_rel::<Wide4>(&s, &mixed, 1)),
    ] {
        assert_all_bitwise(&alone, &own(recs), what);
    }
}
