//! Physics as tests: answers known without a reference implementation.

use std::f64::consts::SQRT_2;

use gearscan::engine::batch::{Method, Settings};
use gearscan::engine::record::{Class, Regime, Status};
use gearscan::lanes::Wide;
use gearscan::models::gear::{Form, Params, Ste};

use crate::common::{
    Record, linear, params, rel_err, run, run_rel, settings, settings_tol, single,
};

/// P03, P11 and P14 of `tests/data/points.json`: states on their attractors.
const P03_START: (f64, f64) = (7.090246675605657, 1.5138268839326707);
const P05_START: (f64, f64) = (15.89336647415233, -0.6764445119340937);
const P11_START: (f64, f64) = (0.23024124624396342, 0.26900613551285485);
const P14_START: (f64, f64) = (4.636967379971049, 1.4554364852539672);
const P21_START: (f64, f64) = (7.74898469456857, 0.8012905486962826);

#[test]
fn the_linear_case_has_its_exact_steady_response() {
    // x″ + D x′ + K (x − 1) = F − e″ with e = e_r1 cos ωt, D = 2ξ(1+η), K = 1,
    // F = f_p (1+η): x = 1 + F/K + Re(A e^{iωt}), A = e_r1 ω² / (K − ω² + iDω).
    for omega in [0.5, 1.0, 1.5] {
        let p = linear(omega);
        let d = 2.0 * p.xi * (1.0 + p.eta);
        let (k, f, e_r1) = (1.0, p.f_p * (1.0 + p.eta), p.e_r[0].amp);
        let (re, im) = (k - omega * omega, d * omega);
        let m2 = re * re + im * im;
        let (ar, ai) = (
            e_r1 * omega * omega * re / m2,
            -e_r1 * omega * omega * im / m2,
        );
        let amp = ar.hypot(ai);
        let c = 1.0 + f / k;
        assert!(c - amp > 1.0, "the teeth never separate");
        // Phase 0: x = c + Re A, x′ = −ω Im A.
        let (x0, v0) = (c + ar, -omega * ai);
        let s = settings_tol(0, 5, 1e-11);
        let r = &run_rel::<Wide>(&s, &[single(0, p, Some((x0, v0)))], 1)[0];
        let w = format!("ω = {omega}");
        assert_eq!(
            (r.status, r.period, r.regime),
            (Status::Ok, 1, Regime::NoImpact),
            "{w}"
        );
        assert_eq!(r.impacts_per_period, 0.0, "{w}");
        for (name, got, want) in [
            ("x_mean", r.x_mean, c),
            ("x_rms", r.x_rms, (c * c + 0.5 * amp * amp).sqrt()),
            ("x_std", r.x_std, amp / SQRT_2),
            ("x_min", r.x_min, c - amp),
            ("x_max", r.x_max, c + amp),
        ] {
            assert!(rel_err(got, want) < 1e-8, "{w}: {name} {got} vs {want}");
        }
        // The strobe samples on the scale of the oscillation.
        let scale = amp * omega.max(1.0);
        assert_eq!(r.strobe.len(), 5);
        for &(x, v) in &r.strobe {
            assert!((x - x0).abs() < 1e-8 * scale, "{w}: strobe x {x} vs {x0}");
            assert!((v - v0).abs() < 1e-8 * scale, "{w}: strobe x′ {v} vs {v0}");
        }
        // Both exponents of an underdamped LTI system have the sum −D.
        assert!(
            (r.lyap_1 + r.lyap_2 + d).abs() < 1e-9,
            "{w}: λ₁ + λ₂ = {}",
            r.lyap_1 + r.lyap_2
        );
    }
}

/// The observables that must agree between the two forms.
fn observables(r: &Record) -> Vec<(String, f64)> {
    let mut v: Vec<(String, f64)> = [
        ("x_mean", r.x_mean),
        ("x_rms", r.x_rms),
        ("x_std", r.x_std),
        ("x_min", r.x_min),
        ("x_max", r.x_max),
    ]
    .iter()
    .map(|&(n, x)| (n.to_string(), x))
    .collect();
    for (k, &(x, xd)) in r.strobe.iter().enumerate() {
        v.push((format!("strobe[{k}].x"), x));
        v.push((format!("strobe[{k}].v"), xd));
    }
    v
}

