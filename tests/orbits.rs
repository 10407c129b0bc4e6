//! Periodic orbits by shooting and continuation against exact answers: the
//! linear case, Duffing's hysteresis, the paper-light S-curve.

use std::f64::consts::PI;
use std::path::Path;

use gearscan::analysis::continuation::{
    BifurcationKind, BranchPoint, Continued, Options, Seed, continue_branches,
};
use gearscan::analysis::floquet::modulus;
use gearscan::analysis::sweep::{self, Analysis};
use gearscan::engine::batch::{Chain, Periods, Settings, collect};
use gearscan::engine::record::CaseRecord;
use gearscan::jobs::continuation::{continue_distinct, seeds_of};
use gearscan::lanes::Wide;
use gearscan::models::Model;
use gearscan::models::duffing::{Duffing, DuffingParams};
use gearscan::models::gear::{Form, Gear, Params, Ste};
use gearscan::plan::lines::Line;
use gearscan::plan::range::Direction;

use crate::common::{linear, params, settings_tol};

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
    // Both ends land on the range's ends.
    let first = &c.points[0].params.omega;
    let last = &c.points[c.points.len() - 1].params.omega;
    assert_eq!((*first, *last), (0.5, 1.5), "{:?}", c.branches);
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

/// A sweep of one line of `base` over ω in [lo, hi] with `n` points, both
/// directions, jumps refined to 1e-4.
fn sweep_of<M: Model>(
    model: &M,
    base: &M::Params,
    lo: f64,
    hi: f64,
    n: usize,
) -> sweep::SweepResult<M::Params> {
    let line = Line {
        id: 0,
        value: 0.0,
        points: (0..n)
            .map(|i| model.with_omega(base, lo + (hi - lo) * i as f64 / (n - 1) as f64))
            .collect(),
        start: None,
    };
    sweep::run(
        model,
        &Settings::default(),
        &[line],
        Direction::Both,
        Analysis {
            refine: Some(1e-4),
            starts: 0,
        },
        0,
    )
}

fn folds<P: Clone>(c: &Continued<P>, omega: impl Fn(&P) -> f64) -> Vec<f64> {
    c.bifurcations
        .iter()
        .filter(|b| b.kind == BifurcationKind::Fold)
        .map(|b| omega(&b.params))
        .collect()
}

/// Every point's det check, and its Newton iterations.
fn check_points<P: std::fmt::Debug>(c: &Continued<P>) {
    for q in &c.points {
        assert!(q.det_residual < 1e-8, "{q:?}");
        assert!(q.newton_iterations <= 10, "{q:?}");
    }
}

/// Unstable points (some of them): n periods integrated from u₀ by the
/// engine on its own, away from Newton, come back to u₀.
fn check_periodic<M: Model>(model: &M, c: &Continued<M::Params>, every: usize) {
    let pts: Vec<&BranchPoint<M::Params>> = c
        .points
        .iter()
        .filter(|q| !q.stable)
        .step_by(every)
        .collect();
    assert!(!pts.is_empty());
    for q in pts {
        let s = settings_tol(0, q.period, 1e-11);
        let r = &collect::<Wide, M>(
            model,
            &s,
            &[Chain::single(0, q.params.clone(), Some(q.u0))],
            1,
        )[0];
        let scale = 1.0 + q.u0.0.abs() + q.u0.1.abs();
        let d = (r.x_end - q.u0.0).hypot(r.v_end - q.u0.1);
        assert!(
            d < 1e-8 * scale,
            "{q:?}: back at ({}, {}), {d:e} away",
            r.x_end,
            r.v_end
        );
    }
}

