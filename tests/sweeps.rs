//! Sweeps: hysteresis of a system with a known answer, stability of the jump
//! table under grid refinement, lanes holding chains, and the gear model's
//! reference sweeps from an independent implementation.

use gearscan::analysis::sweep::{self, Analysis, SweepResult};
use gearscan::engine::batch::Settings;
use gearscan::engine::record::{CaseRecord, Class};
use gearscan::models::duffing::{Duffing, DuffingParams};
use gearscan::models::gear::{Form, Gear, Params, Ste};
use gearscan::plan::lines::{self, Line};
use gearscan::plan::range::Direction;

use crate::common::{rel_err, run_rel, single};

/// Hardening Duffing oscillator with a hysteresis window of width ≈ 0.09.
const DUFFING: DuffingParams = DuffingParams {
    omega: 1.0,
    delta: 0.1,
    alpha: 1.0,
    beta: 0.05,
    gamma: 0.5,
};

/// The ω interval where harmonic balance (x ≈ A cos(ωt − φ)) has three
/// amplitudes: where the discriminant of its cubic in A² is positive.
fn harmonic_balance_window(p: DuffingParams) -> (f64, f64) {
    let disc = |w: f64| {
        let a = (0.75 * p.beta).powi(2);
        let b = 2.0 * (p.alpha - w * w) * 0.75 * p.beta;
        let c = (p.alpha - w * w).powi(2) + (p.delta * w).powi(2);
        let d = -p.gamma * p.gamma;
        18.0 * a * b * c * d - 4.0 * b.powi(3) * d + b * b * c * c
            - 4.0 * a * c.powi(3)
            - 27.0 * a * a * d * d
    };
    let ws: Vec<f64> = (0..=200_000)
        .map(|i| 0.5 + 2.5 * i as f64 / 200_000.0)
        .collect();
    let edges: Vec<f64> = ws
        .windows(2)
        .filter(|w| disc(w[0]).signum() != disc(w[1]).signum())
        .map(|w| w[0])
        .collect();
    assert_eq!(edges.len(), 2, "one window: {edges:?}");
    (edges[0], edges[1])
}

fn duffing_line(id: u64, p: DuffingParams, lo: f64, hi: f64, n: usize) -> Line<DuffingParams> {
    Line {
        id,
        value: p.gamma,
        points: (0..n)
            .map(|i| DuffingParams {
                omega: lo + (hi - lo) * i as f64 / (n - 1) as f64,
                ..p
            })
            .collect(),
        start: None,
    }
}

