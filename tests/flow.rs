//! `gearscan::engine::flow`: lanes against the scalar oracle, observed orders and
//! exact solutions, the pendulum's attractors, independence of thread count
//! and batch position, and the `ensemble` command.

use gearscan::engine::flow::{Case, Flow, FlowEnd, FlowMethod, integrate};
use gearscan::engine::record::Status;
use gearscan::lanes::{Real, Wide4, Wide8};
use gearscan::models::pendulum::{Pendulum, PendulumParams};
use gearscan::models::protocols::{self as protocol, Attractor};

fn bits<const N: usize>(o: &[FlowEnd<N>]) -> Vec<([u64; N], u64, u64, Status)> {
    o.iter()
        .map(|o| (o.y.map(f64::to_bits), o.steps, o.rejects, o.status))
        .collect()
}

const RK4_1000: FlowMethod = FlowMethod::Rk4 { steps: 1000 };

#[test]
fn lorenz_lanes_match_the_scalar_path_bitwise() {
    // 77 cases: not a multiple of any block, so padded lanes are exercised.
    let cases = protocol::lorenz_cases(77);
    let flow = protocol::LORENZ;
    let span = protocol::LORENZ_SPAN;
    let scalar = integrate::<f64, _, 3>(&flow, &cases, span, RK4_1000, 1);
    assert_eq!(
        bits(&scalar),
        bits(&integrate::<Wide4, _, 3>(&flow, &cases, span, RK4_1000, 1))
    );
    assert_eq!(
        bits(&scalar),
        bits(&integrate::<Wide8, _, 3>(&flow, &cases, span, RK4_1000, 2))
    );
    let dp5 = FlowMethod::Dp5Fixed { steps: 1000 };
    assert_eq!(
        bits(&integrate::<f64, _, 3>(&flow, &cases, span, dp5, 1)),
        bits(&integrate::<Wide8, _, 3>(&flow, &cases, span, dp5, 2))
    );
    assert!(
        scalar
            .iter()
            .all(|o| o.status == Status::Ok && o.steps == 1000)
    );
}

/// One classic RK4 trajectory written out by hand, for ρ = 28.
#[test]
fn lorenz_matches_a_hand_written_rk4() {
    let (s, b, r) = (10.0, protocol::LORENZ.beta, 28.0);
    let f = |u: [f64; 3]| {
        [
            s * (u[1] - u[0]),
            u[0] * (r - u[2]) - u[1],
            u[0] * u[1] - b * u[2],
        ]
    };
    let h = 1e-3;
    let mut u = [1.0, 0.0, 0.0];
    let add =
        |u: [f64; 3], k: [f64; 3], c: f64| [u[0] + c * k[0], u[1] + c * k[1], u[2] + c * k[2]];
    for _ in 0..1000 {
        let k1 = f(u);
        let k2 = f(add(u, k1, h / 2.0));
        let k3 = f(add(u, k2, h / 2.0));
        let k4 = f(add(u, k3, h));
        u = std::array::from_fn(|i| u[i] + h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]));
    }
    let cases = [Case {
        params: r,
        y0: [1.0, 0.0, 0.0],
    }];
    let o = integrate::<Wide8, _, 3>(&protocol::LORENZ, &cases, (0.0, 1.0), RK4_1000, 1);
    for (got, want) in o[0].y.iter().zip(u) {
        let rel = (got - want).abs() / want.abs();
        assert!(rel < 1e-12, "{got} vs {want}");
    }
}

/// y″ = −ω²y with ω per lane, as a first-order system.
struct Oscillator;

impl Flow<2> for Oscillator {
    type Params = f64;
    type Lanes<R: Real> = R;
    fn new_lanes<R: Real>(&self) -> R {
        R::splat(1.0)
    }
    fn load<R: Real>(&self, l: &mut R, i: usize, w: &f64) {
        *l = l.with_lane(i, *w);
    }
    fn rhs<R: Real>(&self, w: &R, _t: R, y: &[R; 2]) -> [R; 2] {
        [y[1], -(*w * *w) * y[0]]
    }
}

