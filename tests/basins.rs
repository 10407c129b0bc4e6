//! Basins of attraction, label continuation, and the `basin` and
//! `bifurcation` commands.

use std::collections::{BTreeMap, BTreeSet};

use gearscan::analysis::basin::{self, Basin, BasinOptions, IcGrid};
use gearscan::engine::batch::{Periods, Settings};
use gearscan::io::parquet::read_table;
use gearscan::models::duffing::{Duffing, DuffingParams};
use gearscan::models::gear::{Form, Gear, Params, Ste};
use gearscan::plan::range::Range;

use crate::common::{check_tables, floats, fresh, gearscan, ints, scenario, stdout, strs, uints};

/// The hardening Duffing oscillator with a hysteresis window
/// ω ∈ (1.171, 1.263) by harmonic balance.
fn duffing(omega: f64) -> DuffingParams {
    DuffingParams {
        omega,
        delta: 0.1,
        alpha: 1.0,
        beta: 0.05,
        gamma: 0.5,
    }
}

fn grid(lo: f64, hi: f64, n: usize) -> IcGrid {
    let r = Range {
        start: lo,
        stop: hi,
        count: n,
    };
    IcGrid { x0: r, v0: r }
}

/// The attractors of a basin by descending x_rms, as (x_rms, fraction).
fn by_size<P>(b: &Basin<P>) -> Vec<(f64, f64)> {
    let mut v: Vec<(f64, f64)> = b
        .attractors
        .iter()
        .map(|a| (a.record.x_rms, b.fraction(a.label)))
        .collect();
    v.sort_by(|a, b| b.0.total_cmp(&a.0));
    v
}

#[test]
fn duffing_window_has_two_attractors_with_stable_fractions() {
    let opts = BasinOptions::new(&Settings::default());
    let p = duffing(1.22);
    let fractions: Vec<Vec<(f64, f64)>> = [20, 40]
        .iter()
        .map(|&n| {
            let b = basin::basin(&Duffing, &opts, &p, &grid(-5.0, 5.0, n).points(), 0);
            assert_eq!(b.attractors.len(), 2, "{n}×{n}: {:?}", by_size(&b));
            assert_eq!(b.unsettled(), 0, "{n}×{n}");
            for a in &b.attractors {
                assert_eq!(a.period, 1, "{n}×{n}: label {}", a.label);
                assert_eq!(a.record.period, 1);
                assert!(a.record.lyap_1 < 0.0);
            }
            let labels: Vec<i64> = b.outcomes.iter().map(|o| o.label).collect();
            assert!(labels.iter().all(|&l| l == 1 || l == 2));
            // Labels are numbered by first appearance in start order.
            assert_eq!(labels[0], 1);
            by_size(&b)
        })
        .collect();
    let (coarse, fine) = (&fractions[0], &fractions[1]);
    // The two branches of the frequency response: large and small amplitude.
    assert!(coarse[0].0 > 2.0 * coarse[1].0, "{coarse:?}");
    for (c, f) in coarse.iter().zip(fine) {
        assert!((c.0 - f.0).abs() < 1e-6, "same attractor: {c:?} vs {f:?}");
        assert!((c.1 - f.1).abs() < 0.05, "fractions {coarse:?} vs {fine:?}");
        assert!(
            c.1 > 0.05 && c.1 < 0.95,
            "both basins are sizeable: {coarse:?}"
        );
    }
}

/// The paper-light preset with f_p = 1/7, where ω = 0.85 has a period-3 orbit.
fn period_3_case() -> Params {
    let mut p = Params::preset("paper-light").unwrap();
    p.set("f_p", 0.14285714285714285).unwrap();
    p.omega = 0.85;
    p
}

/// The orbit's three strobe points.
const P3: [(f64, f64); 3] = [
    (1.1370967675149, 0.3681936443524821),
    (-1.455896599601486, 0.7385656443068941),
    (-1.3455956718596613, 0.021484022016006476),
];

