//! Periodic orbits by shooting and continuation against exact answers: the
//! linear case, Duffing's hysteresis, the paper-light S-curve.

use gearscan::analysis::continuation::{
    BifurcationKind, Continued, Options, Seed, continue_branches,
};
use gearscan::analysis::floquet::modulus;
use gearscan::models::gear::{Form, Gear, Params, Ste};

use crate::common::params;

/// The always-in-contact linear case of tests/physics.rs.
fn linear(omega: f64) -> Params {
    params(
        "paper",
        &[
            ("omega", omega),
            ("f_p", 20.0),
            ("k_a1", 0.0),
            ("lambda_pa1", 0.0),
            ("lambda_ga1", 0.0),
        ],
    )
}

/// The exact periodic solution's strobe state and its multipliers.
fn linear_exact(p: &Params) -> ((f64, f64), [(f64, f64); 2]) {
    let omega = p.omega;
    let d = 2.0 * p.xi * (1.0 + p.eta);
    let (k, f, e_r1) = (1.0, p.f_p * (1.0 + p.eta), p.e_r[0].amp);
    let (re, im) = (k - omega * omega, d * omega);
    let m2 = re * re + im * im;
    let (ar, ai) = (
        e_r1 * omega * omega * re / m2,
        -e_r1 * omega * omega * im / m2,
    );
    let c = 1.0 + f / k;
    // λ² + Dλ + K = 0, underdamped: λ = −D/2 ± i√(K − D²/4).
    let t = 2.0 * std::f64::consts::PI / omega;
    let (a, b) = (-0.5 * d, (k - 0.25 * d * d).sqrt());
    let m = (a * t).exp();
    (
        (c + ar, -omega * ai),
        [
            (m * (b * t).cos(), m * (b * t).sin()),
            (m * (b * t).cos(), -m * (b * t).sin()),
        ],
    )
}

fn gear() -> Gear {
    Gear::new(Form::Relative, Ste::Sine, [&Params::paper()])
}

#[test]
fn the_linear_branch_is_the_exact_periodic_solution() {
    let p = linear(0.8);
    let (u, _) = linear_exact(&p);
    let o = Options {
        lo: 0.5,
        hi: 1.5,
        ..Options::default()
    };
    let c: Continued<Params> = continue_branches(
        &gear(),
        &[Seed {
            params: p,
            orbit: vec![(u.0 + 0.01, u.1 - 0.02)],
        }],
        &o,
    )
    .unwrap();
    assert_eq!(c.branches.len(), 1, "{:?}", c.branches);
    assert!(c.points.len() > 20, "{}", c.points.len());
    let lo = c.points.iter().map(|q| q.params.omega).fold(9.0, f64::min);
    let hi = c.points.iter().map(|q| q.params.omega).fold(0.0, f64::max);
    assert!(lo < 0.52 && hi > 1.48, "{lo} … {hi}: {:?}", c.branches);
    for q in &c.points {
        let (u, mu) = linear_exact(&q.params);
        let w = format!("ω = {}", q.params.omega);
        assert!(
            (q.u0.0 - u.0).abs() < 1e-9 && (q.u0.1 - u.1).abs() < 1e-9,
            "{w}: {:?} vs {u:?}",
            q.u0
        );
        // The pair in either order of the imaginary parts.
        let got = q.multipliers;
        let close = |a: (f64, f64), b: (f64, f64)| (a.0 - b.0).hypot(a.1 - b.1) < 1e-9;
        assert!(
            (close(got[0], mu[0]) && close(got[1], mu[1]))
                || (close(got[0], mu[1]) && close(got[1], mu[0])),
            "{w}: {got:?} vs {mu:?}"
        );
        assert!(q.stable && modulus(got[0]) < 1.0);
        assert!(q.det_residual < 1e-8, "{w}: {}", q.det_residual);
        assert!(q.newton_iterations <= 8, "{w}: {}", q.newton_iterations);
    }
    assert!(c.bifurcations.is_empty(), "{:?}", c.bifurcations);
}

#[test]
fn paper_light_s_curve_has_both_folds() {
    let p = Params::preset("paper-light").unwrap();
    let seed = params("paper-light", &[("omega", 0.65)]);
    let _ = p;
    let model = gear();
    // The attractor at ω = 0.65 from the rest state.
    let s = gearscan::engine::batch::Settings::default();
    let r = gearscan::engine::batch::collect::<gearscan::lanes::Wide, Gear>(
        &model,
        &s,
        &[gearscan::engine::batch::Chain::single(
            0,
            seed.clone(),
            None,
        )],
        0,
    );
    let r = &r[0];
    assert!(r.period >= 1, "{:?}", r.class);
    let n = r.period as usize;
    let orbit = r.strobe[r.strobe.len() - n..].to_vec();
    let o = Options {
        lo: 0.6,
        hi: 1.0,
        ..Options::default()
    };
    let t0 = std::time::Instant::now();
    let c = continue_branches(
        &model,
        &[Seed {
            params: seed,
            orbit,
        }],
        &o,
    )
    .unwrap();
    eprintln!("{:?} in {:?}", c.branches, t0.elapsed());
    for b in &c.bifurcations {
        eprintln!(
            "{} branch {} period {} ω {:.8} x_rms {:.5} μ {:?}",
            b.kind, b.branch, b.period, b.params.omega, b.x_rms, b.multipliers
        );
    }
    let folds: Vec<f64> = c
        .bifurcations
        .iter()
        .filter(|b| b.kind == BifurcationKind::Fold)
        .map(|b| b.params.omega)
        .collect();
    assert!(folds.iter().any(|w| (w - 0.8367).abs() < 2e-3), "{folds:?}");
    assert!(folds.iter().any(|w| (w - 0.7164).abs() < 2e-3), "{folds:?}");
}