/// Relative and absolute form of one case: the same x(t) to ~1e-6 relative
/// (the scale of x) at rtol 1e-10.
fn forms_agree(ste: Ste, p: Params, start: Option<(f64, f64)>) {
    let s = settings_tol(10, 10, 1e-10);
    let chains = [single(0, p, start)];
    let rel = &run::<Wide>(Form::Relative, ste, &s, &chains, 1)[0];
    let abs = &run::<Wide>(Form::Absolute, ste, &s, &chains, 1)[0];
    let w = format!(
        "{ste} STE, ω = {}, f_p = {}",
        rel.params.omega, rel.params.f_p
    );
    assert_eq!(rel.status, Status::Ok, "{w}");
    assert_eq!(
        (rel.status, rel.regime, rel.period, rel.impacts_per_period),
        (abs.status, abs.regime, abs.period, abs.impacts_per_period),
        "{w}"
    );
    let scale = rel.x_max.abs().max(rel.x_min.abs()).max(1.0);
    let mut worst = 0.0f64;
    for ((name, a), (_, b)) in observables(rel).into_iter().zip(observables(abs)) {
        let d = (a - b).abs() / scale;
        worst = worst.max(d);
        assert!(
            d < 1e-6,
            "{w}: {name}: relative {a} vs absolute {b} ({d:.1e})"
        );
    }
    eprintln!("{w}: forms differ by {worst:.1e} of the scale of x");
}

#[test]
fn relative_and_absolute_forms_agree_for_the_sine_ste() {
    forms_agree(Ste::Sine, params("paper", &[("omega", 0.3)]), None);
    forms_agree(
        Ste::Sine,
        params("paper", &[("omega", 0.8)]),
        Some(P05_START),
    );
    let light = params("paper-light", &[("omega", 0.78)]);
    forms_agree(Ste::Sine, light, Some(P14_START));
}

#[test]
fn relative_and_absolute_forms_agree_for_the_parabolic_ste() {
    // The relative form needs the velocity jump at each mesh-cycle boundary.
    let p = params("paper", &[("omega", 0.6), ("a", 10.0)]);
    forms_agree(Ste::Parabolic, p, Some(P21_START));
}

/// −mean(D) = −2ξ·mean(Λ) with mean(λ²) = 1 + Σ_j a_j²/2, from the parameters.
fn minus_mean_damping(p: &Params) -> f64 {
    let msq = |h: &[gearscan::models::gear::Harmonic]| {
        1.0 + h.iter().map(|h| 0.5 * h.amp * h.amp).sum::<f64>()
    };
    -2.0 * p.xi * (msq(&p.lambda_p) + p.eta * msq(&p.lambda_g))
}

#[test]
fn lyapunov_exponents_sum_to_minus_the_mean_damping() {
    let light = |w| params("paper-light", &[("omega", w)]);
    let harm2 = |mut p: Params| {
        p.set("lambda_pa2", 0.05).unwrap();
        p.set("phi_p2", 0.7).unwrap();
        p.set("lambda_ga2", 0.03).unwrap();
        p
    };
    let cases = [
        (
            "periodic",
            params("paper", &[("omega", 0.55)]),
            Some(P03_START),
        ),
        ("chaotic", light(0.97), Some(P11_START)),
        (
            "periodic, 2nd harmonic",
            harm2(params("paper", &[("omega", 0.55)])),
            Some(P03_START),
        ),
        ("chaotic, 2nd harmonic", harm2(light(0.97)), Some(P11_START)),
    ];
    let default = minus_mean_damping(&Params::paper());
    assert!((default + 0.10500525).abs() < 1e-12, "MODEL.md's −mean(D)");
    let s = settings(20, 100);
    for (what, p, start) in cases {
        let want = minus_mean_damping(&p);
        let r = &run_rel::<Wide>(&s, &[single(0, p.clone(), start)], 1)[0];
        assert_eq!(r.status, Status::Ok, "{what}");
        if what.starts_with("chaotic") {
            assert_eq!(r.class, Class::Chaotic, "{what}: λ₁ = {}", r.lyap_1);
        } else {
            assert_eq!(r.class, Class::Periodic, "{what}");
        }
        if what.ends_with("harmonic") {
            // By 9.5e-5: far more than the 1e-6 the sum is checked to.
            assert!(
                (want - default).abs() > 5e-5,
                "the 2nd harmonic changes mean(D)"
            );
        }
        let sum = r.lyap_1 + r.lyap_2;
        assert!(
            (sum - want).abs() < 1e-6,
            "{what}: λ₁ + λ₂ = {sum} vs {want}"
        );
        assert!(
            (r.lyap_sum_residual - (sum - want)).abs() < 1e-12,
            "{what}: residual"
        );
    }
}