#[test]
fn period_3_orbit_phases_get_one_label() {
    let p = period_3_case();
    let model = Gear::new(Form::Relative, Ste::Sine, [&p]);
    let mut opts = BasinOptions::new(&Settings::default());
    opts.settings.transient = Periods::Fixed(0);
    let b = basin::basin(&model, &opts, &p, &P3, 0);
    let labels: Vec<i64> = b.outcomes.iter().map(|o| o.label).collect();
    assert_eq!(labels, [1, 1, 1], "{:?}", b.outcomes);
    assert_eq!(b.attractors.len(), 1);
    let a = &b.attractors[0];
    assert_eq!((a.period, a.count, a.ic), (3, 3, 0));
    assert_eq!(a.orbit.len(), 3);
    // The orbit is the three points, in some cyclic order.
    for q in P3 {
        let d = a
            .orbit
            .iter()
            .map(|o| (o.0 - q.0).abs().max((o.1 - q.1).abs()))
            .fold(f64::INFINITY, f64::min);
        assert!(d < 1e-5, "{q:?} not on {:?}", a.orbit);
    }
}

#[test]
fn labels_do_not_depend_on_the_thread_count() {
    let mut p = Params::preset("paper-light").unwrap();
    p.omega = 0.78;
    let model = Gear::new(Form::Relative, Ste::Sine, [&p]);
    let opts = BasinOptions::new(&Settings::default());
    let g = IcGrid {
        x0: Range {
            start: -2.0,
            stop: 5.0,
            count: 14,
        },
        v0: Range {
            start: -3.0,
            stop: 3.0,
            count: 13,
        },
    };
    let one = basin::basin(&model, &opts, &p, &g.points(), 1);
    let two = basin::basin(&model, &opts, &p, &g.points(), 2);
    assert_eq!(one.outcomes, two.outcomes);
    assert_eq!(one.attractors.len(), 2, "upper period 1 and lower period 2");
    assert_eq!(one.attractors.len(), two.attractors.len());
    for (a, b) in one.attractors.iter().zip(&two.attractors) {
        assert_eq!(
            (a.label, a.period, a.count, a.ic),
            (b.label, b.period, b.count, b.ic)
        );
        assert_eq!(a.orbit, b.orbit);
        assert_eq!(a.record.x_rms.to_bits(), b.record.x_rms.to_bits());
    }
    let mut periods: Vec<u32> = one.attractors.iter().map(|a| a.period).collect();
    periods.sort();
    assert_eq!(periods, [1, 2]);
}

