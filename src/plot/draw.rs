//! What every figure shares: the canvas, the font, colours, axis labels,
//! hand-drawn legends and the PNG file.

use std::fs::{self, File};
use std::io::BufWriter;
use std::path::Path;
use std::sync::Once;

use plotters::coord::Shift;
use plotters::prelude::*;

use crate::error::{Error, Result};

/// A drawing area on the bitmap canvas.
pub type Area<'a> = DrawingArea<BitMapBackend<'a>, Shift>;
/// What drawing code returns (plotters' errors, boxed).
pub type DrawResult = std::result::Result<(), Box<dyn std::error::Error>>;

/// DejaVu Sans (Bitstream Vera license, `assets/DejaVuSans-LICENSE.txt`).
static FONT: &[u8] = include_bytes!("../../assets/DejaVuSans.ttf");
/// The family name every text style uses.
pub const FAMILY: &str = "sans-serif";

/// Axis labels, as docs/MODEL.md names and scales the quantities.
pub const OMEGA: &str = "ω (mesh frequency / ω_n)";
pub const X_RMS: &str = "x_rms (/ half-backlash b)";
pub const X: &str = "x (/ half-backlash b)";
pub const X_STROBE: &str = "x at t₀ + kT (/ half-backlash b)";
pub const XD: &str = "x′ (/ b·ω_n)";
pub const TIME: &str = "t (time × ω_n)";
pub const X0: &str = "initial x₀ (/ half-backlash b)";
pub const V0: &str = "initial x′₀ (/ b·ω_n)";

/// The axis label of line parameter `p`.
pub fn param_label(p: &str) -> String {
    match p {
        "f_p" => "f_p (mean load)".into(),
        "a" => "a (parabolic STE coefficient)".into(),
        "xi" => "ξ (damping ratio)".into(),
        "k_a1" => "k_a1 (mesh-stiffness fluctuation)".into(),
        "e_r1" => "e_r1 (sine STE amplitude / b)".into(),
        _ => p.to_string(),
    }
}

/// Up-sweeps, down-sweeps, and independent (grid) cases.
pub const UP: RGBColor = RGBColor(31, 119, 180);
pub const DOWN: RGBColor = RGBColor(214, 39, 40);
pub const GRID: RGBColor = RGBColor(44, 160, 44);
/// Coexistence windows.
pub const WINDOW: RGBColor = RGBColor(255, 215, 120);
/// The backlash band |x| ≤ 1.
pub const BAND: RGBColor = RGBColor(225, 225, 225);
/// Missing or unsettled.
pub const NONE: RGBColor = RGBColor(90, 90, 90);

/// Ten distinct colours (matplotlib's tab10) for categories.
pub const PALETTE: [RGBColor; 10] = [
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
    RGBColor(214, 39, 40),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(188, 189, 34),
    RGBColor(23, 190, 207),
    RGBColor(127, 127, 127),
];

/// The colour of category `i`.
pub fn category(i: usize) -> RGBColor {
    PALETTE[i % PALETTE.len()]
}

/// Diverging blue–white–red colour of `t` ∈ [−1, 1] (0 is white).
pub fn diverging(t: f64) -> RGBColor {
    let t = t.clamp(-1.0, 1.0);
    let (end, s) = if t < 0.0 {
        ((33.0, 102.0, 172.0), -t)
    } else {
        ((178.0, 24.0, 43.0), t)
    };
    let mix = |e: f64| (255.0 + (e - 255.0) * s).round() as u8;
    RGBColor(mix(end.0), mix(end.1), mix(end.2))
}

/// Font sizes for a canvas of height `h`.
pub struct Fonts {
    pub title: f64,
    pub label: f64,
    pub tick: f64,
}

impl Fonts {
    pub fn for_height(h: u32) -> Self {
        let base = (f64::from(h) / 40.0).clamp(14.0, 40.0);
        Fonts {
            title: base * 1.25,
            label: base,
            tick: base * 0.85,
        }
    }
}

