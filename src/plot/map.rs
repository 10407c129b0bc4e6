//! 2-D maps over ω × the line parameter: regime, class, period (categories)
//! and the largest Lyapunov exponent λ₁ (a diverging colour scale), one
//! cell per case of the up-sweeps (the down-sweeps when there are none);
//! with a `bifurcations` table, its folds and period doublings marked at
//! their (ω, line parameter), the curves where coexistence windows open
//! and close.

use plotters::prelude::*;

use super::branches::{self, Kind};
use super::draw::{self, Entry, FAMILY, Fonts};
use super::sweep::{Case, Dir, Sweep};
use super::{Figs, Results, num};
use crate::error::Result;

/// Known categories in legend order, with their colours.
const REGIMES: [(&str, RGBColor); 4] = [
    ("no_impact", RGBColor(44, 160, 44)),
    ("single_sided", RGBColor(31, 119, 180)),
    ("double_sided", RGBColor(255, 127, 14)),
    ("unbounded", RGBColor(20, 20, 20)),
];
const CLASSES: [(&str, RGBColor); 6] = [
    ("periodic", RGBColor(31, 119, 180)),
    ("quasi_periodic", RGBColor(44, 160, 44)),
    ("chaotic", RGBColor(214, 39, 40)),
    ("aperiodic", RGBColor(148, 103, 189)),
    ("unconverged", RGBColor(150, 150, 150)),
    ("unbounded", RGBColor(20, 20, 20)),
];

/// What a map shows of a case: a category (its legend text, colour) or a value.
enum Cell {
    Cat(String, RGBColor),
    Value(f64),
}

/// Draw the four maps of `s` when it has two or more lines with a parameter.
pub fn figures(r: &Results, s: &Sweep, figs: &mut Figs) -> Result<()> {
    let Some(param) = &s.param else {
        return Ok(());
    };
    let ys = draw::distinct(s.lines.iter().map(|l| l.value));
    let xs = draw::distinct(s.cases.iter().map(|c| c.omega));
    if ys.len() < 2 || xs.len() < 2 {
        return Ok(());
    }
    let dirs = s.dirs();
    let dir = if dirs.contains(&Dir::Up) {
        Dir::Up
    } else {
        dirs[0]
    };
    let cases: Vec<&Case> = s.cases.iter().filter(|c| c.dir == dir).collect();
    let which = match dir {
        Dir::Up => "up-sweeps",
        Dir::Down => "down-sweeps",
        Dir::Grid => "independent cases",
    };
    let max_period = r.scenario["settings"]["max_period"].as_u64().unwrap_or(32);
    let mut periods: Vec<u32> = cases.iter().map(|c| c.period).filter(|&p| p > 0).collect();
    periods.sort();
    periods.dedup();
    let period_cat = |p: u32| -> Cell {
        match periods.iter().position(|&q| q == p) {
            Some(i) if p > 0 => Cell::Cat(format!("period {p}"), draw::category(i)),
            _ => Cell::Cat(format!("none ≤ {max_period}"), RGBColor(200, 200, 200)),
        }
    };
    let cat = |table: &[(&str, RGBColor)], v: &str| -> Cell {
        match table.iter().find(|k| k.0 == v) {
            Some(&(n, c)) => Cell::Cat(n.to_string(), c),
            None => Cell::Cat(v.to_string(), draw::NONE),
        }
    };
    type Of<'a> = Box<dyn Fn(&Case) -> Cell + 'a>;
    let maps: [(&str, &str, Of); 4] = [
        (
            "regime",
            "impact regime",
            Box::new(|c: &Case| cat(&REGIMES, &c.regime)),
        ),
        (
            "class",
            "class",
            Box::new(|c: &Case| cat(&CLASSES, &c.class)),
        ),
        (
            "period",
            "period n of the strobe samples",
            Box::new(|c: &Case| period_cat(c.period)),
        ),
        (
            "lyap_1",
            "largest Lyapunov exponent λ₁",
            Box::new(|c: &Case| Cell::Value(c.lyap_1)),
        ),
    ];
    let ylabel = draw::param_label(param);
    let ex = draw::edges(&xs);
    let ey = draw::edges(&ys);
    let inside = |x: f64, lo: f64, hi: f64| x >= lo.min(hi) && x <= lo.max(hi);
    let bifs: Vec<(Kind, f64, f64)> =
        branches::bifurcation_points(r, "omega", param, &[Kind::Fold, Kind::PeriodDoubling])?
            .into_iter()
            .filter(|b| {
                inside(b.1, ex[0], ex[ex.len() - 1]) && inside(b.2, ey[0], ey[ey.len() - 1])
            })
            .collect();
    let marked: Vec<Kind> = [Kind::Fold, Kind::PeriodDoubling]
        .into_iter()
        .filter(|k| bifs.iter().any(|b| b.0 == *k))
        .collect();
    let marks = if bifs.is_empty() {
        String::new()
    } else {
        format!(", {} bifurcations of the branches", bifs.len())
    };
    for (name, what, of) in &maps {
        let cells: Vec<(usize, usize, Cell)> = cases
            .iter()
            .map(|c| {
                (
                    draw::index_of(&xs, c.omega),
                    draw::index_of(&ys, s.lines[c.line].value),
                    of(c),
                )
            })
            .collect();
        let values: Vec<f64> = cells
            .iter()
            .filter_map(|c| match c.2 {
                Cell::Value(v) if v.is_finite() => Some(v),
                _ => None,
            })
            .collect();
        if *name == "lyap_1" && values.is_empty() {
            continue; // Lyapunov exponents were not computed.
        }
        let m = values.iter().fold(0.0f64, |m, v| m.max(v.abs())).max(1e-12);
        let title = format!("{} ({which})\n{}", capital(what), r.describe());
        let file = format!("map-{name}.png");
        figs.draw(
            &file,
            format!("{what} over ω × {param} ({which}){marks}"),
            |root| {
                let area = draw::title(root, &title)?;
                let (w, h) = area.dim_in_pixel();
                let f = Fonts::for_height(h);
                let (plot, side) = area.split_horizontally(w - (w / 4).clamp(150, 260));
                // The bifurcation markers' legend below the map's own.
                let side = if marked.is_empty() {
                    side
                } else {
                    let (_, sh) = side.dim_in_pixel();
                    let block = (f.tick * 1.5 * (marked.len() + 1) as f64 + f.tick) as u32;
                    let (top, below) = side.split_vertically(sh.saturating_sub(block));
                    branches::marker_legend(&below, "branches", &marked, f.tick)?;
                    top
                };
                let mut c = ChartBuilder::on(&plot)
                    .margin(8)
                    .x_label_area_size((f.label * 2.8) as u32)
                    .y_label_area_size((f.label * 4.2) as u32)
                    .build_cartesian_2d(
                        draw::axis(ex[0], ex[ex.len() - 1]),
                        draw::axis(ey[0], ey[ey.len() - 1]),
                    )?;
                c.configure_mesh()
                    .disable_mesh()
                    .x_desc(draw::OMEGA)
                    .y_desc(ylabel.as_str())
                    .label_style((FAMILY, f.tick))
                    .axis_desc_style((FAMILY, f.label))
                    .draw()?;
                c.draw_series(cells.iter().map(|(i, j, cell)| {
                    let col = match cell {
                        Cell::Cat(_, col) => *col,
                        Cell::Value(v) if v.is_finite() => draw::diverging(v / m),
                        Cell::Value(_) => RGBColor(200, 200, 200),
                    };
                    Rectangle::new([(ex[*i], ey[*j]), (ex[i + 1], ey[j + 1])], col.filled())
                }))?;
                c.draw_series(bifs.iter().map(|b| branches::marker((b.1, b.2), b.0, 6)))?;
                if *name == "lyap_1" {
                    colorbar(
                        &side,
                        m,
                        cells
                            .iter()
                            .any(|c| matches!(c.2, Cell::Value(v) if !v.is_finite())),
                        f.tick,
                    )
                } else {
                    let mut entries: Vec<Entry> = Vec::new();
                    for (_, _, cell) in &cells {
                        if let Cell::Cat(text, color) = cell
                            && !entries.iter().any(|e| &e.text == text)
                        {
                            entries.push(Entry {
                                color: *color,
                                text: text.clone(),
                                filled: true,
                            });
                        }
                    }
                    // Legend order: the category tables' (or period) order.
                    let rank = |t: &str| {
                        REGIMES
                            .iter()
                            .chain(CLASSES.iter())
                            .position(|k| k.0 == t)
                            .map(|p| p as u64)
                            .or_else(|| {
                                t.strip_prefix("period ")
                                    .and_then(|n| n.parse::<u64>().ok())
                                    .map(|n| n + 100)
                            })
                            .unwrap_or(u64::MAX)
                    };
                    entries.sort_by_key(|e| rank(&e.text));
                    entries.truncate(24);
                    draw::legend(&side, name, &entries, f.tick)
                }
            },
        )?;
    }
    Ok(())
}