#[test]
fn continuation_keeps_the_label_of_each_branch() {
    let opts = BasinOptions::new(&Settings::default());
    let points: Vec<DuffingParams> = [1.19, 1.21, 1.23, 1.25].map(duffing).to_vec();
    let starts = grid(-5.0, 5.0, 16).points();
    let mut bs: Vec<Basin<DuffingParams>> = points
        .iter()
        .map(|p| basin::basin(&Duffing, &opts, p, &starts, 0))
        .collect();
    // Make the local labels disagree: swap 1 and 2 at every other ω.
    for b in bs.iter_mut().skip(1).step_by(2) {
        let swap = |l: i64| if l > 0 { 3 - l } else { l };
        b.outcomes.iter_mut().for_each(|o| o.label = swap(o.label));
        b.attractors
            .iter_mut()
            .for_each(|a| a.label = swap(a.label));
        b.attractors.sort_by_key(|a| a.label);
    }
    gearscan::analysis::basin::continue_labels(&mut bs, opts.match_tol);
    let big = |b: &Basin<DuffingParams>| {
        let a = b
            .attractors
            .iter()
            .max_by(|a, c| a.record.x_rms.total_cmp(&c.record.x_rms))
            .unwrap();
        a.label
    };
    for b in &bs {
        assert_eq!(b.attractors.len(), 2, "ω = {}", b.params.omega);
        assert_eq!(
            big(b),
            big(&bs[0]),
            "large branch at ω = {}",
            b.params.omega
        );
        let labels: Vec<i64> = b.attractors.iter().map(|a| a.label).collect();
        assert_eq!(labels, [1, 2], "ω = {}", b.params.omega);
        // Outcomes follow their attractors.
        for a in &b.attractors {
            assert_eq!(b.outcomes[a.ic].label, a.label);
        }
    }
    // The same through the library call that runs all points together in
    // lanes: identical outcomes (and the same labels after continuation).
    let again = basin::basins(&Duffing, &opts, &points, &starts, 0);
    for (a, b) in again.iter().zip(&bs) {
        assert_eq!(a.outcomes, b.outcomes, "ω = {}", a.params.omega);
        assert_eq!(big(a), big(b));
    }
    // An attractor that continues none gets a fresh label, never reused.
    let mut far = bs[1].clone();
    for a in &mut far.attractors {
        a.orbit.iter_mut().for_each(|p| p.0 += 100.0);
    }
    let mut seq = vec![bs[0].clone(), far, bs[2].clone()];
    gearscan::analysis::basin::continue_labels(&mut seq, opts.match_tol);
    let labels =
        |b: &Basin<DuffingParams>| b.attractors.iter().map(|a| a.label).collect::<Vec<_>>();
    assert_eq!(labels(&seq[1]), [3, 4]);
    assert_eq!(labels(&seq[2]), [5, 6]);
}

