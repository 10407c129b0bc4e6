//! `gearscan plot`: the figures of small result directories are valid PNGs
//! of the requested size with something drawn on them, and bad directories
//! give one-line errors with exit code 2.

use std::fs::File;
use std::io::BufReader;
use std::path::Path;

use crate::common::{fresh, gearscan, stdout};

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
