//! Work–precision of plain and crossing-aware DP5 and crossing-aware Verner
//! 7(6) on the paper preset
//! (relative form, sine STE): right-hand-side evaluations against the error
//! of x_rms and of the end state, measured against a tight reference, and the
//! ratios of evaluations at equal error.
//!
//! `cargo bench --bench work_precision` (a few minutes on two cores);
//! `GEARSCAN_WP_SMOKE=1 cargo bench --bench work_precision` is a seconds-long
//! smoke run of the same code (two ω, three tolerances, few periods);
//! `GEARSCAN_WP_DETAIL=1e-9` also prints each case's errors at that tolerance.

use gearscan::engine::batch::{Chain, Method, Periods, Settings, collect};
use gearscan::engine::record::{CaseRecord, Status};
use gearscan::lanes::Wide;
use gearscan::models::gear::{Form, Gear, Params, Ste};

type Record = CaseRecord<Params>;

/// What one stepper at one tolerance cost and how far it is from the reference.
struct Point {
    tol: f64,
    evals: u64,
    steps: u64,
    rejected: u64,
    retaken: u64,
    err: f64,
}

fn settings(tol: f64, crossings: bool, periods: u32, vern7: bool) -> Settings {
    Settings {
        method: if vern7 {
            Method::Vern7 {
                rtol: tol,
                atol: tol,
            }
        } else {
            Method::Dp54 {
                rtol: tol,
                atol: tol,
            }
        },
        transient: Periods::Fixed(periods),
        record: Periods::Fixed(periods),
        crossings,
        ..Settings::default()
    }
}

fn run(chains: &[Chain<Params>], tol: f64, crossings: bool, periods: u32) -> Vec<Record> {
    run_pair(chains, tol, crossings, periods, false)
}

fn run_pair(
    chains: &[Chain<Params>],
    tol: f64,
    crossings: bool,
    periods: u32,
    vern7: bool,
) -> Vec<Record> {
    let g = Gear::new(
        Form::Relative,
        Ste::Sine,
        chains.iter().flat_map(|c| &c.points),
    );
    let recs = collect::<Wide, _>(&g, &settings(tol, crossings, periods, vern7), chains, 1);
    for r in &recs {
        assert_eq!(r.status, Status::Ok, "ω = {}", r.params.omega);
    }
    recs
}

/// Largest error over the cases: relative for x_rms, relative to
/// max(1, |·|) for the end state (x, x′) after all periods, absolute for
/// the Lyapunov exponents.
fn error(a: &[Record], reference: &[Record]) -> f64 {
    a.iter()
        .zip(reference)
        .map(|(a, b)| {
            let rel = |x: f64, y: f64| (x - y).abs() / y.abs().max(1.0);
            ((a.x_rms - b.x_rms).abs() / b.x_rms)
                .max(rel(a.x_end, b.x_end))
                .max(rel(a.v_end, b.v_end))
                .max((a.lyap_1 - b.lyap_1).abs())
                .max((a.lyap_2 - b.lyap_2).abs())
        })
        .fold(0.0, f64::max)
}

fn point(tol: f64, recs: &[Record], reference: &[Record]) -> Point {
    let sum = |f: fn(&Record) -> u64| recs.iter().map(f).sum::<u64>();
    Point {
        tol,
        evals: sum(|r| r.evals),
        steps: sum(|r| r.steps),
        rejected: sum(|r| r.rejected),
        retaken: sum(|r| r.retaken),
        err: error(recs, reference),
    }
}

/// Evaluations the curve needs for error `err`, interpolated in log–log
/// between its neighbouring points (None outside its range).
fn evals_at(curve: &[Point], err: f64) -> Option<f64> {
    let mut pts: Vec<(f64, f64)> = curve
        .iter()
        .filter(|p| p.err > 0.0)
        .map(|p| (p.err.ln(), (p.evals as f64).ln()))
        .collect();
    pts.sort_by(|a, b| a.0.total_cmp(&b.0));
    let e = err.ln();
    pts.windows(2).find_map(|w| {
        let ((e0, n0), (e1, n1)) = (w[0], w[1]);
        (e0 <= e && e <= e1 && e1 > e0).then(|| (n0 + (n1 - n0) * (e - e0) / (e1 - e0)).exp())
    })
}