fn register() {
    static ONCE: Once = Once::new();
    ONCE.call_once(|| {
        // A font that does not parse would be a broken build, caught by the tests.
        let _ = plotters::style::register_font(FAMILY, FontStyle::Normal, FONT);
    });
}

/// Draw with `f` on a white canvas of `size` and write it to `path` as a PNG
/// (under a hidden temporary name, then renamed).
pub fn render(
    path: &Path,
    size: (u32, u32),
    f: impl FnOnce(&Area<'_>) -> DrawResult,
) -> Result<()> {
    register();
    let fail = |why: String| Error::Write {
        path: path.to_path_buf(),
        why,
    };
    let (w, h) = size;
    let mut buf = vec![255u8; w as usize * h as usize * 3];
    {
        let root = BitMapBackend::with_buffer(&mut buf, size).into_drawing_area();
        root.fill(&WHITE).map_err(|e| fail(e.to_string()))?;
        f(&root).map_err(|e| fail(format!("drawing: {e}")))?;
        root.present().map_err(|e| fail(e.to_string()))?;
    }
    let tmp = crate::io::temp::path_for(path);
    let written = write_png(&tmp, size, &buf)
        .and_then(|()| fs::rename(&tmp, path).map_err(|e| e.to_string()));
    if let Err(why) = written {
        let _ = fs::remove_file(&tmp);
        return Err(fail(why));
    }
    Ok(())
}

/// The tEXt chunk every figure carries, so that a later `gearscan plot`
/// knows the file as its own and may replace it ([`is_ours`]).
const MARK_KEY: &str = "Software";
const MARK: &str = "gearscan plot";

/// True when `path` is a PNG that gearscan drew (it carries [`MARK`]).
pub fn is_ours(path: &Path) -> bool {
    let Ok(file) = File::open(path) else {
        return false;
    };
    let Ok(reader) = png::Decoder::new(std::io::BufReader::new(file)).read_info() else {
        return false;
    };
    reader
        .info()
        .uncompressed_latin1_text
        .iter()
        .any(|t| t.keyword == MARK_KEY && t.text == MARK)
}

fn write_png(path: &Path, (w, h): (u32, u32), rgb: &[u8]) -> std::result::Result<(), String> {
    let file = File::create(path).map_err(|e| e.to_string())?;
    let mut enc = png::Encoder::new(BufWriter::new(file), w, h);
    enc.set_color(png::ColorType::Rgb);
    enc.set_depth(png::BitDepth::Eight);
    enc.set_compression(png::Compression::High);
    enc.add_text_chunk(MARK_KEY.into(), MARK.into())
        .map_err(|e| e.to_string())?;
    let mut writer = enc.write_header().map_err(|e| e.to_string())?;
    writer.write_image_data(rgb).map_err(|e| e.to_string())?;
    writer.finish().map_err(|e| e.to_string())
}

/// The figure's title across the top (lines after the first, smaller);
/// returns the area below it.
pub fn title<'a>(
    root: &Area<'a>,
    text: &str,
) -> std::result::Result<Area<'a>, Box<dyn std::error::Error>> {
    use plotters::style::text_anchor::{HPos, Pos, VPos};
    let (w, h) = root.dim_in_pixel();
    let fonts = Fonts::for_height(h.max(400));
    let lines: Vec<&str> = text.lines().collect();
    let band = (fonts.title * 1.9 + fonts.tick * 1.5 * (lines.len().max(1) - 1) as f64) as u32;
    let (top, rest) = root.split_vertically(band);
    let mut y = fonts.title * 0.95;
    for (i, line) in lines.iter().enumerate() {
        let size = if i == 0 { fonts.title } else { fonts.tick };
        let style = TextStyle::from((FAMILY, size).into_font())
            .color(&BLACK)
            .pos(Pos::new(HPos::Center, VPos::Center));
        top.draw_text(&fit(line, w, size), &style, ((w / 2) as i32, y as i32))?;
        y += if i == 0 {
            fonts.title * 0.9 + fonts.tick * 0.5
        } else {
            fonts.tick * 1.5
        };
    }
    Ok(rest)
}