/// Largest global error at t = 2 over ω ∈ {0.5, 1, 1.5, 2}, from y = (1, 0).
fn oscillator_error<R: Real>(method: FlowMethod, t1: f64) -> f64 {
    let cases: Vec<_> = [0.5, 1.0, 1.5, 2.0]
        .map(|w| Case {
            params: w,
            y0: [1.0, 0.0],
        })
        .to_vec();
    let out = integrate::<R, _, 2>(&Oscillator, &cases, (0.0, t1), method, 1);
    cases
        .iter()
        .zip(&out)
        .map(|(c, o)| {
            let w = c.params;
            ((o.y[0] - (w * t1).cos()).powi(2) + (o.y[1] + w * (w * t1).sin()).powi(2)).sqrt()
        })
        .fold(0.0, f64::max)
}

#[test]
fn fixed_steps_converge_at_orders_four_and_five() {
    let order = |m: fn(u64) -> FlowMethod| {
        (oscillator_error::<Wide8>(m(40), 2.0) / oscillator_error::<Wide8>(m(80), 2.0)).log2()
    };
    let p4 = order(|steps| FlowMethod::Rk4 { steps });
    let p5 = order(|steps| FlowMethod::Dp5Fixed { steps });
    assert!((p4 - 4.0).abs() < 0.15, "RK4 order {p4}");
    assert!((p5 - 5.0).abs() < 0.3, "DP5 order {p5}");
}

#[test]
fn adaptive_dp5_meets_its_tolerance_on_an_exact_solution() {
    for (tol, bound) in [(1e-6, 1e-4), (1e-9, 1e-7)] {
        let m = FlowMethod::Dp54 {
            rtol: tol,
            atol: tol,
            h0: 0.1,
            max_steps: 1_000_000,
        };
        let e4 = oscillator_error::<Wide4>(m, 50.0);
        let e8 = oscillator_error::<Wide8>(m, 50.0);
        let e1 = oscillator_error::<f64>(m, 50.0);
        for e in [e1, e4, e8] {
            assert!(e < bound, "tol {tol}: global error {e}");
        }
    }
}

/// y′ = y², y(0) = 1: blows up at t = 1.
struct Blowup;

impl Flow<1> for Blowup {
    type Params = ();
    type Lanes<R: Real> = ();
    fn new_lanes<R: Real>(&self) {}
    fn load<R: Real>(&self, _l: &mut (), _i: usize, _p: &()) {}
    fn rhs<R: Real>(&self, _l: &(), _t: R, y: &[R; 1]) -> [R; 1] {
        [y[0] * y[0]]
    }
}

#[test]
fn a_blow_up_is_reported_not_hidden() {
    let cases = [Case {
        params: (),
        y0: [1.0],
    }; 3];
    let m = FlowMethod::Dp54 {
        rtol: 1e-8,
        atol: 1e-8,
        h0: 0.01,
        max_steps: 100_000,
    };
    for o in integrate::<Wide8, _, 1>(&Blowup, &cases, (0.0, 2.0), m, 1) {
        assert_ne!(o.status, Status::Ok, "{o:?}");
    }
    let fixed = integrate::<Wide8, _, 1>(
        &Blowup,
        &cases,
        (0.0, 2.0),
        FlowMethod::Rk4 { steps: 100 },
        1,
    );
    assert!(
        fixed.iter().all(|o| o.status == Status::Diverged),
        "{fixed:?}"
    );
}

fn pendulum_case(theta: f64, omega: f64) -> Case<PendulumParams, 2> {
    Case {
        params: PendulumParams::BSTAB,
        y0: [theta, omega],
    }
}