fn duffing_sweep(n: usize) -> SweepResult<DuffingParams> {
    let line = duffing_line(0, DUFFING, 0.9, 1.5, n);
    sweep::run(
        &Duffing,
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

#[test]
fn duffing_hysteresis_matches_harmonic_balance() {
    let (lo, hi) = harmonic_balance_window(DUFFING);
    let r = duffing_sweep(121);
    let amp: Vec<_> = r
        .jumps
        .iter()
        .filter(|j| j.changed.contains("amplitude"))
        .collect();
    assert_eq!(amp.len(), 2, "{:#?}", r.jumps);
    let up = amp
        .iter()
        .find(|j| j.direction == "up")
        .expect("an up-sweep jump");
    let down = amp
        .iter()
        .find(|j| j.direction == "down")
        .expect("a down-sweep jump");
    // The up-sweep falls off the resonant branch at the upper saddle-node,
    // the down-sweep jumps onto it at the lower one (first-harmonic balance
    // is accurate to about 1 % at this amplitude).
    assert!(up.after.x_rms < up.before.x_rms && down.after.x_rms > down.before.x_rms);
    assert!(
        (up.omega_jump - hi).abs() < 0.02 * hi,
        "up {} vs {hi}",
        up.omega_jump
    );
    assert!(
        (down.omega_jump - lo).abs() < 0.02 * lo,
        "down {} vs {lo}",
        down.omega_jump
    );
    assert!(up.omega_width <= 1e-4 && down.omega_width <= 1e-4);
    assert_eq!(r.windows.len(), 1, "{:#?}", r.windows);
    let w = &r.windows[0];
    assert!(
        (w.omega_lo - lo).abs() < 0.02 && (w.omega_hi - hi).abs() < 0.02,
        "{w:?} vs ({lo}, {hi})"
    );
    assert!(
        w.up.x_rms > 2.0 * w.down.x_rms,
        "the up-sweep holds the resonant branch"
    );
    assert!(
        w.confirmed,
        "two periodic orbits stay apart when observed again"
    );
}

#[test]
fn starts_find_the_hysteresis_window_from_one_sweep() {
    // Only the up-sweep runs: without starts it sees one attractor per
    // point; the starts find the lower branch inside the window too.
    let (lo, hi) = harmonic_balance_window(DUFFING);
    let line = duffing_line(0, DUFFING, 0.9, 1.5, 61);
    let analysis = Analysis {
        refine: None,
        starts: 16,
    };
    let r = sweep::run(
        &Duffing,
        &Settings::default(),
        &[line],
        Direction::Up,
        analysis,
        0,
    );
    assert_eq!(r.attractors.len(), r.records.len());
    assert_eq!(r.starts.len(), 16 * 61);
    let many: Vec<f64> = r
        .records
        .iter()
        .zip(&r.attractors)
        .filter(|(_, a)| a.0 > 1)
        .map(|(c, _)| c.params.omega)
        .collect();
    assert!(
        r.attractors.iter().all(|a| a.0 <= 2 && a.1 == 1),
        "{:?}",
        r.attractors
    );
    // Every grid point strictly inside the window (with a margin for the
    // 1 % of first-harmonic balance) has two attractors; none outside.
    for c in &r.records {
        let w = c.params.omega;
        if w > lo + 0.02 && w < hi - 0.02 {
            assert!(many.contains(&w), "ω = {w}: {many:?}");
        }
        if w < lo - 0.02 || w > hi + 0.02 {
            assert!(!many.contains(&w), "ω = {w}: {many:?}");
        }
    }
    let windows: Vec<_> = r.windows.iter().filter(|w| w.source == "starts").collect();
    assert_eq!(windows.len(), 1, "{:#?}", r.windows);
    assert!(
        r.windows.iter().all(|w| w.source == "starts"),
        "no down-sweep, no sweep window"
    );
    let w = windows[0];
    assert!(
        (w.omega_lo - lo).abs() < 0.03 && (w.omega_hi - hi).abs() < 0.03,
        "{w:?}"
    );
    let (big, small) = (w.up.x_rms.max(w.down.x_rms), w.up.x_rms.min(w.down.x_rms));
    assert!(big > 2.0 * small, "two branches: {w:?}");
    assert!(w.confirmed, "{w:?}");
    // Each start row knows its point and label.
    assert!(
        r.starts
            .iter()
            .all(|s| s.found.label == -1 || (1..=2).contains(&s.found.label))
    );
}

#[test]
fn starts_do_not_change_the_sweep_and_do_not_depend_on_threads() {
    let line = duffing_line(0, DUFFING, 1.1, 1.3, 9);
    let run = |starts, threads| {
        sweep::run(
            &Duffing,
            &Settings::default(),
            std::slice::from_ref(&line),
            Direction::Both,
            Analysis {
                refine: None,
                starts,
            },
            threads,
        )
    };
    let plain = run(0, 1);
    let one = run(8, 1);
    let two = run(8, 2);
    assert!(plain.attractors.is_empty() && plain.starts.is_empty());
    for (a, b) in plain.records.iter().zip(&one.records) {
        assert_eq!(bits(a), bits(b));
    }
    assert_eq!(one.attractors, two.attractors);
    let key = |r: &SweepResult<DuffingParams>| -> Vec<(u64, u32, u32, i64, u64)> {
        r.starts
            .iter()
            .map(|s| {
                (
                    s.group,
                    s.point,
                    s.start,
                    s.found.label,
                    s.found.record.x_rms.to_bits(),
                )
            })
            .collect()
    };
    assert_eq!(key(&one), key(&two));
    let sweep_windows = |r: &SweepResult<DuffingParams>| -> Vec<(f64, f64)> {
        r.windows
            .iter()
            .filter(|w| w.source == "sweeps")
            .map(|w| (w.omega_lo, w.omega_hi))
            .collect()
    };
    assert_eq!(sweep_windows(&plain), sweep_windows(&one));
}

#[test]
fn jump_table_is_stable_when_the_step_is_halved() {
    let coarse = duffing_sweep(61);
    let fine = duffing_sweep(121);
    assert_eq!(coarse.jumps.len(), fine.jumps.len());
    for (c, f) in coarse.jumps.iter().zip(&fine.jumps) {
        assert_eq!((c.direction, &c.changed), (f.direction, &f.changed));
        assert!(
            (c.omega_jump - f.omega_jump).abs() < 1e-3,
            "{} vs {}",
            c.omega_jump,
            f.omega_jump
        );
    }
}

fn bits<P>(r: &CaseRecord<P>) -> Vec<u64> {
    let mut v: Vec<u64> = [
        r.x_mean, r.x_rms, r.x_std, r.x_min, r.x_max, r.lyap_1, r.lyap_2, r.x_end, r.v_end,
    ]
    .iter()
    .map(|x| x.to_bits())
    .collect();
    v.extend([r.period as u64, r.steps, r.rejected, r.index as u64]);
    v.extend(r.strobe.iter().flat_map(|s| [s.0.to_bits(), s.1.to_bits()]));
    v
}

#[test]
fn lanes_holding_chains_give_the_rows_of_each_chain_alone() {
    let lines: Vec<_> = [0.3, 0.4, 0.5]
        .iter()
        .enumerate()
        .map(|(i, &g)| {
            duffing_line(
                i as u64,
                DuffingParams {
                    gamma: g,
                    ..DUFFING
                },
                1.0,
                1.4,
                9,
            )
        })
        .collect();
    let s = Settings::default();
    let together = sweep::run(
        &Duffing,
        &s,
        &lines,
        Direction::Both,
        Analysis::default(),
        2,
    );
    for l in &lines {
        let alone = sweep::run(
            &Duffing,
            &s,
            std::slice::from_ref(l),
            Direction::Both,
            Analysis::default(),
            1,
        );
        let mine: Vec<_> = together
            .records
            .iter()
            .filter(|r| r.chain / 2 == l.id)
            .collect();
        assert_eq!(mine.len(), alone.records.len());
        for (a, b) in mine.iter().zip(&alone.records) {
            assert_eq!(bits(a), bits(b), "line {} index {}", l.id, a.index);
        }
    }
}

/// A scan analyses the lines of a wave in groups as they finish (on a
/// worker that has no chain left); merged, the groups' results are those
/// of all lines analysed at once: refined jumps, windows and their
/// confirmation, starts and attractor labels.
#[test]
fn lines_analysed_apart_and_merged_equal_analysed_together() {
    let lines: Vec<_> = [0.3, 0.5, 0.6]
        .iter()
        .enumerate()
        .map(|(i, &g)| {
            let p = DuffingParams {
                gamma: g,
                ..DUFFING
            };
            duffing_line(i as u64, p, 0.9, 1.6, 15)
        })
        .collect();
    let s = Settings::default();
    let analysis = Analysis {
        refine: Some(1e-3),
        starts: 2,
    };
    let run = |lines: &[Line<DuffingParams>], threads| {
        sweep::run(&Duffing, &s, lines, Direction::Both, analysis, threads)
    };
    let together = run(&lines, 2);
    // Apart, in another order than the lines'.
    let merged = SweepResult::merge(
        [2, 0, 1]
            .iter()
            .map(|&i| run(std::slice::from_ref(&lines[i]), 1))
            .collect(),
    );
    assert!(together.jumps.len() >= 2 && together.windows.len() >= 2);
    assert!(together.refine_cases > 0 && !together.starts.is_empty());
    assert_eq!(merged.jumps, together.jumps);
    assert_eq!(merged.windows, together.windows);
    assert_eq!(merged.refine_cases, together.refine_cases);
    assert_eq!(merged.attractors, together.attractors);
    let records = |r: &SweepResult<DuffingParams>| {
        r.records
            .iter()
            .map(|x| (x.chain, bits(x)))
            .collect::<Vec<_>>()
    };
    assert_eq!(records(&merged), records(&together));
    let starts = |r: &SweepResult<DuffingParams>| {
        r.starts
            .iter()
            .map(|x| {
                let f = &x.found;
                let at = (x.group, x.point, x.start, f.label);
                (at, f.x0.to_bits(), f.v0.to_bits(), bits(&f.record))
            })
            .collect::<Vec<_>>()
    };
    assert_eq!(starts(&merged), starts(&together));
}

/// One row of a reference sweep CSV.
struct RefRow {
    direction: String,
    omega: f64,
    x_rms: f64,
    regime: String,
    period: u32,
    class: String,
}

fn reference(file: &str) -> Vec<RefRow> {
    let text = std::fs::read_to_string(format!("{}/tests/data/{file}", env!("CARGO_MANIFEST_DIR")))
        .expect("reference sweep");
    text.lines()
        .skip(1)
        .map(|l| {
            let c: Vec<&str> = l.split(',').collect();
            RefRow {
                direction: c[0].into(),
                omega: c[1].parse().unwrap(),
                x_rms: c[3].parse().unwrap(),
                regime: c[7].into(),
                period: c[8].parse().unwrap(),
                class: c[12].into(),
            }
        })
        .collect()
}

/// Run the reference's sweep (relative form, sine STE, ω = 0.01 … 1 step
/// 0.005, from the static deflection) and compare point by point away from
/// bifurcations, as the reference's README asks.
fn check_reference(file: &str, f_p: f64) {
    let rows = reference(file);
    let p = Params {
        f_p,
        ..Params::paper()
    };
    let gear = Gear::new(Form::Relative, Ste::Sine, [&p]);
    let line = Line {
        id: 0,
        value: f_p,
        points: (0..199)
            .map(|i| Params {
                omega: 0.01 + 0.005 * i as f64,
                ..p.clone()
            })
            .collect(),
        start: None,
    };
    let r = sweep::run(
        &gear,
        &Settings::default(),
        &[line],
        Direction::Both,
        Analysis::default(),
        0,
    );
    let (mut compared, mut coexisting) = (0, 0);
    for dir in ["up", "down"] {
        let refs: Vec<&RefRow> = rows.iter().filter(|r| r.direction == dir).collect();
        let got: Vec<_> = r
            .records
            .iter()
            .filter(|c| lines::direction_of(c.chain) == dir)
            .collect();
        assert_eq!(refs.len(), got.len());
        let sig = |r: &RefRow| (r.regime.clone(), r.period, r.class.clone());
        for (k, (want, have)) in refs.iter().zip(&got).enumerate() {
            assert!((want.omega - have.params.omega).abs() < 1e-9);
            // Within ±0.01 of a bifurcation (a change of the reference's
            // signature) an independent implementation may differ; so may
            // a chaotic point next to a crisis (x_rms jumping by more than
            // the chaotic tolerance to a neighbour): at ω = 0.93 of the
            // light-load up-sweep x_rms flips between ≈ 1.24 and ≈ 1.34
            // with the tolerance, for plain and crossing-aware DP5 alike.
            let near =
                (k.saturating_sub(2)..(k + 3).min(refs.len())).any(|j| sig(refs[j]) != sig(want));
            let jump = |j: usize| {
                j > 0
                    && j < refs.len()
                    && (refs[j].x_rms - refs[j - 1].x_rms).abs() > 0.05 * refs[j].x_rms
            };
            let near = near || (want.class == "chaotic" && (jump(k) || jump(k + 1)));
            if near {
                continue;
            }
            let ctx = format!("{file} {dir} ω = {}", want.omega);
            // A stable periodic orbit where the reference is chaotic: the
            // two attractors coexist, and a sweep may follow either, if the
            // orbit holds from its own end state over a fresh transient and
            // record. At ω = 0.935–0.95 of the light-load up-sweep a
            // period-3 orbit does, next to the chaotic attractor (11 % of a
            // 24 × 24 basin grid at 0.94).
            if want.class == "chaotic" && have.class == Class::Periodic {
                let start = Some((have.x_end, have.v_end));
                let chain = single(0, have.params.clone(), start);
                let again = &run_rel::<f64>(&Settings::default(), &[chain], 1)[0];
                assert_eq!(
                    (again.class, again.period),
                    (have.class, have.period),
                    "{ctx}: the periodic orbit does not hold"
                );
                assert!(rel_err(again.x_rms, have.x_rms) < 1e-6, "{ctx}");
                coexisting += 1;
                continue;
            }
            compared += 1;
            assert_eq!(have.regime.as_str(), want.regime, "{ctx}");
            assert_eq!(have.period, want.period, "{ctx}");
            assert_eq!(have.class.as_str(), want.class, "{ctx}");
            let tol = if want.class == "periodic" { 1e-4 } else { 0.05 };
            assert!(
                (have.x_rms - want.x_rms).abs() <= tol * want.x_rms,
                "{ctx}: {} vs {}",
                have.x_rms,
                want.x_rms
            );
        }
    }
    assert!(
        compared + coexisting > 300,
        "{compared} points compared, {coexisting} on a coexisting orbit"
    );
    assert!(coexisting <= 6, "{coexisting} points on a coexisting orbit");
}

#[test]
fn reference_sweep_paper_preset() {
    check_reference("paper_fp2.csv", 2.0);
}

#[test]
fn reference_sweep_light_load() {
    // The reference's light load is mean load 0.3 exactly: f_p = 0.3 / 1.75.
    check_reference("paper_light_fp0.171.csv", 0.3 / 1.75);
}

/// Windows are confirmed by observing both states again, from end states
/// of the default scan's sweeps: a chaotic attractor seen twice
/// (f_p = 0.141, ω = 0.992), transient chaos that falls onto the period-2
/// orbit (0.141, 0.998), and a slow transient read as quasi-periodic beside
/// the period-12 orbit it reaches (0.141, 0.87) are not windows; the
/// chaotic attractor beside the period-9 orbit (0.161, 0.898) is. (Each
/// verdict was checked by 3,000 + 400 periods from both states.)
#[test]
fn windows_are_confirmed_by_observing_both_states_again() {
    use gearscan::analysis::windows::confirm;
    use std::sync::atomic::AtomicBool;
    // (f_p, ω, up-sweep end state, down-sweep end state, a window).
    type State = (f64, f64);
    let cases: [(f64, f64, State, State, bool); 4] = [
        (
            0.141,
            0.992,
            (-2.0130660133436193, 0.7696114789816166),
            (0.2284343179431212, 0.2904699373730904),
            false,
        ),
        (
            0.141,
            0.998,
            (-1.9345282194497124, 0.7531622967828457),
            (1.0434799462625033, 0.25452095649990525),
            false,
        ),
        (
            0.141,
            0.87,
            (-1.4065105325349303, -0.018162129849118223),
            (-1.4065251026523216, -0.018157088635398305),
            false,
        ),
        (
            0.161,
            0.898,
            (-1.2404435491544346, -0.06672648993883612),
            (-0.8297974813885715, -0.031189059374945816),
            true,
        ),
    ];
    let points: Vec<Params> = cases
        .iter()
        .map(|&(f_p, omega, ..)| {
            crate::common::params("paper-light", &[("f_p", f_p), ("omega", omega)])
        })
        .collect();
    let gear = Gear::new(Form::Relative, Ste::Sine, &points);
    // Each state as a record one period on, where `confirm` starts from.
    let chains: Vec<_> = cases
        .iter()
        .zip(&points)
        .enumerate()
        .flat_map(|(i, (c, p))| {
            [
                crate::common::single(2 * i as u64, p.clone(), Some(c.2)),
                crate::common::single(2 * i as u64 + 1, p.clone(), Some(c.3)),
            ]
        })
        .collect();
    let records = gearscan::engine::batch::collect::<gearscan::lanes::Wide, _>(
        &gear,
        &crate::common::settings(0, 1),
        &chains,
        0,
    );
    let pairs: Vec<_> = records.chunks(2).map(|r| (&r[0], &r[1])).collect();
    let stop = AtomicBool::new(false);
    let got = confirm(&gear, &Settings::default(), &pairs, 0, &stop).expect("not stopped");
    let want: Vec<bool> = cases.iter().map(|c| c.4).collect();
    assert_eq!(got, want);
    // Independent of the thread count.
    assert_eq!(
        confirm(&gear, &Settings::default(), &pairs, 1, &stop),
        Some(want)
    );
}