/// Stable points (some of them): the Lyapunov exponents of a long run from
/// u₀ equal ln|μ|/(nT). True if some checked point had real multipliers
/// (each exponent checked on its own, not only their sum).
fn check_lyapunov<M: Model>(model: &M, c: &Continued<M::Params>, every: usize) -> bool {
    let pts: Vec<&BranchPoint<M::Params>> = c
        .points
        .iter()
        .filter(|q| q.stable)
        .step_by(every)
        .collect();
    assert!(!pts.is_empty());
    let s = Settings {
        transient: Periods::Fixed(300),
        record: Periods::Fixed(200),
        ..settings_tol(300, 200, 1e-11)
    };
    let chains: Vec<_> = pts
        .iter()
        .enumerate()
        .map(|(i, q)| Chain::single(i as u64, q.params.clone(), Some(q.u0)))
        .collect();
    let rs: Vec<CaseRecord<M::Params>> = collect::<Wide, M>(model, &s, &chains, 0);
    for (q, r) in pts.iter().zip(&rs) {
        let nt = q.period as f64 * 2.0 * PI / model.omega(&q.params);
        let l1 = modulus(q.multipliers[0]).ln() / nt;
        let l2 = modulus(q.multipliers[1]).ln() / nt;
        if q.multipliers[0].1 == 0.0 {
            assert!(
                (r.lyap_1 - l1).abs() < 1e-6 && (r.lyap_2 - l2).abs() < 1e-6,
                "{q:?}: exponents {} {} vs {l1} {l2}",
                r.lyap_1,
                r.lyap_2
            );
        } else {
            // A complex pair: equal moduli, about which the finite-time
            // exponents oscillate (as 1/N); their sum is exact at any N.
            assert!(
                (r.lyap_1 + r.lyap_2 - l1 - l2).abs() < 1e-6,
                "{q:?}: exponents {} {} vs {l1} {l2}",
                r.lyap_1,
                r.lyap_2
            );
        }
    }
    pts.iter().any(|q| q.multipliers[0].1 == 0.0)
}

/// Duffing's hysteresis (the sweeps' test parameters).
const DUFFING: DuffingParams = DuffingParams {
    omega: 1.0,
    delta: 0.1,
    alpha: 1.0,
    beta: 0.05,
    gamma: 0.5,
};

#[test]
fn duffing_folds_are_the_sweep_jumps_with_a_saddle_between() {
    let sw = sweep_of(&Duffing, &DUFFING, 0.9, 1.5, 61);
    let jumps: Vec<f64> = sw
        .jumps
        .iter()
        .filter(|j| j.changed.contains("amplitude"))
        .map(|j| j.omega_jump)
        .collect();
    assert_eq!(jumps.len(), 2, "{:?}", sw.jumps);
    let o = Options {
        lo: 0.9,
        hi: 1.5,
        ..Options::default()
    };
    let c = continue_distinct(&Duffing, seeds_of(&sw.records, &o), &o).unwrap();
    let f = folds(&c, |p| p.omega);
    assert_eq!(f.len(), 2, "{f:?} {:?}", c.branches);
    for j in &jumps {
        assert!(
            f.iter().any(|w| (w - j).abs() < 2e-3),
            "jump {j} vs folds {f:?}"
        );
    }
    // Between the folds the middle branch is unstable (a saddle: one
    // multiplier above 1), and both outer branches are stable.
    let (lo, hi) = (f[0].min(f[1]), f[0].max(f[1]));
    let mid = 0.5 * (lo + hi);
    let near: Vec<_> = c
        .points
        .windows(2)
        .filter(|w| w[0].branch == w[1].branch)
        .filter(|w| (w[0].params.omega - mid) * (w[1].params.omega - mid) <= 0.0)
        .map(|w| (w[0].stable, w[0].multipliers[0].0))
        .collect();
    assert_eq!(near.len(), 3, "three orbits at ω = {mid}: {near:?}");
    assert_eq!(near.iter().filter(|n| !n.0).count(), 1, "{near:?}");
    assert!(near.iter().any(|n| !n.0 && n.1 > 1.0), "{near:?}");
    check_points(&c);
    check_periodic(&Duffing, &c, 5);
    assert!(
        check_lyapunov(&Duffing, &c, 25),
        "a real pair among the checked points"
    );
    // The stable branches through the sweep's own cases: the seeds' points
    // (arclength 0, at the case's ω) have the case's x_rms.
    let picks: Vec<&CaseRecord<DuffingParams>> = sw.records.iter().step_by(17).collect();
    let seeds: Vec<Seed<DuffingParams>> = picks
        .iter()
        .map(|r| Seed {
            params: r.params,
            orbit: vec![*r.strobe.last().unwrap()],
        })
        .collect();
    let one = continue_branches(
        &Duffing,
        &seeds,
        &Options {
            max_points: 2,
            ..o.clone()
        },
    )
    .unwrap();
    for (i, r) in picks.iter().enumerate() {
        let q = one
            .points
            .iter()
            .find(|q| q.branch == i as u32 && q.arclength == 0.0)
            .unwrap();
        assert_eq!(q.params.omega, r.params.omega);
        assert!(
            (q.x_rms - r.x_rms).abs() < 1e-6 * r.x_rms,
            "{} vs {}",
            q.x_rms,
            r.x_rms
        );
    }
}