#[test]
fn pendulum_templates_land_on_their_published_attractors() {
    // pyBasin's classifier templates (FP: (0.5, 0), LC: (2.7, 0)), the
    // stable rest point itself, and a fast spin.
    let cases = [
        pendulum_case(0.5, 0.0),
        pendulum_case(2.7, 0.0),
        pendulum_case((0.5f64).asin(), 0.0),
        pendulum_case(0.0, 9.0),
    ];
    let want = [
        Attractor::FixedPoint,
        Attractor::LimitCycle,
        Attractor::FixedPoint,
        Attractor::LimitCycle,
    ];
    let m = protocol::PENDULUM_METHOD;
    let span = protocol::PENDULUM_SPAN;
    let o8 = integrate::<Wide8, _, 2>(&Pendulum, &cases, span, m, 1);
    let o1 = integrate::<f64, _, 2>(&Pendulum, &cases, span, m, 1);
    for i in 0..cases.len() {
        assert_eq!(o8[i].status, Status::Ok);
        assert_eq!(
            protocol::classify(o8[i].y),
            want[i],
            "case {i}: {:?}",
            o8[i]
        );
        assert_eq!(
            protocol::classify(o1[i].y),
            want[i],
            "scalar case {i}: {:?}",
            o1[i]
        );
        // The step controller's ln and exp are std's in the scalar path,
        // wide's polynomials in the lanes: step sizes differ in the last bits.
        let dw = (o8[i].y[1] - o1[i].y[1]).abs();
        assert!(
            dw < 1e-5,
            "case {i}: ω lanes {} vs scalar {}",
            o8[i].y[1],
            o1[i].y[1]
        );
    }
    // At rest on the fixed point θ* = asin(T/K) (mod 2π), to the tolerance:
    // near rest the step grows to the stability limit, where the controller
    // holds the state within about atol of θ*. The LC circulates near T/α.
    let th = o8[0].y[0].rem_euclid(std::f64::consts::TAU);
    assert!((th - (0.5f64).asin()).abs() < 1e-4, "θ_end {th}");
    assert!((o8[1].y[1] - 5.0).abs() < 0.5, "ω_end {}", o8[1].y[1]);
}

#[test]
fn results_do_not_depend_on_threads_or_batch_position() {
    let cases = protocol::pendulum_cases(203, 7, PendulumParams::BSTAB);
    let span = (0.0, 100.0);
    let m = protocol::PENDULUM_METHOD;
    let one = integrate::<Wide8, _, 2>(&Pendulum, &cases, span, m, 1);
    let two = integrate::<Wide8, _, 2>(&Pendulum, &cases, span, m, 2);
    assert_eq!(bits(&one), bits(&two));
    // Reversed: every case sits in another lane with other neighbours.
    let rev: Vec<_> = cases.iter().rev().copied().collect();
    let mut back = integrate::<Wide8, _, 2>(&Pendulum, &rev, span, m, 2);
    back.reverse();
    assert_eq!(bits(&one), bits(&back));
    // A case alone in its batch.
    let alone = integrate::<Wide8, _, 2>(&Pendulum, &cases[100..101], span, m, 1);
    assert_eq!(bits(&one[100..101]), bits(&alone));
    let w4 = integrate::<Wide4, _, 2>(&Pendulum, &cases, span, m, 2);
    assert_eq!(
        bits(&one),
        bits(&w4),
        "f64x4 and f64x8 share wide's sin_cos"
    );
    // Lorenz, fixed steps.
    let lc = protocol::lorenz_cases(1000);
    let f = protocol::LORENZ;
    let a = integrate::<Wide8, _, 3>(&f, &lc, (0.0, 1.0), RK4_1000, 1);
    let b = integrate::<Wide8, _, 3>(&f, &lc, (0.0, 1.0), RK4_1000, 2);
    assert_eq!(bits(&a), bits(&b));
}

