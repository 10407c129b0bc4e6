//! Response curves: x_rms against ω per line, up- and down-sweeps in two
//! colours, jumps marked, coexistence windows shaded.

use plotters::prelude::*;

use super::draw::{self, Area, DrawResult, FAMILY, Fonts};
use super::sweep::{Case, Dir, Jump, Sweep, Window};
use super::{Figs, MAX_LINE_FIGURES, Results, num};
use crate::error::Result;

/// Draw the response figures of `s`.
pub fn figures(r: &Results, s: &Sweep, figs: &mut Figs) -> Result<()> {
    if draw::distinct(s.cases.iter().map(|c| c.omega)).len() < 2 {
        return Ok(());
    }
    let n = s.lines.len();
    let kind = if s.grid {
        "independent cases"
    } else {
        "up- and down-sweeps"
    };
    if n <= MAX_LINE_FIGURES {
        for l in 0..n {
            let file = if n == 1 {
                "response.png".to_string()
            } else {
                format!("response-line-{:02}.png", s.lines[l].id)
            };
            let title = format!("Response curve{}: {}", s.for_line(l), r.describe());
            let what = format!("x_rms against ω{}, {kind}", s.for_line(l));
            figs.draw(&file, what, |root| {
                let area = draw::title(root, &title)?;
                chart(&area, s, l, true)
            })?;
        }
    } else {
        let cols = (n as f64).sqrt().ceil() as usize;
        let rows = n.div_ceil(cols);
        let title = format!(
            "Response curves of {n} lines ({}): {}\n{}",
            s.param.as_deref().unwrap_or("line"),
            r.describe(),
            "blue: up-sweep, red: down-sweep, shaded: coexistence windows, arrows: jumps towards the new state"
        );
        let (w, h) = figs.size;
        // Small multiples need room: at least 300 × 220 pixels a panel.
        figs.size = (w.max(300 * cols as u32), h.max(220 * rows as u32 + 60));
        let result = figs.draw(
            "response-grid.png",
            format!("x_rms against ω, {n} lines in a grid"),
            |root| {
                let area = draw::title(root, &title)?;
                for (l, panel) in area.split_evenly((rows, cols)).iter().enumerate().take(n) {
                    chart(panel, s, l, false)?;
                }
                Ok(())
            },
        );
        figs.size = (w, h);
        result?;
    }
    Ok(())
}