/// `text` cut with an ellipsis to about `width` pixels at font `size`.
pub fn fit(text: &str, width: u32, size: f64) -> String {
    let max = (f64::from(width) / (size * 0.55)) as usize;
    if text.chars().count() <= max || max < 4 {
        return text.to_string();
    }
    let mut s: String = text.chars().take(max - 1).collect();
    s.push('…');
    s
}

/// One entry of a hand-drawn legend.
pub struct Entry {
    pub color: RGBColor,
    pub text: String,
    /// A filled square (true) or a short line.
    pub filled: bool,
}

/// A legend as a column of entries in `area` (a strip beside a chart).
pub fn legend(area: &Area<'_>, heading: &str, entries: &[Entry], size: f64) -> DrawResult {
    let (w, _) = area.dim_in_pixel();
    let line = (size * 1.5) as i32;
    let font = (FAMILY, size).into_font();
    let mut y = line;
    if !heading.is_empty() {
        area.draw_text(
            heading,
            &TextStyle::from(font.clone()).color(&BLACK),
            (8, y - line / 2),
        )?;
        y += line;
    }
    let sq = (size * 0.8) as i32;
    for e in entries {
        let top = y - line / 2;
        if e.filled {
            area.draw(&Rectangle::new(
                [(8, top), (8 + sq, top + sq)],
                e.color.filled(),
            ))?;
            area.draw(&Rectangle::new(
                [(8, top), (8 + sq, top + sq)],
                BLACK.stroke_width(1),
            ))?;
        } else {
            area.draw(&PathElement::new(
                vec![(6, top + sq / 2), (10 + sq, top + sq / 2)],
                e.color.stroke_width(3),
            ))?;
        }
        // Lines after the first are continuation lines of the same entry.
        for (k, text) in e.text.lines().enumerate() {
            let text = fit(text, w.saturating_sub(sq as u32 + 16), size);
            let dy = k as i32 * (size * 1.2) as i32;
            area.draw_text(
                &text,
                &TextStyle::from(font.clone()).color(&BLACK),
                (14 + sq, top + dy),
            )?;
        }
        y += line + (e.text.lines().count().max(1) as i32 - 1) * (size * 1.2) as i32;
    }
    Ok(())
}

/// The largest magnitude an axis end may have: a span between two such
/// ends is still a finite number, so ticks and pixel positions stay finite.
pub const AXIS_LIMIT: f64 = f64::MAX / 4.0;

/// The range of a chart axis from `lo` to `hi` as plotters can draw it:
/// both ends finite and within ±[`AXIS_LIMIT`], `lo < hi` (an empty or
/// NaN range becomes one around its end). Every chart is built on these,
/// so no value, however large, gives plotters an infinite span to tick.
pub fn axis(lo: f64, hi: f64) -> std::ops::Range<f64> {
    let fix = |v: f64, or: f64| {
        if v.is_nan() {
            or
        } else {
            v.clamp(-AXIS_LIMIT, AXIS_LIMIT)
        }
    };
    let (lo, hi) = (fix(lo, 0.0), fix(hi, 1.0));
    if lo < hi {
        return lo..hi;
    }
    let d = lo.abs().max(1.0) * 0.1;
    if lo + d <= AXIS_LIMIT {
        lo..lo + d
    } else {
        lo - d..lo
    }
}