fn paper_light_seed(omega: f64) -> Seed<Params> {
    let p = params("paper-light", &[("omega", omega)]);
    let r = &collect::<Wide, Gear>(
        &gear(),
        &Settings::default(),
        &[Chain::single(0, p.clone(), None)],
        1,
    )[0];
    assert_eq!(r.period, 1, "{:?}", r.class);
    Seed {
        params: p,
        orbit: vec![*r.strobe.last().unwrap()],
    }
}

#[test]
fn paper_light_s_curve_has_both_folds_and_the_doubling_cascade() {
    let model = gear();
    let o = Options {
        lo: 0.6,
        hi: 1.0,
        ..Options::default()
    };
    let c = continue_branches(&model, &[paper_light_seed(0.65)], &o).unwrap();
    let f = folds(&c, |p| p.omega);
    assert!(f.iter().any(|w| (w - 0.8367).abs() < 2e-3), "{f:?}");
    assert!(f.iter().any(|w| (w - 0.7164).abs() < 2e-3), "{f:?}");
    // Between the folds, on branch 0, three orbits, one of them unstable
    // with a multiplier above 1.
    let at = |w: f64| -> Vec<&BranchPoint<Params>> {
        c.points
            .windows(2)
            .filter(|p| p[0].branch == 0 && p[1].branch == 0)
            .filter(|p| (p[0].params.omega - w) * (p[1].params.omega - w) <= 0.0)
            .map(|p| &p[0])
            .collect()
    };
    let mid = at(0.78);
    assert_eq!(mid.len(), 3, "{mid:?}");
    assert!(mid.iter().any(|q| !q.stable && q.multipliers[0].0 > 1.0));
    // The period doublings against the down-sweep's period changes (it
    // rides the lower branch down through the cascade; the up-sweep from
    // rest sits on the upper branch there).
    let sw = sweep_of(&model, &params("paper-light", &[]), 0.6, 1.0, 81);
    let step = 0.4 / 80.0;
    let halving = |n: u32| {
        sw.jumps
            .iter()
            .find(|j| j.direction == "down" && j.before.period == 2 * n && j.after.period == n)
            .map(|j| j.omega_jump)
    };
    let pd: Vec<(u32, f64)> = c
        .bifurcations
        .iter()
        .filter(|b| b.kind == BifurcationKind::PeriodDoubling)
        .map(|b| (b.period, b.params.omega))
        .collect();
    for (n, near) in [(1, 0.75), (2, 0.79)] {
        let w = pd
            .iter()
            .find(|p| p.0 == n)
            .unwrap_or_else(|| panic!("{pd:?}"))
            .1;
        assert!((w - near).abs() < 0.01, "period {n} doubles at {w}");
        let s = halving(n)
            .unwrap_or_else(|| panic!("the down-sweep's {} → {n}: {:?}", 2 * n, sw.jumps));
        assert!(
            (w - s).abs() <= step,
            "period {n} doubles at {w}, the sweep at {s}"
        );
    }
    // Each doubling switched onto its period-2n branch.
    for b in c
        .bifurcations
        .iter()
        .filter(|b| b.kind == BifurcationKind::PeriodDoubling && b.period < 8)
    {
        let child = b.child.expect("a child branch");
        let cb = c.branches.iter().find(|x| x.branch == child).unwrap();
        assert_eq!(cb.period, 2 * b.period);
    }
    check_points(&c);
    check_periodic(&model, &c, 7);
    assert!(
        check_lyapunov(&model, &c, 20),
        "a real pair among the checked points"
    );
    // A damped model: no point where a Neimark–Sacker bifurcation could be.
    assert_eq!(c.undamped_points, 0);
    for q in &c.points {
        let complex = q.multipliers[0].1 != 0.0;
        if complex {
            assert!(q.stable, "a complex pair is inside the unit circle: {q:?}");
        }
    }
}

#[test]
fn a_branch_is_the_same_alone_or_beside_others() {
    let model = gear();
    let o = Options {
        lo: 0.6,
        hi: 0.7,
        max_period: 1,
        ..Options::default()
    };
    let a = paper_light_seed(0.65);
    let mut b = paper_light_seed(0.62);
    b.params.f_p = 0.2;
    let r = &collect::<Wide, Gear>(
        &model,
        &Settings::default(),
        &[Chain::single(0, b.params.clone(), None)],
        1,
    )[0];
    b.orbit = vec![*r.strobe.last().unwrap()];
    let alone = continue_branches(&model, std::slice::from_ref(&a), &o).unwrap();
    let beside = continue_branches(&model, &[b, a], &o).unwrap();
    let mine: Vec<_> = beside
        .points
        .iter()
        .filter(|q| q.branch == 1)
        .map(|q| BranchPoint {
            branch: 0,
            ..q.clone()
        })
        .collect();
    assert!(!mine.is_empty());
    assert_eq!(alone.points, mine);
}