fn capital(s: &str) -> String {
    let mut c = s.chars();
    c.next().map_or(String::new(), |f| {
        f.to_uppercase().collect::<String>() + c.as_str()
    })
}

/// A vertical colour bar for λ₁ ∈ [−m, m] in `area`.
fn colorbar(area: &draw::Area<'_>, m: f64, nan: bool, size: f64) -> draw::DrawResult {
    let (_, h) = area.dim_in_pixel();
    let font = (FAMILY, size).into_font();
    let style = TextStyle::from(font).color(&BLACK);
    area.draw_text("λ₁ (per unit time)", &style, (8, (size * 0.8) as i32))?;
    let (top, bottom) = ((size * 3.0) as i32, h as i32 - (size * 6.0) as i32);
    let (x0, x1) = (12, 36);
    let n = 120;
    for k in 0..n {
        let t = 1.0 - 2.0 * (k as f64 + 0.5) / n as f64;
        let y0 = top + (bottom - top) * k / n;
        let y1 = top + (bottom - top) * (k + 1) / n;
        area.draw(&Rectangle::new(
            [(x0, y0), (x1, y1 + 1)],
            draw::diverging(t).filled(),
        ))?;
    }
    area.draw(&Rectangle::new(
        [(x0, top), (x1, bottom)],
        BLACK.stroke_width(1),
    ))?;
    for (t, label) in [
        (1.0, format!("+{}  chaos", num(m))),
        (0.0, "0".into()),
        (-1.0, format!("−{}", num(m))),
    ] {
        let y = top + ((1.0 - t) / 2.0 * f64::from(bottom - top)) as i32;
        area.draw(&PathElement::new(
            vec![(x1, y), (x1 + 5, y)],
            BLACK.stroke_width(1),
        ))?;
        area.draw_text(&label, &style, (x1 + 8, y - (size * 0.5) as i32))?;
    }
    let mut y = bottom + (size * 1.2) as i32;
    area.draw_text("> 0: chaos, < 0: periodic", &style, (8, y))?;
    if nan {
        y += (size * 1.5) as i32;
        area.draw(&Rectangle::new(
            [(x0, y), (x1, y + size as i32)],
            RGBColor(200, 200, 200).filled(),
        ))?;
        area.draw_text("not computed", &style, (x1 + 8, y))?;
    }
    Ok(())
}