/// A range covering `values` (finite ones), padded by `pad` of its span,
/// never empty, its ends within ±[`AXIS_LIMIT`] (values beyond are clipped).
pub fn span(values: impl IntoIterator<Item = f64>, pad: f64) -> (f64, f64) {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for v in values {
        if v.is_finite() {
            lo = lo.min(v);
            hi = hi.max(v);
        }
    }
    if !lo.is_finite() {
        return (0.0, 1.0);
    }
    let (lo, hi) = (
        lo.clamp(-AXIS_LIMIT, AXIS_LIMIT),
        hi.clamp(-AXIS_LIMIT, AXIS_LIMIT),
    );
    let d = hi - lo;
    // A span below 1e-4 of the values' size is integration noise around one
    // value (such as the strobe samples of a periodic orbit): show the value.
    let size = lo.abs().max(hi.abs()).max(1.0);
    let (a, b) = if d < 1e-4 * size {
        let mid = 0.5 * (lo + hi);
        (mid - 0.1 * size, mid + 0.1 * size)
    } else {
        (lo - pad * d, hi + pad * d)
    };
    (
        a.clamp(-AXIS_LIMIT, AXIS_LIMIT),
        b.clamp(-AXIS_LIMIT, AXIS_LIMIT),
    )
}

/// Cell edges around sorted grid `values`: halfway between neighbours, half
/// a step beyond the ends.
pub fn edges(values: &[f64]) -> Vec<f64> {
    let n = values.len();
    if n == 0 {
        return Vec::new();
    }
    if n == 1 {
        let d = values[0].abs().max(1.0) * 0.05;
        return vec![values[0] - d, values[0] + d];
    }
    let mut e = Vec::with_capacity(n + 1);
    e.push(values[0] - 0.5 * (values[1] - values[0]));
    for w in values.windows(2) {
        e.push(0.5 * (w[0] + w[1]));
    }
    e.push(values[n - 1] + 0.5 * (values[n - 1] - values[n - 2]));
    e
}

/// The sorted distinct finite values of `v`.
pub fn distinct(v: impl IntoIterator<Item = f64>) -> Vec<f64> {
    let mut d: Vec<f64> = v.into_iter().filter(|x| x.is_finite()).collect();
    d.sort_by(f64::total_cmp);
    d.dedup();
    d
}

/// Index of `x` in sorted `grid` (the nearest value).
pub fn index_of(grid: &[f64], x: f64) -> usize {
    match grid.binary_search_by(|g| g.total_cmp(&x)) {
        Ok(i) => i,
        Err(0) => 0,
        Err(i) if i >= grid.len() => grid.len() - 1,
        Err(i) => {
            if x - grid[i - 1] < grid[i] - x {
                i - 1
            } else {
                i
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cell_edges_and_indices() {
        assert_eq!(edges(&[0.0, 1.0, 3.0]), [-0.5, 0.5, 2.0, 4.0]);
        assert_eq!(index_of(&[0.0, 1.0, 3.0], 2.1), 2);
        assert_eq!(index_of(&[0.0, 1.0, 3.0], -5.0), 0);
        assert_eq!(distinct([2.0, f64::NAN, 1.0, 2.0]), [1.0, 2.0]);
        assert_eq!(span([1.0, 3.0], 0.0), (1.0, 3.0));
        let (lo, hi) = span([4.0, 4.0 + 1e-9], 0.1);
        assert!(
            (lo - 3.6).abs() < 1e-6 && (hi - 4.4).abs() < 1e-6,
            "{lo} {hi}"
        );
        assert_eq!(diverging(0.0), RGBColor(255, 255, 255));
        assert_eq!(
            axis(f64::NEG_INFINITY, f64::INFINITY),
            -AXIS_LIMIT..AXIS_LIMIT
        );
        assert_eq!(axis(f64::NAN, f64::NAN), 0.0..1.0);
        let r = axis(f64::MAX, f64::MAX);
        assert!(r.start < r.end && r.end <= AXIS_LIMIT, "{r:?}");
        for vals in [[-1.7e308, 1.7e308], [1.7e308, 1.7e308], [-f64::MAX, 0.0]] {
            let (lo, hi) = span(vals, 0.1);
            assert!(lo < hi && (hi - lo).is_finite(), "{vals:?}: {lo} {hi}");
        }
    }
}