#[test]
fn continue_prints_both_folds_and_writes_its_tables() {
    let d = crate::common::fresh("continue");
    let out = crate::common::stdout(&[
        "continue",
        "--preset",
        "paper-light",
        "--omega",
        "0.6:1.0",
        "--seed",
        "0.65",
        "--max-period",
        "2",
        "--out",
        d.to_str().unwrap(),
    ]);
    let folds: Vec<f64> = out
        .lines()
        .filter(|l| l.trim_start().starts_with("fold"))
        .map(|l| {
            l.split('=')
                .nth(1)
                .unwrap()
                .split_whitespace()
                .next()
                .unwrap()
                .parse()
                .unwrap()
        })
        .collect();
    assert!(folds.iter().any(|w| (w - 0.8367).abs() < 2e-3), "{out}");
    assert!(folds.iter().any(|w| (w - 0.7164).abs() < 2e-3), "{out}");
    assert!(out.contains("period_doubling"), "{out}");
    let b = gearscan::io::parquet::read_table(&d, "branches").unwrap();
    let n = b[0].values.len();
    assert!(n > 100, "{n} branch points");
    let f = gearscan::io::parquet::read_table(&d, "bifurcations").unwrap();
    let kinds = crate::common::strs(&f, "kind");
    assert!(
        kinds.iter().filter(|k| *k == "fold").count() >= 2,
        "{kinds:?}"
    );
    // Bad input: one line, exit code 2, nothing written.
    for args in [
        &["continue", "--omega", "0.6:1.0"][..],
        &["continue", "--omega", "1.0:0.6", "--seed", "0.8"][..],
        &["continue", "--omega", "0.6:1.0", "--seed", "1.2"][..],
        &[
            "continue", "--omega", "0.6:1.0", "--seed", "0.8", "--param", "f_q",
        ][..],
    ] {
        let o = crate::common::gearscan().args(args).output().unwrap();
        assert_eq!(o.status.code(), Some(2), "{args:?}");
        let e = String::from_utf8_lossy(&o.stderr);
        assert_eq!(e.trim().lines().count(), 1, "{args:?}: {e}");
    }
    std::fs::remove_dir_all(&d).unwrap();
}

#[test]
fn a_scan_with_continuation_names_the_fold_of_each_jump() {
    let d = crate::common::fresh("scan-continuation");
    std::fs::create_dir_all(&d).unwrap();
    let file = d.join("s.toml");
    std::fs::write(
        &file,
        "params = \"paper-light\"\n[sweep]\nomega = \"0.6:1.0:41\"\n[continuation]\nmax_period = 2\n",
    )
    .unwrap();
    let out = d.join("out");
    crate::common::stdout(&[
        "scan",
        file.to_str().unwrap(),
        "--quiet",
        "--out",
        out.to_str().unwrap(),
    ]);
    let j = gearscan::io::parquet::read_table(&out, "jumps").unwrap();
    let (dir, before, kind, at) = (
        crate::common::strs(&j, "direction"),
        crate::common::strs(&j, "class_before"),
        crate::common::strs(&j, "bifurcation_kind"),
        crate::common::floats(&j, "bifurcation_omega"),
    );
    let jump = crate::common::floats(&j, "omega_jump");
    let find = |d: &str, w: f64| {
        (0..jump.len())
            .find(|&i| dir[i] == d && (jump[i] - w).abs() < 5e-3)
            .unwrap_or_else(|| panic!("a {d} jump near {w}: {jump:?}"))
    };
    for (d, w) in [("up", 0.8367), ("down", 0.7164)] {
        let i = find(d, w);
        assert_eq!(kind[i], "fold", "{d} jump at {}", jump[i]);
        assert!((at[i] - w).abs() < 2e-3, "{d}: fold at {}", at[i]);
    }
    // Jumps from a chaotic state fall off no bifurcation of a branch.
    for i in 0..jump.len() {
        if before[i] != "periodic" {
            assert_eq!(kind[i], "", "jump {i} at {}", jump[i]);
            assert!(at[i].is_nan());
        }
    }
    assert!(gearscan::io::parquet::read_table(&out, "branches").is_ok());
    std::fs::remove_dir_all(&d).unwrap();
}

