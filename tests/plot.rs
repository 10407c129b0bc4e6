//! `gearscan plot`: the figures of small result directories are valid PNGs
//! of the requested size with something drawn on them, and bad directories
//! give one-line errors with exit code 2.

use std::fs::File;
use std::io::BufReader;
use std::path::Path;

use gearscan::analysis::continuation::{Bifurcation, BifurcationKind, BranchPoint};
use gearscan::engine::record::Regime;
use gearscan::io::schema::bifurcations::write_bifurcations;
use gearscan::io::schema::branches::write_branches;
use gearscan::io::table::Metadata;
use gearscan::models::gear::Params;

use crate::common::{check_tables, fresh, gearscan, stdout};

/// Run gearscan with `args`, expecting exit code 2; returns stderr.
fn fails(args: &[&str]) -> String {
    let out = gearscan().args(args).output().expect("runs");
    let err = String::from_utf8(out.stderr).expect("utf-8");
    assert_eq!(out.status.code(), Some(2), "gearscan {args:?}: {err}");
    assert_eq!(err.trim_end().lines().count(), 1, "one line: {err}");
    err
}

/// Decode the PNG at `path`: (width, height, RGB(A) pixels as rows of RGB).
fn decode(path: &Path) -> (u32, u32, Vec<[u8; 3]>) {
    let file = File::open(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let decoder = png::Decoder::new(BufReader::new(file));
    let mut reader = decoder
        .read_info()
        .unwrap_or_else(|e| panic!("{}: not a PNG: {e}", path.display()));
    let mut buf = vec![0; reader.output_buffer_size().expect("a size")];
    let info = reader.next_frame(&mut buf).expect("a frame");
    let channels = match info.color_type {
        png::ColorType::Rgb => 3,
        png::ColorType::Rgba => 4,
        other => panic!("{}: unexpected colour type {other:?}", path.display()),
    };
    assert_eq!(info.bit_depth, png::BitDepth::Eight);
    let px = buf[..info.buffer_size()]
        .chunks_exact(channels)
        .map(|c| [c[0], c[1], c[2]])
        .collect();
    (info.width, info.height, px)
}

/// Check that `dir/plots/<file>` exist for `files`, are `w × h` PNGs, and
/// are not blank: some pixels are drawn and the grey levels vary.
fn check_figures(plots: &Path, files: &[&str], (w, h): (u32, u32)) {
    for f in files {
        let path = plots.join(f);
        let (pw, ph, px) = decode(&path);
        assert_eq!((pw, ph), (w, h), "{f}: size");
        let grey: Vec<f64> = px
            .iter()
            .map(|p| (f64::from(p[0]) + f64::from(p[1]) + f64::from(p[2])) / 3.0)
            .collect();
        let mean = grey.iter().sum::<f64>() / grey.len() as f64;
        let var = grey.iter().map(|g| (g - mean).powi(2)).sum::<f64>() / grey.len() as f64;
        let drawn = px.iter().filter(|p| **p != [255, 255, 255]).count() as f64 / px.len() as f64;
        assert!(var > 100.0, "{f}: pixel variance {var}: blank?");
        assert!(drawn > 0.02, "{f}: only {:.3} of the pixels drawn", drawn);
        let colours = px.iter().filter(|p| p[0] != p[1] || p[1] != p[2]).count();
        assert!(colours > 100, "{f}: no colour ({colours} coloured pixels)");
    }
    let mut found: Vec<String> = std::fs::read_dir(plots)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    found.sort();
    let mut want: Vec<String> = files.iter().map(|f| f.to_string()).collect();
    want.sort();
    assert_eq!(found, want, "exactly the expected files, no temporary ones");
}

/// Integration flags that keep the test runs short.
const QUICK: [&str; 4] = ["--transient", "40", "--record", "16"];

#[test]
fn a_sweep_gives_its_response_curve_and_bifurcation_diagram() {
    let dir = fresh("sweep");
    let d = dir.to_str().unwrap();
    let mut args = vec![
        "sweep",
        "--preset",
        "paper-light",
        "--omega",
        "0.7:0.86:9",
        "--refine",
        "off",
        "--quiet",
        "--out",
        d,
    ];
    args.extend(QUICK);
    stdout(&args);
    let text = stdout(&["plot", d, "--width", "640", "--height", "420"]);
    assert!(
        text.contains("response.png") && text.contains("bifurcation.png"),
        "{text}"
    );
    check_figures(
        &dir.join("plots"),
        &["response.png", "bifurcation.png"],
        (640, 420),
    );

    // The tables read back through the crate's own types.
    let cases = gearscan::io::parquet::read_table(&dir, "cases").unwrap();
    let names: Vec<&str> = cases.iter().map(|c| c.name.as_str()).collect();
    assert_eq!(names[..3], ["line", "direction", "chain"]);
    assert_eq!(cases[0].values.len(), 18, "9 ω × 2 directions");
    let meta = gearscan::io::parquet::read_metadata(&dir, "cases").unwrap();
    let scenario = &meta
        .iter()
        .find(|(k, _)| k == "gearscan.scenario")
        .unwrap()
        .1;
    assert!(scenario.contains("\"name\":\"paper-light\""), "{scenario}");

    // --out elsewhere, default size.
    let elsewhere = fresh("sweep-figs");
    stdout(&["plot", d, "--out", elsewhere.to_str().unwrap()]);
    check_figures(&elsewhere, &["response.png", "bifurcation.png"], (960, 640));
    let _ = std::fs::remove_dir_all(&dir);
    let _ = std::fs::remove_dir_all(&elsewhere);
}

#[test]
fn a_scan_of_two_lines_gives_maps() {
    let dir = fresh("scan");
    let d = dir.to_str().unwrap();
    let mut args = vec![
        "sweep",
        "--preset",
        "paper-light",
        "--omega",
        "0.7:0.9:6",
        "--line",
        "f_p",
        "--values",
        "0.161:0.181:2",
        "--refine",
        "off",
        "--quiet",
        "--out",
        d,
    ];
    args.extend(QUICK);
    stdout(&args);
    stdout(&["plot", d, "--width", "500", "--height", "360"]);
    let files = [
        "response-line-00.png",
        "response-line-01.png",
        "map-regime.png",
        "map-class.png",
        "map-period.png",
        "map-lyap_1.png",
        "bifurcation-line-00.png",
        "bifurcation-line-01.png",
    ];
    check_figures(&dir.join("plots"), &files, (500, 360));
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_trace_and_a_basin_give_their_figures() {
    let dir = fresh("trace");
    let d = dir.to_str().unwrap();
    let mut args = vec![
        "trace",
        "--preset",
        "paper-light",
        "--omega",
        "0.8",
        "--periods",
        "0:6",
        "--out",
        d,
    ];
    args.extend(QUICK);
    stdout(&args);
    stdout(&["plot", d, "--width", "480", "--height", "360"]);
    check_figures(
        &dir.join("plots"),
        &["time-series.png", "phase-portrait.png", "poincare.png"],
        (480, 360),
    );

    let basin = fresh("basin");
    let b = basin.to_str().unwrap();
    stdout(&[
        "basin",
        "--preset",
        "paper-light",
        "--omega",
        "0.78",
        "--x0",
        "-4:4:6",
        "--v0",
        "-4:4:6",
        "--transient",
        "30",
        "--record",
        "16",
        "--out",
        b,
    ]);
    stdout(&["plot", b, "--width", "480", "--height", "360"]);
    check_figures(&basin.join("plots"), &["basin.png"], (480, 360));
    let _ = std::fs::remove_dir_all(&dir);
    let _ = std::fs::remove_dir_all(&basin);
}

#[test]
fn bad_directories_are_one_line_errors() {
    let missing = fresh("missing");
    let err = fails(&["plot", missing.to_str().unwrap()]);
    assert!(err.contains("does not exist"), "{err}");

    let empty = fresh("empty");
    std::fs::create_dir_all(&empty).unwrap();
    let err = fails(&["plot", empty.to_str().unwrap()]);
    assert!(err.contains("is empty"), "{err}");

    let other = fresh("other");
    std::fs::create_dir_all(other.join("notes")).unwrap();
    std::fs::write(other.join("readme.txt"), "not a result").unwrap();
    let err = fails(&["plot", other.to_str().unwrap()]);
    assert!(err.contains("not a gearscan result"), "{err}");

    let file = other.join("readme.txt");
    let err = fails(&["plot", file.to_str().unwrap()]);
    assert!(err.contains("not a directory"), "{err}");

    let broken = fresh("broken");
    std::fs::create_dir_all(broken.join("cases")).unwrap();
    std::fs::write(broken.join("cases/part-0.parquet"), "not parquet").unwrap();
    let err = fails(&["plot", broken.to_str().unwrap()]);
    assert!(err.contains("part-0.parquet"), "{err}");

    let err = fails(&["plot", broken.to_str().unwrap(), "--width", "10"]);
    assert!(err.contains("--width"), "{err}");
    for d in [empty, other, broken] {
        let _ = std::fs::remove_dir_all(d);
    }
}

/// The gear model's metadata for synthetic tables of scenario `name`.
fn gear_meta(name: &str) -> Metadata {
    Metadata {
        scenario_json: format!(r#"{{"name":"{name}","form":"relative","ste":"sine"}}"#),
        harmonics: 1,
        labels: vec![("form", "relative".into()), ("ste", "sine".into())],
    }
}

/// An S-shaped branch of 81 points over t ∈ [−2, 2]: ω = 0.75 + 0.02 (t³ −
/// 3t), x_rms = 2 − t/2 (upper part t < −1, middle −1 < t < 1, lower part
/// t > 1), at load `f_p`; `stable(t)` says which points are stable.
fn s_curve(f_p: f64, stable: impl Fn(f64) -> bool) -> Vec<BranchPoint<Params>> {
    (0..81u32)
        .map(|k| {
            let t = -2.0 + 0.05 * f64::from(k);
            let params = Params {
                omega: 0.75 + 0.02 * (t * t * t - 3.0 * t),
                f_p,
                ..Params::paper()
            };
            let mu = if stable(t) { 0.5 } else { 1.5 };
            BranchPoint {
                branch: 0,
                index: k,
                arclength: t,
                params,
                period: 1,
                stable: stable(t),
                multipliers: [(mu, 0.0), (0.1, 0.0)],
                det_residual: 1e-12,
                newton_iterations: 3,
                x_rms: 2.0 - 0.5 * t,
                x_min: 0.5,
                x_max: 3.0,
                regime: Regime::NoImpact,
                u0: (1.0, 0.0),
            }
        })
        .collect()
}

/// A bifurcation of `kind` at (ω, f_p) with x_rms `x`.
fn bif(kind: BifurcationKind, omega: f64, f_p: f64, x: f64) -> Bifurcation<Params> {
    Bifurcation {
        branch: 0,
        kind,
        params: Params {
            omega,
            f_p,
            ..Params::paper()
        },
        period: 1,
        x_rms: x,
        x_min: 0.5,
        x_max: 3.0,
        multipliers: [(1.0, 0.0), (0.1, 0.0)],
        u0: (1.0, 0.0),
        arclength: 0.0,
        edge: f64::NAN,
        child: None,
    }
}

/// The S-curve's two folds, at t = ∓1.
fn folds(f_p: f64) -> Vec<Bifurcation<Params>> {
    vec![
        bif(BifurcationKind::Fold, 0.79, f_p, 2.5),
        bif(BifurcationKind::Fold, 0.71, f_p, 1.5),
    ]
}

/// Pixels of exactly colour `c` in `path`.
fn count(path: &Path, c: [u8; 3]) -> usize {
    decode(path).2.iter().filter(|p| **p == c).count()
}

#[test]
fn branches_are_drawn_solid_where_stable_and_dashed_where_not() {
    use gearscan::plot::{Options, plot};
    const BRANCH: [u8; 3] = [20, 20, 20];
    const FOLD: [u8; 3] = [255, 127, 14];
    let size = (640, 420);
    // Stability: the S-curve's middle unstable, all stable, all unstable;
    // the last without its bifurcations table.
    // (name, stability by curve parameter, with a bifurcations table)
    type Case = (&'static str, fn(f64) -> bool, bool);
    let cases: [Case; 4] = [
        ("mixed", |t| t.abs() > 1.001, true),
        ("stable", |_| true, true),
        ("unstable", |_| false, true),
        ("no-bifurcations", |t| t.abs() > 1.001, false),
    ];
    let mut pixels = Vec::new();
    for (name, stable, with_bifs) in cases {
        let dir = fresh(&format!("branches-{name}"));
        let m = gear_meta("s-curve");
        write_branches(&dir, "part-00000", &s_curve(0.1, stable), &m, "omega").unwrap();
        if with_bifs {
            write_bifurcations(&dir, "part-00000", &folds(0.1), &m, "omega").unwrap();
            check_tables(&dir, &["branches", "bifurcations"], None);
        }
        let o = Options {
            out: None,
            width: size.0,
            height: size.1,
        };
        let done = plot(&dir, &o).unwrap();
        assert_eq!(done.figures.len(), 1, "{name}: {:?}", done.figures);
        let fig = &done.figures[0];
        assert_eq!(fig.path, dir.join("plots/branches.png"));
        if with_bifs {
            check_figures(&dir.join("plots"), &["branches.png"], size);
        } else {
            // One black curve, nothing coloured: a valid PNG, not blank.
            let (w, h, px) = decode(&fig.path);
            assert_eq!((w, h), size);
            let drawn = px.iter().filter(|p| **p != [255, 255, 255]).count();
            assert!(drawn > px.len() / 50, "{name}: {drawn} pixels drawn");
        }
        let points = match name {
            "stable" => "81 stable, 0 unstable points",
            "unstable" => "0 stable, 81 unstable points",
            _ => "40 stable, 41 unstable points",
        };
        assert!(fig.what.contains(points), "{name}: {}", fig.what);
        assert_eq!(fig.what.contains("2 fold"), with_bifs, "{}", fig.what);
        let png = dir.join("plots/branches.png");
        pixels.push((count(&png, BRANCH), count(&png, FOLD)));
        let _ = std::fs::remove_dir_all(&dir);
    }
    let [mixed, stable, unstable, bare] = [pixels[0], pixels[1], pixels[2], pixels[3]];
    // Dashes leave gaps: the more of the curve unstable, the fewer pixels
    // of its colour; but the unstable parts are drawn.
    assert!(
        stable.0 > mixed.0 && mixed.0 > unstable.0,
        "branch pixels: stable {stable:?}, mixed {mixed:?}, unstable {unstable:?}"
    );
    let ratio = unstable.0 as f64 / stable.0 as f64;
    assert!((0.3..0.8).contains(&ratio), "dashed / solid {ratio}");
    // The folds are marked (and in the legend), nothing orange without them.
    assert_eq!(bare.1, 0, "fold colour without bifurcations");
    assert!(mixed.1 > 80, "fold markers: {} pixels", mixed.1);
    assert!(
        bare.0 >= mixed.0,
        "the markers cover the curve, never add to it"
    );
}

#[test]
fn branches_over_a_scan_and_bifurcations_on_its_maps() {
    let dir = fresh("branch-scan");
    let d = dir.to_str().unwrap();
    let mut args = vec![
        "sweep",
        "--preset",
        "paper-light",
        "--omega",
        "0.7:0.9:6",
        "--line",
        "f_p",
        "--values",
        "0.161:0.181:2",
        "--refine",
        "off",
        "--quiet",
        "--out",
        d,
    ];
    args.extend(QUICK);
    stdout(&args);
    let size = ("500", "360");
    let before = fresh("branch-scan-before");
    let b = before.to_str().unwrap();
    stdout(&["plot", d, "--width", size.0, "--height", size.1, "--out", b]);
    // One continued branch on the first line, the two lines' folds and a
    // period doubling between them.
    let m = gear_meta("paper-light");
    write_branches(
        &dir,
        "part-00000",
        &s_curve(0.161, |t| t.abs() > 1.001),
        &m,
        "omega",
    )
    .unwrap();
    let mut bifs = folds(0.161);
    bifs.extend(folds(0.181));
    bifs.push(bif(BifurcationKind::PeriodDoubling, 0.8, 0.171, 1.0));
    bifs.push(bif(BifurcationKind::Grazing, 0.78, 0.171, 1.0));
    write_bifurcations(&dir, "part-00000", &bifs, &m, "omega").unwrap();
    let text = stdout(&["plot", d, "--width", size.0, "--height", size.1]);
    assert!(text.contains("branches.png"), "{text}");
    let files = [
        "response-line-00.png",
        "response-line-01.png",
        "map-regime.png",
        "map-class.png",
        "map-period.png",
        "map-lyap_1.png",
        "bifurcation-line-00.png",
        "bifurcation-line-01.png",
        "branches.png",
    ];
    check_figures(&dir.join("plots"), &files, (500, 360));
    let o = gearscan::plot::Options {
        out: Some(fresh("branch-scan-again")),
        width: 500,
        height: 360,
    };
    let done = gearscan::plot::plot(&dir, &o).unwrap();
    let what = |f: &str| {
        done.figures
            .iter()
            .find(|g| g.path.ends_with(f))
            .map(|g| g.what.clone())
            .unwrap_or_default()
    };
    assert!(
        what("branches.png").contains("over the sweeps"),
        "{}",
        what("branches.png")
    );
    // Folds and the period doubling on the maps; the grazing is not.
    assert!(
        what("map-class.png").contains("5 bifurcations"),
        "{}",
        what("map-class.png")
    );
    // λ₁'s blue–white–red map has no orange of its own: only the markers'.
    let lyap = |p: &Path| count(&p.join("map-lyap_1.png"), [255, 127, 14]);
    assert_eq!(lyap(&before), 0);
    assert!(
        lyap(&dir.join("plots")) > 60,
        "{}",
        lyap(&dir.join("plots"))
    );
    for p in [dir, before, o.out.unwrap()] {
        let _ = std::fs::remove_dir_all(p);
    }
}