#[test]
fn basin_command_writes_basins_and_attractors() {
    let dir = fresh("cli-basin");
    let d = dir.to_str().unwrap();
    let text = stdout(&[
        "basin",
        "--preset",
        "paper-light",
        "--omega",
        "0.78",
        "--x0",
        "-2:5:9",
        "--v0",
        "-3:3:8",
        "--out",
        d,
    ]);
    assert!(text.contains("72 initial conditions"), "{text}");
    assert!(text.contains("cases/s"), "{text}");
    check_tables(&dir, &["basins", "attractors"], None);
    // 72 starts, two labels, none unsettled.
    let basins = read_table(&dir, "basins").unwrap();
    let labels = ints(&basins, "label");
    let distinct: BTreeSet<i64> = labels.iter().copied().collect();
    assert_eq!(
        (labels.len(), distinct.len(), labels.iter().all(|&l| l > 0)),
        (72, 2, true),
        "{labels:?}"
    );
    // By period: the upper period-1 orbit first, then the lower period 2.
    let attractors = read_table(&dir, "attractors").unwrap();
    let period = uints(&attractors, "period");
    let round2 = |x: f64| (x * 100.0).round() / 100.0;
    let mut rows: Vec<(u64, f64)> = period
        .iter()
        .zip(floats(&attractors, "x_rms"))
        .map(|(&p, &x)| (p, round2(x)))
        .collect();
    rows.sort_by_key(|r| r.0);
    assert!(
        rows.first() == Some(&(1, 3.16)) && rows.contains(&(2, 1.08)),
        "(period, x_rms): {rows:?}"
    );
    // The fractions add up to one, the counts to the starts, and each orbit
    // has one point a period.
    let fractions: f64 = floats(&attractors, "basin_fraction").iter().sum();
    let counts: u64 = uints(&attractors, "count").iter().sum();
    let orbits_fit = strs(&attractors, "orbit_x")
        .iter()
        .zip(&period)
        .all(|(o, &p)| {
            serde_json::from_str::<Vec<f64>>(o)
                .expect("a JSON array")
                .len() as u64
                == p
        });
    assert_eq!(
        ((fractions * 1e9).round() / 1e9, counts, orbits_fit),
        (1.0, 72, true)
    );
    // The default grid is sized to the response; the directory must be new.
    let out = gearscan()
        .args(["basin", "--omega", "0.78", "--out", d])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn basin_command_across_omega_continues_labels() {
    let dir = fresh("cli-basin-range");
    let d = dir.to_str().unwrap();
    stdout(&[
        "basin",
        "--preset",
        "paper-light",
        "--omega",
        "0.77:0.79:3",
        "--x0",
        "-2:5:8",
        "--v0",
        "-3:3:6",
        "--out",
        d,
    ]);
    check_tables(&dir, &["basins", "attractors"], None);
    // The upper period-1 branch keeps one label across ω, as does the lower
    // one: (period = 1, distinct labels, rows) by group.
    let attractors = read_table(&dir, "attractors").unwrap();
    let mut groups: BTreeMap<bool, (BTreeSet<i64>, usize)> = BTreeMap::new();
    for (&p, &l) in uints(&attractors, "period")
        .iter()
        .zip(ints(&attractors, "label"))
    {
        let g = groups.entry(p == 1).or_default();
        g.0.insert(l);
        g.1 += 1;
    }
    let groups: Vec<(bool, usize, usize)> = groups
        .into_iter()
        .map(|(one, (labels, n))| (one, labels.len(), n))
        .collect();
    assert_eq!(groups, [(false, 1, 3), (true, 1, 3)]);
    let basins = read_table(&dir, "basins").unwrap();
    let omega = floats(&basins, "omega");
    let omegas: BTreeSet<u64> = omega.iter().map(|w| w.to_bits()).collect();
    assert_eq!((omega.len(), omegas.len()), (144, 3));
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn bifurcation_command_writes_its_tables() {
    let dir = fresh("cli-bif");
    let d = dir.to_str().unwrap();
    let text = stdout(&[
        "bifurcation",
        "--preset",
        "paper-light",
        "--omega",
        "0.76:0.82:7",
        "--samples",
        "24",
        "--out",
        d,
    ]);
    assert!(text.contains("period changes"), "{text}");
    // The lower branch doubles on the down-sweep side before chaos.
    assert!(text.contains("2 → 4") || text.contains("4 → 2"), "{text}");
    check_tables(&dir, &["cases", "strobe", "jumps", "windows"], None);
    // 24 samples at each of the 7 ω, both directions.
    let strobe = read_table(&dir, "strobe").unwrap();
    let omega = floats(&strobe, "omega");
    let omegas: BTreeSet<u64> = omega.iter().map(|w| w.to_bits()).collect();
    assert_eq!((omega.len(), omegas.len()), (336, 7));
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn diverging_starts_are_unsettled_and_nothing_aborts() {
    // ω = 2 lies in the parametric instability of the paper preset: every
    // start grows without bound, including the one that sizes the grid.
    let mut s = scenario("paper", 2.0);
    s.settings.transient = Periods::Fixed(20);
    s.settings.record = Periods::Fixed(8);
    let mut spec = gearscan::jobs::basin::Spec::new(Range::single(2.0));
    spec.x0 = Some(Range::parse("x0", "-3:3:4").unwrap());
    spec.rounds = 2;
    let dir = fresh("diverging");
    let r = gearscan::jobs::basin::job(&s, &spec, &dir, 0).unwrap();
    // The v0 axis fell back to [−4, 4] (no response to size it by).
    assert_eq!(
        (r.grid.v0.start, r.grid.v0.stop, r.grid.v0.count),
        (-4.0, 4.0, 4)
    );
    let b = &r.basins[0];
    assert_eq!(b.outcomes.len(), 16);
    assert!(b.attractors.is_empty());
    assert_eq!(b.unsettled(), 16);
    // Growing cases either diverge or, still bounded after two rounds, look
    // chaotic until their observation diverges and drops the label.
    assert!(
        b.outcomes
            .iter()
            .all(|o| o.label == gearscan::analysis::labels::UNSETTLED),
        "{:?}",
        b.outcomes
    );
    check_tables(&dir, &["basins", "attractors"], None);
    std::fs::remove_dir_all(&dir).unwrap();
}
