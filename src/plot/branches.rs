//! Branches of periodic orbits (`branches`, `bifurcations`): x_rms against
//! the continuation parameter, one curve per branch in index order, stable
//! parts solid and unstable parts dashed, the folds, period doublings and
//! grazings marked, over the sweep's cases when the directory has them.
//! The fold and period-doubling points are also what the maps overlay
//! ([`bifurcation_points`]).

use plotters::element::ComposedElement;
use plotters::prelude::*;

use super::draw::{self, Area, DrawResult, FAMILY, Fonts};
use super::sweep::{Dir, Sweep};
use super::{Figs, Results, Table};
use crate::error::Result;
use crate::io::parquet;
use crate::io::schema::branches::PARAMETER_KEY;

/// What happens at a row of `bifurcations` (its `kind` column).
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
pub enum Kind {
    Fold,
    PeriodDoubling,
    Grazing,
}

impl Kind {
    /// Every kind, in legend order.
    pub const ALL: [Kind; 3] = [Kind::Fold, Kind::PeriodDoubling, Kind::Grazing];

    /// The kind named `s` in the table (`fold`, `period_doubling`,
    /// `grazing`); `None` for a name this version does not know.
    pub fn parse(s: &str) -> Option<Kind> {
        match s {
            "fold" => Some(Kind::Fold),
            "period_doubling" => Some(Kind::PeriodDoubling),
            "grazing" => Some(Kind::Grazing),
            _ => None,
        }
    }

    /// The legend's name.
    pub fn label(self) -> &'static str {
        match self {
            Kind::Fold => "fold",
            Kind::PeriodDoubling => "period doubling",
            Kind::Grazing => "grazing",
        }
    }

    /// The marker's fill (outlined in black, so it shows on any map cell).
    pub fn color(self) -> RGBColor {
        match self {
            Kind::Fold => RGBColor(255, 127, 14),
            Kind::PeriodDoubling => RGBColor(44, 160, 44),
            Kind::Grazing => RGBColor(227, 119, 194),
        }
    }

    /// The marker's outline around its centre, `r` pixels across half:
    /// a diamond (fold), a triangle (period doubling), a square (grazing).
    pub fn shape(self, r: i32) -> Vec<(i32, i32)> {
        match self {
            Kind::Fold => vec![(0, -r), (r, 0), (0, r), (-r, 0)],
            Kind::PeriodDoubling => vec![(-r, r * 4 / 5), (r, r * 4 / 5), (0, -r)],
            Kind::Grazing => {
                let s = r * 3 / 4;
                vec![(-s, -s), (s, -s), (s, s), (-s, s)]
            }
        }
    }
}

/// A bifurcation marker: a white halo, the shape, its outline.
pub type Marker<C, DB> = ComposedElement<
    C,
    DB,
    Polygon<(i32, i32)>,
    ComposedElement<(i32, i32), DB, Polygon<(i32, i32)>, PathElement<(i32, i32)>>,
>;

/// The marker of `kind` at `at` (chart or pixel coordinates), `r` pixels
/// across half: filled with the kind's colour, outlined in black, on a
/// white halo, so that it shows on any map cell (the fold's orange is also
/// the double-sided regime's).
pub fn marker<C, DB: DrawingBackend>(at: C, kind: Kind, r: i32) -> Marker<C, DB> {
    let shape = kind.shape(r);
    let halo = kind.shape(r + 3);
    let mut outline = shape.clone();
    outline.push(shape[0]);
    EmptyElement::at(at)
        + Polygon::new(halo, WHITE.filled())
        + Polygon::new(shape, kind.color().filled())
        + PathElement::new(outline, BLACK.stroke_width(1))
}

/// The rows of `bifurcations` as (kind, `x`, `y`) for two of its columns,
/// those of kinds in `kinds` with both values finite; empty when the
/// directory has no `bifurcations` table or the table lacks `x` or `y`.
pub fn bifurcation_points(
    r: &Results,
    x: &str,
    y: &str,
    kinds: &[Kind],
) -> Result<Vec<(Kind, f64, f64)>> {
    if !r.has("bifurcations") {
        return Ok(Vec::new());
    }
    let t = r.table("bifurcations")?;
    if !(t.has(x) && t.has(y)) {
        return Ok(Vec::new());
    }
    let (kind, xs, ys) = (t.strs("kind")?, t.f64s(x)?, t.f64s(y)?);
    Ok((0..t.rows)
        .filter_map(|i| {
            let k = Kind::parse(&kind[i]).filter(|k| kinds.contains(k))?;
            (xs[i].is_finite() && ys[i].is_finite()).then_some((k, xs[i], ys[i]))
        })
        .collect())
}