fn main() {
    let smoke = std::env::var_os("GEARSCAN_WP_SMOKE").is_some();
    let (omegas, tols, periods): (&[f64], Vec<f64>, u32) = if smoke {
        (&[0.5, 0.78], vec![1e-5, 1e-7, 1e-9], 10)
    } else {
        (
            &[0.5, 0.6, 0.78, 0.9, 1.2],
            (4..=11).map(|k| 10f64.powi(-k)).collect(),
            50,
        )
    };
    let chains: Vec<Chain<Params>> = omegas
        .iter()
        .enumerate()
        .map(|(k, &omega)| Chain {
            id: k as u64,
            points: vec![Params {
                omega,
                ..Params::paper()
            }],
            start: None,
        })
        .collect();
    let ref_tol = if smoke { 1e-11 } else { 1e-13 };
    let reference = run(&chains, ref_tol, true, periods);
    let plain_ref = run(&chains, ref_tol, false, periods);
    println!(
        "paper preset, relative form, sine STE; ω = {omegas:?}; {periods} transient + {periods} \
         recorded periods; Lyapunov on; rtol = atol"
    );
    println!(
        "reference: crossing-aware DP5 at {ref_tol:.0e} ({} evaluations); plain DP5 at \
         {ref_tol:.0e} differs from it by {:.1e}",
        reference.iter().map(|r| r.evals).sum::<u64>(),
        error(&plain_ref, &reference)
    );
    for r in &reference {
        println!(
            "  ω = {:<4}  x_rms {:.10}  {} ({} impacts/period, period {})",
            r.params.omega, r.x_rms, r.regime, r.impacts_per_period, r.period
        );
    }
    if let Some(tol) = std::env::var("GEARSCAN_WP_DETAIL")
        .ok()
        .and_then(|t| t.parse::<f64>().ok())
    {
        for c in [false, true] {
            for (a, b) in run(&chains, tol, c, periods).iter().zip(&reference) {
                eprintln!(
                    "crossings {c:<5} ω {}: x_rms {:.2e} x_end {:.2e} v_end {:.2e} λ1 {:.2e} λ2 {:.2e} evals {}",
                    a.params.omega,
                    (a.x_rms - b.x_rms).abs() / b.x_rms,
                    (a.x_end - b.x_end).abs(),
                    (a.v_end - b.v_end).abs(),
                    (a.lyap_1 - b.lyap_1).abs(),
                    (a.lyap_2 - b.lyap_2).abs(),
                    a.evals
                );
            }
        }
    }
    let mut plain = Vec::new();
    let mut cross = Vec::new();
    let mut vern = Vec::new();
    for &tol in &tols {
        plain.push(point(tol, &run(&chains, tol, false, periods), &reference));
        cross.push(point(tol, &run(&chains, tol, true, periods), &reference));
        let v = run_pair(&chains, tol, true, periods, true);
        vern.push(point(tol, &v, &reference));
    }
    println!();
    println!(
        "{:>7} | {:>10} {:>9} {:>9} {:>8} | {:>10} {:>9} {:>9} {:>8} {:>8} | {:>6} | {:>11} {:>9} {:>8} | {:>6}",
        "rtol",
        "plain evals",
        "error",
        "steps",
        "rejected",
        "cross evals",
        "error",
        "steps",
        "rejected",
        "retaken",
        "ratio",
        "vern7 evals",
        "error",
        "steps",
        "ratio"
    );
    let mut ratios = Vec::new();
    let mut v_ratios = Vec::new();
    for ((p, c), v) in plain.iter().zip(&cross).zip(&vern) {
        // Plain's evaluations over crossing-aware's at plain's error.
        let ratio = evals_at(&cross, p.err).map(|n| p.evals as f64 / n);
        ratios.extend(ratio);
        // Crossing-aware DP5's over Verner's at DP5's error.
        let v_ratio = evals_at(&vern, c.err).map(|n| c.evals as f64 / n);
        v_ratios.extend(v_ratio);
        println!(
            "{:>7.0e} | {:>11} {:>9.2e} {:>9} {:>8} | {:>11} {:>9.2e} {:>9} {:>8} {:>8} | {:>6} | {:>11} {:>9.2e} {:>8} | {:>6}",
            p.tol,
            p.evals,
            p.err,
            p.steps,
            p.rejected,
            c.evals,
            c.err,
            c.steps,
            c.rejected,
            c.retaken,
            ratio.map_or("-".to_string(), |r| format!("{r:.2}")),
            v.evals,
            v.err,
            v.steps,
            v_ratio.map_or("-".to_string(), |r| format!("{r:.2}"))
        );
    }
    if !ratios.is_empty() {
        let geo = (ratios.iter().map(|r| r.ln()).sum::<f64>() / ratios.len() as f64).exp();
        println!(
            "\nRHS evaluations plain / crossing-aware at equal error: {:.2}–{:.2}, geometric mean {geo:.2}",
            ratios.iter().copied().fold(f64::INFINITY, f64::min),
            ratios.iter().copied().fold(0.0, f64::max),
        );
    }
    if !v_ratios.is_empty() {
        let geo = (v_ratios.iter().map(|r| r.ln()).sum::<f64>() / v_ratios.len() as f64).exp();
        println!(
            "RHS evaluations crossing-aware DP5 / crossing-aware Verner 7(6) at equal error: \
             {:.2}–{:.2}, geometric mean {geo:.2}",
            v_ratios.iter().copied().fold(f64::INFINITY, f64::min),
            v_ratios.iter().copied().fold(0.0, f64::max),
        );
    }
}