/// The smooth case of the order checks: paper preset at ω = 0.3, where the
/// teeth never separate (no dead-zone kink in the solution).
fn smooth() -> Params {
    params("paper", &[("omega", 0.3)])
}

/// One run of the smooth case from rest over four periods.
fn smooth_run(method: Method) -> Record {
    let s = Settings {
        method,
        ..settings(0, 4)
    };
    let r = run_rel::<Wide>(&s, &[single(0, smooth(), None)], 1).remove(0);
    assert_eq!(
        (r.status, r.regime),
        (Status::Ok, Regime::NoImpact),
        "smooth case"
    );
    r
}

fn dp5(tol: f64) -> Method {
    Method::Dp54 {
        rtol: tol,
        atol: tol,
    }
}

#[test]
fn rk4_converges_with_order_four() {
    let exact = smooth_run(dp5(1e-13));
    let rk4 = |n| {
        smooth_run(Method::Rk4 {
            steps_per_period: n,
        })
    };
    // 512 and 1024 steps per period: asymptotic, errors ≫ the reference's 1e-12.
    let (a, b) = (rk4(512), rk4(1024));
    assert_eq!(
        (a.steps, b.steps),
        (4 * 512, 4 * 1024),
        "fixed steps, none rejected"
    );
    for (name, ea, eb) in [
        ("x_rms", a.x_rms - exact.x_rms, b.x_rms - exact.x_rms),
        ("x_end", a.x_end - exact.x_end, b.x_end - exact.x_end),
    ] {
        let order = (ea / eb).abs().log2();
        assert!(
            (order - 4.0).abs() < 0.3,
            "{name}: errors {ea:e}, {eb:e}: order {order}"
        );
    }
}

#[test]
fn dp5_error_shrinks_with_the_tolerance() {
    let exact = smooth_run(dp5(1e-13));
    let errs: Vec<f64> = [1e-6, 1e-8, 1e-10]
        .iter()
        .map(|&t| (smooth_run(dp5(t)).x_rms - exact.x_rms).abs())
        .collect();
    // Tolerance proportionality makes each step of 100× in rtol worth about
    // 100× in error; ask for monotone and at least 20×.
    for w in errs.windows(2) {
        assert!(
            w[1] * 20.0 < w[0],
            "x_rms errors at rtol 1e-6, 1e-8, 1e-10: {errs:?}"
        );
    }
}

fn vern7(tol: f64) -> Method {
    Method::Vern7 {
        rtol: tol,
        atol: tol,
    }
}

#[test]
fn vern7_is_more_accurate_than_dp5_for_fewer_evaluations() {
    let exact = smooth_run(dp5(1e-13));
    let mut last = f64::INFINITY;
    for t in [1e-6, 1e-8, 1e-10] {
        let (v, d) = (smooth_run(vern7(t)), smooth_run(dp5(t)));
        let (ev, ed) = ((v.x_rms - exact.x_rms).abs(), (d.x_rms - exact.x_rms).abs());
        assert!(
            ev <= ed.max(1e-14),
            "rtol {t}: x_rms error {ev:e} (Verner), {ed:e} (DP5)"
        );
        assert!(
            v.evals < d.evals,
            "rtol {t}: {} vs {} evaluations",
            v.evals,
            d.evals
        );
        assert!(
            ev * 20.0 < last || ev < 1e-13,
            "rtol {t}: error {ev:e} after {last:e}"
        );
        last = ev;
    }
}

/// Impacting periodic cases (double-sided at ω = 0.78, single-sided at 0.6):
/// against DP5 at 1e-12, Verner 7(6) at the default tolerance is within
/// 1e-7 in every observable and no worse than DP5 at the same tolerance
/// (the extremes of x included: refined on its own steps, where the quintic
/// interpolant alone is off by up to ~1e-6 at its step sizes).
#[test]
fn vern7_matches_a_tight_dp5_run_on_impacting_cases() {
    for omega in [0.6, 0.78] {
        let p = params("paper", &[("omega", omega)]);
        let run = |method| {
            let s = Settings {
                method,
                ..settings(100, 50)
            };
            run_rel::<Wide>(&s, &[single(0, p.clone(), None)], 1).remove(0)
        };
        let (r, v, d) = (run(dp5(1e-12)), run(vern7(1e-8)), run(dp5(1e-8)));
        assert_eq!((v.status, v.period), (r.status, r.period), "ω = {omega}");
        assert!(
            r.period > 0 && r.impacts_per_period > 0.0,
            "ω = {omega}: {r:?}"
        );
        let obs = |x: &Record| {
            [
                ("x_rms", x.x_rms),
                ("x_min", x.x_min),
                ("x_max", x.x_max),
                ("x_end", x.x_end),
                ("v_end", x.v_end),
                ("lyap_1", x.lyap_1),
                ("lyap_2", x.lyap_2),
            ]
        };
        for ((name, b), ((_, a), (_, c))) in
            obs(&r).into_iter().zip(obs(&v).into_iter().zip(obs(&d)))
        {
            let (ev, ed) = ((a - b).abs(), (c - b).abs());
            assert!(
                ev <= 1e-7 * (1.0 + b.abs()) && ev <= ed.max(1e-9),
                "ω = {omega}: {name}: Verner {a} (error {ev:.1e}), DP5 {c} ({ed:.1e}), reference {b}"
            );
        }
    }
}