/// The continuation parameter of `table`'s files: the footer's
/// [`PARAMETER_KEY`] (or `parameter`), else the scenario's
/// `continuation.parameter`, else `omega`; a name that is not a column of
/// the table falls back to `omega`.
pub fn parameter(r: &Results, table: &'static str, t: &Table) -> Result<String> {
    let kv = parquet::read_metadata(&r.dir, table)?;
    let named = [PARAMETER_KEY, "parameter"]
        .iter()
        .find_map(|key| kv.iter().find(|(k, _)| k == key).map(|(_, v)| v.clone()))
        .or_else(|| {
            r.scenario["continuation"]["parameter"]
                .as_str()
                .map(str::to_string)
        });
    Ok(named.filter(|p| t.has(p)).unwrap_or_else(|| "omega".into()))
}

/// One row of `branches`, as the figure needs it.
#[derive(Clone, Copy, Debug)]
struct Point {
    index: u64,
    p: f64,
    x_rms: f64,
    stable: bool,
}

/// The branches' colours, by branch rank: none of the sweeps' blue and
/// red, nor the markers' orange, green and pink.
const COLORS: [RGBColor; 6] = [
    RGBColor(20, 20, 20),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(23, 190, 207),
    RGBColor(188, 189, 34),
    RGBColor(127, 127, 127),
];

/// The colour of the branch of rank `i`.
pub fn branch_color(i: usize) -> RGBColor {
    COLORS[i % COLORS.len()]
}

/// Dash and gap lengths of unstable parts, in pixels.
const DASH: (i32, i32) = (8, 6);

/// The polylines of one branch (points in index order), each with its
/// stability: a run of stable points is one solid polyline, a run of
/// unstable ones one dashed polyline, and where the stability changes
/// between two points the curve changes style half-way between them.
/// Non-finite points break the curve.
fn pieces(points: &[Point]) -> Vec<(bool, Vec<(f64, f64)>)> {
    let mut out: Vec<(bool, Vec<(f64, f64)>)> = Vec::new();
    let mut prev: Option<Point> = None;
    for &q in points {
        if !(q.p.is_finite() && q.x_rms.is_finite()) {
            prev = None;
            continue;
        }
        let here = (q.p, q.x_rms);
        match prev {
            None => out.push((q.stable, vec![here])),
            Some(a) if a.stable == q.stable => {
                if let Some(last) = out.last_mut() {
                    last.1.push(here);
                }
            }
            Some(a) => {
                let mid = (0.5 * (a.p + q.p), 0.5 * (a.x_rms + q.x_rms));
                if let Some(last) = out.last_mut() {
                    last.1.push(mid);
                }
                out.push((q.stable, vec![mid, here]));
            }
        }
        prev = Some(q);
    }
    out
}

/// Draw `branches.png` from the `branches` table (and `bifurcations`),
/// with the cases of `sweep` underneath when it is a sweep over the
/// continuation parameter ω.
pub fn figures(r: &Results, sweep: Option<&Sweep>, figs: &mut Figs) -> Result<()> {
    let t = r.table("branches")?;
    let param = parameter(r, "branches", &t)?;
    let (branch, index) = (t.u64s("branch")?, t.u64s("index")?);
    let (p, x_rms, stable) = (t.f64s(&param)?, t.f64s("x_rms")?, t.bools("stable")?);
    let mut ids = draw::distinct(branch.iter().map(|&b| b as f64));
    ids.dedup();
    let mut curves: Vec<Vec<Point>> = vec![Vec::new(); ids.len()];
    for i in 0..t.rows {
        let k = draw::index_of(&ids, branch[i] as f64);
        curves[k].push(Point {
            index: index[i],
            p: p[i],
            x_rms: x_rms[i],
            stable: stable[i],
        });
    }
    for c in &mut curves {
        c.sort_by_key(|q| q.index);
    }
    let finite = |q: &&Point| q.p.is_finite() && q.x_rms.is_finite();
    let shown: Vec<&Point> = curves.iter().flatten().filter(finite).collect();
    if shown.is_empty() {
        return Ok(());
    }
    let bifs = bifurcation_points(r, &param, "x_rms", &Kind::ALL)?;
    // The sweep's cases on the branches' lines, when the sweep is over the
    // continuation parameter.
    let cases: Vec<(Dir, f64, f64)> = match sweep {
        Some(s) if param == "omega" && !s.grid => {
            let on: Vec<f64> = match &s.param {
                Some(lp) if t.has(lp) => draw::distinct(t.f64s(lp)?),
                _ => Vec::new(),
            };
            let near = |v: f64| {
                on.is_empty() || on.iter().any(|&w| (v - w).abs() <= 1e-9 * w.abs().max(1.0))
            };
            s.cases
                .iter()
                .filter(|c| c.status == "ok" && c.x_rms.is_finite() && c.omega.is_finite())
                .filter(|c| near(s.lines[c.line].value))
                .map(|c| (c.dir, c.omega, c.x_rms))
                .collect()
        }
        _ => Vec::new(),
    };
    let n_stable = shown.iter().filter(|q| q.stable).count();
    let mut what = format!(
        "x_rms against {param} along {} branch{} ({n_stable} stable, {} unstable points)",
        ids.len(),
        if ids.len() == 1 { "" } else { "es" },
        shown.len() - n_stable
    );
    for k in Kind::ALL {
        let n = bifs.iter().filter(|b| b.0 == k).count();
        if n > 0 {
            what.push_str(&format!(", {n} {}", k.label()));
        }
    }
    if !cases.is_empty() {
        what.push_str(", over the sweeps");
    }
    let mut title = format!("Periodic orbits: {}", r.describe());
    title.push_str("\nsolid: stable, dashed: unstable");
    if ids.len() > 1 {
        title.push_str(", one colour per branch");
    }
    if !cases.is_empty() {
        title.push_str(", dots: sweeps");
    }
    figs.draw("branches.png", what, |root| {
        let area = draw::title(root, &title)?;
        chart(&area, &param, &curves, &bifs, &cases)
    })
}