#[test]
fn a_branch_continues_in_f_p_as_in_omega() {
    let model = gear();
    let o = Options {
        param: "f_p".into(),
        lo: 0.10,
        hi: 0.25,
        max_period: 1,
        ..Options::default()
    };
    let mut seed = paper_light_seed(0.65);
    seed.params.f_p = 0.171;
    let c = continue_branches(&model, &[seed], &o).unwrap();
    assert!(c.failed_seeds.is_empty());
    assert!(c.points.len() > 10, "{} points", c.points.len());
    let fp: Vec<f64> = c.points.iter().map(|q| q.params.f_p).collect();
    for q in &c.points {
        assert_eq!(q.params.omega.to_bits(), 0.65f64.to_bits(), "{q:?}");
    }
    let (lo, hi) = (
        fp.iter().copied().fold(f64::INFINITY, f64::min),
        fp.iter().copied().fold(f64::NEG_INFINITY, f64::max),
    );
    assert!(lo <= 0.10 + 1e-12 && hi >= 0.25 - 1e-12, "f_p {lo} … {hi}");
    check_points(&c);
    // Stable throughout, a complex pair at every point: the exponents'
    // sum is checked.
    check_lyapunov(&model, &c, 1);
}

/// A two-line scan with `[continuation]`, run whole and as two shards of
/// one line each: a chunk continued beside another or alone writes the
/// same tables. Then `continue --from` on its directory finds the folds of
/// the line at f_p = 0.171.
#[test]
fn a_scans_continuation_is_the_same_whatever_shares_its_wave() {
    let d = crate::common::fresh("scan-continuation-shards");
    std::fs::create_dir_all(&d).unwrap();
    let file = d.join("s.toml");
    std::fs::write(
        &file,
        "params = \"paper-light\"\n[sweep]\nomega = \"0.6:1.0:41\"\nline = \"f_p\"\n\
         values = \"0.171:0.181:2\"\n[continuation]\nmax_period = 2\n",
    )
    .unwrap();
    let (whole, shards) = (d.join("whole"), d.join("shards"));
    let scan = |out: &Path, extra: &[&str]| {
        let mut args = vec![
            "scan",
            file.to_str().unwrap(),
            "--quiet",
            "--out",
            out.to_str().unwrap(),
        ];
        args.extend(extra);
        crate::common::stdout(&args);
    };
    scan(&whole, &[]);
    scan(&shards, &["--shard", "0/2"]);
    scan(&shards, &["--shard", "1/2"]);
    crate::common::assert_same_tables(
        &whole,
        &shards,
        &["cases", "jumps", "branches", "bifurcations"],
    );
    let from = d.join("from");
    crate::common::stdout(&[
        "continue",
        "--preset",
        "paper-light",
        "--omega",
        "0.6:1.0",
        "--from",
        whole.to_str().unwrap(),
        "--max-period",
        "2",
        "--out",
        from.to_str().unwrap(),
    ]);
    let f = gearscan::io::parquet::read_table(&from, "bifurcations").unwrap();
    let (kind, fp, w) = (
        crate::common::strs(&f, "kind"),
        crate::common::floats(&f, "f_p"),
        crate::common::floats(&f, "omega"),
    );
    for target in [0.8367, 0.7164] {
        assert!(
            (0..kind.len())
                .any(|i| kind[i] == "fold" && fp[i] == 0.171 && (w[i] - target).abs() < 2e-3),
            "a fold near {target}: {kind:?} {w:?}"
        );
    }
    let b = gearscan::io::parquet::read_table(&from, "branches").unwrap();
    let fps = crate::common::floats(&b, "f_p");
    assert!(fps.contains(&0.171) && fps.contains(&0.181));
    // The section's values are checked: one line, exit code 2.
    for section in ["max_period = 0", "max_period = 65", "ds_max = -1"] {
        let bad = d.join("bad.toml");
        std::fs::write(
            &bad,
            format!("params = \"paper-light\"\n[sweep]\nomega = \"0.6:1.0:41\"\n[continuation]\n{section}\n"),
        )
        .unwrap();
        let o = crate::common::gearscan()
            .args(["scan", bad.to_str().unwrap(), "--out"])
            .arg(d.join("never"))
            .output()
            .unwrap();
        assert_eq!(o.status.code(), Some(2), "{section}");
        let e = String::from_utf8_lossy(&o.stderr);
        assert_eq!(e.trim().lines().count(), 1, "{section}: {e}");
        assert!(!d.join("never").exists());
    }
    std::fs::remove_dir_all(&d).unwrap();
}