/// Verner's first step after a crossing and after the strobe landing is the
/// one that worked there last period (`Batch::recall`). On periodic
/// impacting orbits, where both recur every period, few of its trial steps
/// are rejected: 0.07–6.4 % here. With the memory off, the step after a
/// crossing was rejected about half the time: 5.3 % at ω = 0.6, 13 % at 0.78.
#[test]
fn vern7_rarely_rejects_on_periodic_impacting_orbits() {
    for omega in [0.6, 0.78, 0.8, 0.9] {
        let p = params("paper", &[("omega", omega)]);
        let s = Settings {
            method: vern7(1e-8),
            ..settings(100, 100)
        };
        let r = run_rel::<Wide>(&s, &[single(0, p, None)], 1).remove(0);
        assert!(
            r.period > 0 && r.impacts_per_period > 0.0 && r.retaken > 0,
            "ω = {omega}: {r:?}"
        );
        let share = r.rejected as f64 / (r.steps + r.rejected) as f64;
        assert!(
            share < 0.08,
            "ω = {omega}: {} of {} trial steps rejected",
            r.rejected,
            r.steps + r.rejected
        );
    }
}

#[test]
fn a_case_in_the_unstable_band_is_reported_diverged() {
    // ω = 1.9 lies in the parametrically unstable band [1.77, 2.20] of the
    // always-in-contact system: the solution grows without bound.
    let s = settings(0, 10_000);
    let r = &run_rel::<Wide>(
        &s,
        &[single(0, params("paper", &[("omega", 1.9)]), None)],
        1,
    )[0];
    assert_eq!(r.status, Status::Diverged, "{r:?}");
    assert_eq!(
        (r.regime, r.class, r.period),
        (Regime::Unbounded, Class::Unbounded, 0)
    );
    for (name, x) in [
        ("x_mean", r.x_mean),
        ("x_rms", r.x_rms),
        ("x_std", r.x_std),
        ("x_min", r.x_min),
        ("x_max", r.x_max),
        ("impacts_per_period", r.impacts_per_period),
        ("lyap_1", r.lyap_1),
        ("lyap_2", r.lyap_2),
        ("x_end", r.x_end),
        ("v_end", r.v_end),
    ] {
        assert!(x.is_nan(), "{name} = {x}");
    }
    assert!(r.strobe.is_empty());
    // Stopped when |x| passed the limit, long before the record window ended.
    assert!(r.record < 1000, "{} periods before stopping", r.record);
    assert!(
        r.steps + r.rejected < 100_000,
        "{} steps",
        r.steps + r.rejected
    );
}

/// A case still contracting at the end of its record takes that record as
/// more transient and records again (`extend`): paper-light at ω = 0.8 and
/// 0.9 is unconverged after 20 + 64 periods and periodic (8 and 3) one
/// record later; without extended records it stays unconverged and says
/// why. Cases that settle are left exactly as they were.
#[test]
fn unconverged_cases_extend_their_record_and_say_why_they_stay_so() {
    use gearscan::engine::record::{Class, Reason};
    let chains: Vec<_> = [0.8, 0.9, 0.5]
        .iter()
        .enumerate()
        .map(|(i, &w)| {
            crate::common::single(
                i as u64,
                crate::common::params("paper-light", &[("omega", w)]),
                None,
            )
        })
        .collect();
    let fixed = crate::common::settings(20, 64);
    let extended = Settings {
        extend: 4,
        ..fixed.clone()
    };
    let a = crate::common::run_rel::<gearscan::lanes::Wide>(&fixed, &chains, 1);
    let b = crate::common::run_rel::<gearscan::lanes::Wide>(&extended, &chains, 1);
    for (r, period) in a[..2].iter().zip([8, 3]) {
        assert_eq!(r.class, Class::Unconverged, "{r:?}");
        assert_eq!(r.reason, Some(Reason::Contracting));
        let e = &b[r.chain as usize];
        assert_eq!(
            (e.class, e.period, e.reason),
            (Class::Periodic, period, None)
        );
        assert_eq!(
            (e.transient, e.record),
            (84, 64),
            "one record more, as transient"
        );
    }
    assert_eq!(
        crate::common::fingerprint(&a[2]),
        crate::common::fingerprint(&b[2])
    );
    assert_eq!(a[2].reason, None);
}