/// The branch chart in `area`.
fn chart(
    area: &Area<'_>,
    param: &str,
    curves: &[Vec<Point>],
    bifs: &[(Kind, f64, f64)],
    cases: &[(Dir, f64, f64)],
) -> DrawResult {
    let (_, h) = area.dim_in_pixel();
    let f = Fonts::for_height(h);
    let xs = curves
        .iter()
        .flatten()
        .map(|q| q.p)
        .chain(bifs.iter().map(|b| b.1))
        .chain(cases.iter().map(|c| c.1));
    let (x0, x1) = draw::span(xs, 0.02);
    let ymax = curves
        .iter()
        .flatten()
        .map(|q| q.x_rms)
        .chain(bifs.iter().map(|b| b.2))
        .chain(cases.iter().map(|c| c.2))
        .filter(|v| v.is_finite())
        .fold(0.0f64, f64::max)
        .max(1e-9);
    let (y0, y1) = (0.0, ymax * 1.08);
    let xlabel = if param == "omega" {
        draw::OMEGA.to_string()
    } else {
        draw::param_label(param)
    };
    let mut c = ChartBuilder::on(area)
        .margin(8)
        .x_label_area_size((f.label * 2.8) as u32)
        .y_label_area_size((f.label * 3.6) as u32)
        .build_cartesian_2d(draw::axis(x0, x1), draw::axis(y0, y1))?;
    c.configure_mesh()
        .x_desc(xlabel.as_str())
        .y_desc(draw::X_RMS)
        .label_style((FAMILY, f.tick))
        .axis_desc_style((FAMILY, f.label))
        .max_light_lines(1)
        .light_line_style(RGBColor(242, 242, 242))
        .draw()?;

    // The sweeps underneath, as small dots.
    for d in [Dir::Down, Dir::Up] {
        let pts: Vec<(f64, f64)> = cases
            .iter()
            .filter(|k| k.0 == d && k.2 <= y1)
            .map(|k| (k.1, k.2))
            .collect();
        if pts.is_empty() {
            continue;
        }
        let col = d.color().mix(0.7);
        c.draw_series(pts.iter().map(|&p| Circle::new(p, 2, col.filled())))?
            .label(d.name())
            .legend(move |(x, y)| Circle::new((x + 9, y), 3, col.filled()));
    }

    let mut labelled = (false, false);
    for (rank, curve) in curves.iter().enumerate() {
        let col = branch_color(rank);
        let style = col.stroke_width(2);
        for (stable, pts) in pieces(curve) {
            if pts.len() < 2 {
                // A lone point: a dot, hollow when unstable.
                let dot = if stable {
                    Circle::new(pts[0], 3, col.filled())
                } else {
                    Circle::new(pts[0], 3, col.stroke_width(1))
                };
                c.draw_series([dot])?;
                continue;
            }
            let legend_col = branch_color(0);
            if stable {
                let drawn = c.draw_series(LineSeries::new(pts, style))?;
                if !labelled.0 {
                    drawn.label("stable").legend(move |(x, y)| {
                        PathElement::new(vec![(x, y), (x + 18, y)], legend_col.stroke_width(2))
                    });
                    labelled.0 = true;
                }
            } else {
                let drawn = c.draw_series(DashedLineSeries::new(pts, DASH.0, DASH.1, style))?;
                if !labelled.1 {
                    drawn.label("unstable").legend(move |(x, y)| {
                        let s = legend_col.stroke_width(2);
                        EmptyElement::at((x, y))
                            + PathElement::new(vec![(0, 0), (6, 0)], s)
                            + PathElement::new(vec![(11, 0), (18, 0)], s)
                    });
                    labelled.1 = true;
                }
            }
        }
    }

    for k in Kind::ALL {
        let pts: Vec<(f64, f64)> = bifs
            .iter()
            .filter(|b| b.0 == k && b.2 <= y1)
            .map(|b| (b.1, b.2))
            .collect();
        if pts.is_empty() {
            continue;
        }
        c.draw_series(pts.iter().map(|&p| marker(p, k, 7)))?
            .label(k.label())
            .legend(move |(x, y)| marker((x + 9, y), k, 6));
    }
    // The legend in the corner with the fewest points (a box of 30 % of
    // the width and 25 % of the height, about the legend's size).
    let all: Vec<(f64, f64)> = curves
        .iter()
        .flatten()
        .map(|q| (q.p, q.x_rms))
        .chain(bifs.iter().map(|b| (b.1, b.2)))
        .chain(cases.iter().map(|k| (k.1, k.2)))
        .collect();
    let corner = |right: bool, upper: bool| {
        let near = |v: f64, lo: f64, hi: f64, far: bool, size: f64| {
            let t = (v - lo) / (hi - lo);
            if far { t > 1.0 - size } else { t < size }
        };
        all.iter()
            .filter(|p| near(p.0, x0, x1, right, 0.3) && near(p.1, y0, y1, upper, 0.25))
            .count()
    };
    let position = [
        (SeriesLabelPosition::UpperRight, corner(true, true)),
        (SeriesLabelPosition::UpperLeft, corner(false, true)),
        (SeriesLabelPosition::LowerLeft, corner(false, false)),
        (SeriesLabelPosition::LowerRight, corner(true, false)),
    ]
    .into_iter()
    .min_by_key(|c| c.1)
    .map_or(SeriesLabelPosition::UpperRight, |c| c.0);
    c.configure_series_labels()
        .position(position)
        .label_font((FAMILY, f.tick))
        .background_style(WHITE.mix(0.85))
        .border_style(RGBColor(160, 160, 160))
        .draw()?;
    Ok(())
}