/// One response chart of line `l` in `area`; `detail`: full size, with a
/// legend and jump labels (else a small panel captioned by its line).
fn chart(area: &Area<'_>, s: &Sweep, l: usize, detail: bool) -> DrawResult {
    let (_, h) = area.dim_in_pixel();
    let f = Fonts::for_height(if detail { h } else { h * 2 });
    let all: Vec<&Case> = s.cases.iter().filter(|c| c.line == l).collect();
    let (x0, x1) = draw::span(all.iter().map(|c| c.omega), 0.02);
    // The y-range shows the bulk of the curve: values beyond three times its
    // 90th percentile (a resonance growing towards divergence) go off scale
    // and are marked at the top.
    let mut ok: Vec<f64> = all
        .iter()
        .filter(|c| c.status == "ok" && c.x_rms.is_finite())
        .map(|c| c.x_rms)
        .collect();
    ok.sort_by(f64::total_cmp);
    let ymax = ok.last().copied().unwrap_or(1.0).max(1e-9);
    let q90 = ok.get(ok.len() * 9 / 10).copied().unwrap_or(ymax);
    let cap = if q90 > 0.0 && ymax > 3.0 * q90 {
        3.0 * q90
    } else {
        ymax
    };
    let (y0, y1) = (0.0, (cap * 1.08).min(draw::AXIS_LIMIT));
    let mut b = ChartBuilder::on(area);
    b.margin(8)
        .x_label_area_size((f.label * 2.8) as u32)
        .y_label_area_size((f.label * 3.6) as u32);
    if !detail {
        b.caption(&s.lines[l].label, (FAMILY, f.label));
    }
    let mut c = b.build_cartesian_2d(draw::axis(x0, x1), draw::axis(y0, y1))?;
    c.configure_mesh()
        .x_desc(draw::OMEGA)
        .y_desc(draw::X_RMS)
        .label_style((FAMILY, f.tick))
        .axis_desc_style((FAMILY, f.label))
        .max_light_lines(1)
        .light_line_style(RGBColor(242, 242, 242))
        .draw()?;

    let half = 0.5 * s.step();
    let wins: Vec<&Window> = s.windows.iter().filter(|w| w.line == l).collect();
    for (i, w) in wins.iter().enumerate() {
        let rect = Rectangle::new(
            [(w.lo - half, y0), (w.hi + half, y1)],
            draw::WINDOW.mix(0.55).filled(),
        );
        let drawn = c.draw_series([rect])?;
        if i == 0 {
            drawn
                .label("coexistence window (up ≠ down)")
                .legend(|(x, y)| {
                    Rectangle::new([(x, y - 6), (x + 18, y + 6)], draw::WINDOW.filled())
                });
        }
    }
    let mut dirs = s.dirs();
    dirs.reverse();
    for d in dirs {
        let cases = s.series(l, d);
        let col = d.color();
        let mut first = true;
        // Break the curve where a case did not finish (diverged, stalled).
        for seg in cases.split(|c| c.status != "ok" || !c.x_rms.is_finite()) {
            if seg.is_empty() {
                continue;
            }
            let pts: Vec<(f64, f64)> = seg.iter().map(|c| (c.omega, c.x_rms)).collect();
            // Down-sweeps wider and underneath, so that where both sweeps
            // agree the up-sweep shows inside a down-sweep border.
            let (width, dot) = match (d == Dir::Down, detail) {
                (true, true) => (5, 3),
                (true, false) => (3, 2),
                _ => (2, if detail { 2 } else { 1 }),
            };
            let drawn = c.draw_series(LineSeries::new(pts.clone(), col.stroke_width(width)))?;
            if first {
                drawn.label(d.name()).legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 18, y)], col.stroke_width(3))
                });
                first = false;
            }
            if pts.len() <= 400 {
                c.draw_series(pts.iter().map(|&p| Circle::new(p, dot, col.filled())))?;
            }
        }
        let off: Vec<&&Case> = cases
            .iter()
            .filter(|c| c.status == "ok" && c.x_rms > y1)
            .collect();
        if !off.is_empty() {
            let top = off.iter().fold(0.0f64, |m, c| m.max(c.x_rms));
            let tri = |p: (f64, f64)| {
                EmptyElement::at(p)
                    + Polygon::new(vec![(-5, 4), (5, 4), (0, -5)], WHITE.filled())
                    + PathElement::new(vec![(-5, 4), (5, 4), (0, -5), (-5, 4)], col.stroke_width(2))
            };
            c.draw_series(off.iter().map(|c| tri((c.omega, y1 * 0.985))))?
                .label(format!(
                    "{}: off scale (x_rms up to {})",
                    d.name(),
                    num(top)
                ))
                .legend(move |(x, y)| {
                    EmptyElement::at((x + 9, y))
                        + Polygon::new(vec![(-5, 4), (5, 4), (0, -5)], WHITE.filled())
                        + PathElement::new(
                            vec![(-5, 4), (5, 4), (0, -5), (-5, 4)],
                            col.stroke_width(2),
                        )
                });
        }
        let failed: Vec<(f64, f64)> = cases
            .iter()
            .filter(|c| c.status != "ok")
            .map(|c| (c.omega, y1 * 0.97))
            .collect();
        if !failed.is_empty() {
            c.draw_series(
                failed
                    .iter()
                    .map(|&p| Cross::new(p, 4, col.stroke_width(2))),
            )?
            .label(format!("{}: diverged/stalled", d.name()))
            .legend(move |(x, y)| Cross::new((x + 9, y), 4, col.stroke_width(2)));
        }
    }
    let jumps: Vec<&Jump> = s.jumps.iter().filter(|j| j.line == l).collect();
    let mut labelled = (false, false);
    for j in &jumps {
        let col = j.dir.color();
        if j.amplitude && j.before.is_finite() && j.after.is_finite() {
            let up = j.after > j.before;
            c.draw_series([PathElement::new(
                vec![(j.omega, j.before), (j.omega, j.after)],
                BLACK.stroke_width(2),
            )])?;
            let head = if up {
                vec![(-6, 8), (6, 8), (0, 0)]
            } else {
                vec![(-6, -8), (6, -8), (0, 0)]
            };
            let drawn = c.draw_series([
                EmptyElement::at((j.omega, j.after)) + Polygon::new(head, col.filled())
            ])?;
            if !labelled.0 {
                drawn
                    .label("jump (arrow: towards the new state)")
                    .legend(|(x, y)| {
                        EmptyElement::at((x + 9, y))
                            + Polygon::new(vec![(-6, 6), (6, 6), (0, -6)], BLACK.filled())
                    });
                labelled.0 = true;
            }
            if detail {
                let dy = if up { -f.tick as i32 - 4 } else { 6 };
                c.draw_series([EmptyElement::at((j.omega, j.after))
                    + Text::new(
                        num(j.omega),
                        (4, dy),
                        (FAMILY, f.tick).into_font().color(&col),
                    )])?;
            }
        } else if j.after.is_finite() && detail {
            let drawn = c.draw_series([EmptyElement::at((j.omega, j.after))
                + Polygon::new(vec![(0, -5), (5, 0), (0, 5), (-5, 0)], WHITE.filled())
                + PathElement::new(
                    vec![(0, -5), (5, 0), (0, 5), (-5, 0), (0, -5)],
                    col.stroke_width(1),
                )])?;
            if !labelled.1 {
                drawn
                    .label("change of regime, period or class")
                    .legend(|(x, y)| {
                        EmptyElement::at((x + 9, y))
                            + PathElement::new(
                                vec![(0, -5), (5, 0), (0, 5), (-5, 0), (0, -5)],
                                BLACK.stroke_width(1),
                            )
                    });
                labelled.1 = true;
            }
        }
    }
    if detail {
        c.configure_series_labels()
            .position(SeriesLabelPosition::UpperLeft)
            .label_font((FAMILY, f.tick))
            .background_style(WHITE.mix(0.85))
            .border_style(RGBColor(160, 160, 160))
            .draw()?;
    }
    Ok(())
}