#[test]
fn pendulum_cases_fill_the_published_box() {
    let p = PendulumParams::BSTAB;
    let [(a0, a1), (b0, b1)] = protocol::pendulum_box(&p);
    assert!((a0 + std::f64::consts::PI - (0.5f64).asin()).abs() < 1e-15);
    let c = protocol::pendulum_cases(10_000, 42, p);
    assert!(
        c.iter()
            .all(|c| (a0..a1).contains(&c.y0[0]) && (b0..b1).contains(&c.y0[1]))
    );
    let mean = c.iter().map(|c| c.y0[1]).sum::<f64>() / c.len() as f64;
    assert!(mean.abs() < 0.3, "mean ω₀ {mean}");
    // Case i depends only on (seed, i).
    assert_eq!(protocol::pendulum_cases(10, 42, p), c[..10]);
    // Lorenz ρ: both ends of [0, 21] included.
    let l = protocol::lorenz_cases(5);
    assert_eq!(
        l.iter().map(|c| c.params).collect::<Vec<_>>(),
        [0.0, 5.25, 10.5, 15.75, 21.0]
    );
}

#[test]
fn sin_any_reduces_large_angles() {
    for x in [-5000.3, -7.0, -0.1, 0.0, 1.0, 3.2, 6.3, 1234.5678, 4.0e6] {
        let s8 = gearscan::lanes::sin_any(Wide8::splat(x)).lane(3);
        let s1 = gearscan::lanes::sin_any(x);
        assert!((s8 - x.sin()).abs() < 1e-12, "{x}: {s8} vs {}", x.sin());
        assert!((s1 - x.sin()).abs() < 1e-12, "{x}: {s1} vs {}", x.sin());
        assert_eq!(s8.to_bits(), s1.to_bits(), "{x}: lanes and scalar");
    }
}

mod command {
    use assert_cmd::cargo::cargo_bin_cmd;

    fn run(args: &[&str]) -> std::process::Output {
        cargo_bin_cmd!("gearscan")
            .args(args)
            .output()
            .expect("runs")
    }

    #[test]
    fn smoke_runs_print_times_and_fractions() {
        let out = run(&["ensemble", "lorenz", "--n", "1000"]);
        assert!(out.status.success());
        let text = String::from_utf8_lossy(&out.stdout);
        assert!(
            text.contains("cases/s") && text.contains("checksum"),
            "{text}"
        );
        let out = run(&["ensemble", "pendulum", "--n", "200", "--threads", "1"]);
        assert!(out.status.success());
        let text = String::from_utf8_lossy(&out.stdout);
        assert!(text.contains("basin stability: FP 0."), "{text}");
    }

    #[test]
    fn bad_input_is_one_line_and_exit_2() {
        for args in [
            &["ensemble", "lorenz", "--n", "0"][..],
            &["ensemble", "pendulum", "--t-end", "NaN"],
            &["ensemble", "pendulum", "--t-end", "-1"],
            &["ensemble", "lorenz", "--n", "nan"],
            &["ensemble", "lorenz", "--width", "3"],
            &["ensemble", "duffing"],
        ] {
            let out = run(args);
            assert_eq!(out.status.code(), Some(2), "{args:?}");
            let err = String::from_utf8_lossy(&out.stderr);
            assert_eq!(err.trim_end().lines().count(), 1, "{args:?}: {err}");
            assert!(err.starts_with("error: "), "{args:?}: {err}");
        }
    }

    #[test]
    fn out_writes_a_parquet_table() {
        let dir = std::env::temp_dir().join(format!("gearscan-flow-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        let d = dir.to_str().expect("utf-8 temp dir");
        let out = run(&[
            "ensemble", "pendulum", "--n", "50", "--t-end", "50", "--out", d,
        ]);
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        let file = dir.join("trajectories/part-00000.parquet");
        assert!(std::fs::metadata(&file).expect("the table").len() > 0);
        let _ = std::fs::remove_dir_all(&dir);
    }
}