/// A legend of bifurcation markers (a heading, then one row per kind in
/// `kinds`) in `area`, in pixel coordinates.
pub fn marker_legend(area: &Area<'_>, heading: &str, kinds: &[Kind], size: f64) -> DrawResult {
    let (w, _) = area.dim_in_pixel();
    let line = (size * 1.5) as i32;
    let style = TextStyle::from((FAMILY, size).into_font()).color(&BLACK);
    let mut y = line / 2;
    if !heading.is_empty() {
        area.draw_text(
            &draw::fit(heading, w.saturating_sub(8), size),
            &style,
            (8, y),
        )?;
        y += line;
    }
    let r = (size * 0.45) as i32;
    for &k in kinds {
        area.draw(&marker((8 + r, y + r), k, r))?;
        area.draw_text(k.label(), &style, (14 + 2 * r, y))?;
        y += line;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn pt(index: u64, p: f64, stable: bool) -> Point {
        Point {
            index,
            p,
            x_rms: p,
            stable,
        }
    }

    #[test]
    fn stability_changes_half_way() {
        let v = pieces(&[
            pt(0, 0.0, true),
            pt(1, 1.0, true),
            pt(2, 2.0, false),
            pt(3, f64::NAN, false),
            pt(4, 4.0, false),
            pt(5, 5.0, false),
        ]);
        assert_eq!(
            v,
            [
                (true, vec![(0.0, 0.0), (1.0, 1.0), (1.5, 1.5)]),
                (false, vec![(1.5, 1.5), (2.0, 2.0)]),
                (false, vec![(4.0, 4.0), (5.0, 5.0)]),
            ]
        );
        assert_eq!(Kind::parse("period_doubling"), Some(Kind::PeriodDoubling));
        assert_eq!(Kind::parse("neimark_sacker"), None);
    }
}