/// Verner's steps are bounded by the record's quadratures, not by h ≤ 1:
/// x² oscillates at twice x's frequency, so without their error control a
/// single-sided impacting case (ω ≈ 1, where T/4 > 1) loses x_rms digits
/// the strobe state keeps (20× at rtol 1e-5 when it was tried).
#[test]
fn vern7_x_rms_follows_the_tolerance_with_long_steps() {
    let p = params("paper", &[("omega", 1.0048), ("f_p", 0.5)]);
    let run = |method| {
        let s = Settings {
            method,
            lyapunov: false,
            ..settings(200, 50)
        };
        run_rel::<Wide>(&s, &[single(0, p.clone(), None)], 1).remove(0)
    };
    let exact = run(dp5(1e-12));
    assert_eq!(exact.regime, Regime::SingleSided, "the impacting case");
    let v = run(vern7(1e-5));
    let e = rel_err(v.x_rms, exact.x_rms);
    assert!(e < 2e-6, "x_rms error {e:e} at rtol 1e-5");
}

/// The coarse transient (`Settings::coarse`) changes what it should and
/// nothing else: on periodic cases the record agrees with a run whose whole
/// transient is at rtol to far better than the tolerance of the coarse part,
/// with at least a fifth fewer steps; a transient no longer than the settle
/// periods runs at rtol throughout, bit for bit.
#[test]
fn a_coarse_transient_keeps_the_record_and_saves_steps() {
    use gearscan::engine::batch::Coarse;
    let chains: Vec<_> = [0.3, 0.55, 0.8, 1.1, 1.4, 1.8]
        .iter()
        .enumerate()
        .map(|(i, &omega)| single(i as u64, params("paper", &[("omega", omega)]), None))
        .collect();
    let at = |coarse, transient| Settings {
        method: Method::Vern7 {
            rtol: 1e-8,
            atol: 1e-8,
        },
        lyapunov: false,
        coarse,
        ..settings(transient, 50)
    };
    let full = run_rel::<Wide>(&at(Coarse::Off, 200), &chains, 1);
    let coarse = run_rel::<Wide>(&at(Coarse::Auto, 200), &chains, 1);
    let mut periodic = 0;
    for (a, b) in full.iter().zip(&coarse) {
        if a.class == Class::Periodic {
            periodic += 1;
            let w = format!("ω = {}", a.params.omega);
            assert_eq!(
                (a.class, a.period, a.regime),
                (b.class, b.period, b.regime),
                "{w}"
            );
            let scale = a.x_max.abs().max(a.x_min.abs()).max(1.0);
            let mut pairs = vec![(a.x_rms, b.x_rms), (a.x_end, b.x_end), (a.v_end, b.v_end)];
            pairs.extend(
                a.strobe
                    .iter()
                    .zip(&b.strobe)
                    .flat_map(|(p, q)| [(p.0, q.0), (p.1, q.1)]),
            );
            for (x, y) in pairs {
                assert!((x - y).abs() <= 1e-7 * scale, "{w}: {x} vs {y}");
            }
        }
    }
    assert!(periodic >= 4, "{periodic} periodic cases");
    let steps = |r: &[Record]| r.iter().map(|c| c.steps).sum::<u64>() as f64;
    let (sf, sc) = (steps(&full), steps(&coarse));
    assert!(sc < 0.8 * sf, "steps {sc} coarse vs {sf} full");
    // Transient = settle: the early part is empty.
    let short = Settings {
        settle: 60,
        ..at(Coarse::Auto, 60)
    };
    let off = Settings {
        settle: 60,
        ..at(Coarse::Off, 60)
    };
    crate::common::assert_all_bitwise(
        &run_rel::<Wide>(&short, &chains, 1),
        &run_rel::<Wide>(&off, &chains, 1),
        "transient within the settle periods",
    );
}
