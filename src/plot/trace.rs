//! One trajectory (`gearscan trace`): the time series x(t), the phase
//! portrait (x, x′) and the Poincaré map (the strobe samples (x, x′) at
//! t₀ + kT).

use plotters::prelude::*;

use super::draw::{self, Area, DrawResult, FAMILY, Fonts};
use super::{Figs, Results, Table, num};
use crate::error::Result;

/// Periods of the time series shown (the first ones of the window).
pub const TIME_PERIODS: u32 = 20;
/// Periods of the phase portrait shown.
pub const PHASE_PERIODS: u32 = 200;

/// Contact states of the `trace` table's `contact` column, as drawn.
const CONTACTS: [(&str, &str, RGBColor); 3] = [
    (
        "drive",
        "drive-side contact (x > 1)",
        RGBColor(31, 119, 180),
    ),
    ("free", "teeth apart (|x| ≤ 1)", RGBColor(255, 127, 14)),
    ("back", "back-side contact (x < −1)", RGBColor(214, 39, 40)),
];

fn contact_color(c: &str) -> RGBColor {
    CONTACTS
        .iter()
        .find(|k| k.0 == c)
        .map_or(draw::NONE, |k| k.2)
}

/// "ω = 0.6: period 2, periodic, single_sided" from a one-row `cases` table.
fn case_summary(cases: Option<&Table>) -> Result<String> {
    let Some(t) = cases.filter(|t| t.rows > 0) else {
        return Ok(String::new());
    };
    let (omega, period) = (t.f64s("omega")?[0], t.u64s("period")?[0]);
    let (class, regime) = (
        t.strs("class")?.swap_remove(0),
        t.strs("regime")?.swap_remove(0),
    );
    let p = if period > 0 {
        format!("period {period}")
    } else {
        "no period ≤ 32".into()
    };
    let lyap = t.f64s("lyap_1")?[0];
    let lyap = if lyap.is_finite() {
        format!(", λ₁ = {}", num(lyap))
    } else {
        String::new()
    };
    Ok(format!("ω = {}: {p}, {class}, {regime}{lyap}", num(omega)))
}

/// Draw the trace figures: time series, phase portrait, Poincaré map.
pub fn figures(r: &Results, figs: &mut Figs) -> Result<()> {
    let t = r.table("trace")?;
    let cases = if r.has("cases") {
        Some(r.table("cases")?)
    } else {
        None
    };
    let head = case_summary(cases.as_deref())?;
    let (time, period, x, xd) = (t.f64s("t")?, t.u64s("period")?, t.f64s("x")?, t.f64s("xd")?);
    let phase = t.f64s("phase")?;
    let contact = if t.has("contact") {
        t.strs("contact")?
    } else {
        vec![String::new(); t.rows]
    };
    // The window's end point is phase 0 of the period after the last one.
    let first = period.first().copied().unwrap_or(0);
    let periods = (period.iter().max().copied().unwrap_or(0) - first).max(1) as u32;
    let upto = |n: u32| {
        period
            .iter()
            .take_while(|&&p| p < first + u64::from(n))
            .count()
            .max(1)
            .min(t.rows)
    };
    let desc = r.describe();

    let n = upto(TIME_PERIODS);
    let shown = periods.min(TIME_PERIODS);
    let title = format!("Time series at {head}\n{desc}");
    figs.draw(
        "time-series.png",
        format!("x(t) over {shown} of {periods} traced periods"),
        |root| {
            let area = draw::title(root, &title)?;
            let (_, h) = area.dim_in_pixel();
            let f = Fonts::for_height(h);
            let (t0, t1) = draw::span(time[..n].iter().copied(), 0.0);
            let (y0, y1) = draw::span(x[..n].iter().copied().chain([-1.0, 1.0]), 0.06);
            let mut c = ChartBuilder::on(&area)
                .margin(8)
                .x_label_area_size((f.label * 2.8) as u32)
                .y_label_area_size((f.label * 3.6) as u32)
                .build_cartesian_2d(draw::axis(t0, t1), draw::axis(y0, y1))?;
            c.configure_mesh()
                .x_desc(format!(
                    "{} (periods {}..{} of the trace)",
                    draw::TIME,
                    first,
                    first + u64::from(shown)
                ))
                .y_desc(draw::X)
                .label_style((FAMILY, f.tick))
                .axis_desc_style((FAMILY, f.label))
                .max_light_lines(1)
                .light_line_style(RGBColor(242, 242, 242))
                .draw()?;
            c.draw_series([Rectangle::new([(t0, -1.0), (t1, 1.0)], draw::BAND.filled())])?
                .label("backlash |x| ≤ 1")
                .legend(|(x, y)| {
                    Rectangle::new([(x, y - 6), (x + 18, y + 6)], draw::BAND.filled())
                });
            contact_lines(&mut c, &time[..n], &x[..n], &contact[..n])?;
            let strobe: Vec<(f64, f64)> = (0..n)
                .filter(|&i| phase[i] == 0.0)
                .map(|i| (time[i], x[i]))
                .collect();
            c.draw_series(strobe.iter().map(|&p| Circle::new(p, 3, BLACK.filled())))?
                .label("strobe samples (t = t₀ + kT)")
                .legend(|(x, y)| Circle::new((x + 9, y), 3, BLACK.filled()));
            c.configure_series_labels()
                .position(SeriesLabelPosition::UpperRight)
                .label_font((FAMILY, f.tick))
                .background_style(WHITE.mix(0.85))
                .border_style(RGBColor(160, 160, 160))
                .draw()?;
            Ok(())
        },
    )?;

    let n = upto(PHASE_PERIODS);
    let shown = periods.min(PHASE_PERIODS);
    let title = format!("Phase portrait at {head}\n{desc}");
    figs.draw(
        "phase-portrait.png",
        format!("(x, x′) over {shown} of {periods} traced periods"),
        |root| {
            let area = draw::title(root, &title)?;
            let (_, h) = area.dim_in_pixel();
            let f = Fonts::for_height(h);
            let (x0, x1) = draw::span(x[..n].iter().copied().chain([-1.0, 1.0]), 0.06);
            let (v0, v1) = draw::span(xd[..n].iter().copied(), 0.06);
            let mut c = ChartBuilder::on(&area)
                .margin(8)
                .x_label_area_size((f.label * 2.8) as u32)
                .y_label_area_size((f.label * 3.6) as u32)
                .build_cartesian_2d(draw::axis(x0, x1), draw::axis(v0, v1))?;
            c.configure_mesh()
                .x_desc(format!("{} ({shown} periods)", draw::X))
                .y_desc(draw::XD)
                .label_style((FAMILY, f.tick))
                .axis_desc_style((FAMILY, f.label))
                .max_light_lines(1)
                .light_line_style(RGBColor(242, 242, 242))
                .draw()?;
            c.draw_series([Rectangle::new([(-1.0, v0), (1.0, v1)], draw::BAND.filled())])?
                .label("backlash |x| ≤ 1")
                .legend(|(x, y)| {
                    Rectangle::new([(x, y - 6), (x + 18, y + 6)], draw::BAND.filled())
                });
            contact_lines(&mut c, &x[..n], &xd[..n], &contact[..n])?;
            c.configure_series_labels()
                .position(SeriesLabelPosition::UpperRight)
                .label_font((FAMILY, f.tick))
                .background_style(WHITE.mix(0.85))
                .border_style(RGBColor(160, 160, 160))
                .draw()?;
            Ok(())
        },
    )?;

    if r.has("strobe") {
        poincare(r, figs, &head)?;
    }
    Ok(())
}

/// Draw a path through (a, b) coloured by contact state (one colour per
/// contiguous run), with a legend entry per state present.
fn contact_lines<DB: DrawingBackend>(
    c: &mut ChartContext<
        '_,
        DB,
        Cartesian2d<plotters::coord::types::RangedCoordf64, plotters::coord::types::RangedCoordf64>,
    >,
    a: &[f64],
    b: &[f64],
    contact: &[String],
) -> DrawResult
where
    DB::ErrorType: 'static,
{
    let mut start = 0;
    let mut seen: Vec<&str> = Vec::new();
    while start < a.len() {
        let state = contact[start].as_str();
        let mut end = start + 1;
        while end < a.len() && contact[end] == state {
            end += 1;
        }
        // Include the next point so that runs join up.
        let stop = (end + 1).min(a.len());
        let col = contact_color(state);
        let pts: Vec<(f64, f64)> = (start..stop)
            .map(|i| (a[i], b[i]))
            .filter(|p| p.0.is_finite() && p.1.is_finite())
            .collect();
        let drawn = c.draw_series(LineSeries::new(pts, col.stroke_width(2)))?;
        if !seen.contains(&state) {
            seen.push(state);
            let label = CONTACTS
                .iter()
                .find(|k| k.0 == state)
                .map_or(state.to_string(), |k| k.1.to_string());
            drawn.label(label).legend(move |(x, y)| {
                PathElement::new(vec![(x, y), (x + 18, y)], col.stroke_width(3))
            });
        }
        start = end;
    }
    Ok(())
}

/// The Poincaré map of a single case's `strobe` table (a one-point grid).
pub fn poincare_of_case(r: &Results, figs: &mut Figs) -> Result<()> {
    let cases = r.table("cases")?;
    let head = case_summary(Some(&cases))?;
    poincare(r, figs, &head)
}

fn poincare(r: &Results, figs: &mut Figs, head: &str) -> Result<()> {
    let s = r.table("strobe")?;
    let (x, v) = (s.f64s("x")?, s.f64s("v")?);
    let pts: Vec<(f64, f64)> = x
        .iter()
        .zip(&v)
        .map(|(&a, &b)| (a, b))
        .filter(|p| p.0.is_finite() && p.1.is_finite())
        .collect();
    let title = format!("Poincaré map at {head}\n{}", r.describe());
    figs.draw(
        "poincare.png",
        format!("strobe samples (x, x′), {} points", pts.len()),
        |root| {
            let area = draw::title(root, &title)?;
            poincare_chart(&area, &pts)
        },
    )
}

fn poincare_chart(area: &Area<'_>, pts: &[(f64, f64)]) -> DrawResult {
    let (_, h) = area.dim_in_pixel();
    let f = Fonts::for_height(h);
    let (x0, x1) = draw::span(pts.iter().map(|p| p.0), 0.08);
    let (v0, v1) = draw::span(pts.iter().map(|p| p.1), 0.08);
    let mut c = ChartBuilder::on(area)
        .margin(8)
        .x_label_area_size((f.label * 2.8) as u32)
        .y_label_area_size((f.label * 3.6) as u32)
        .build_cartesian_2d(draw::axis(x0, x1), draw::axis(v0, v1))?;
    c.configure_mesh()
        .x_desc(format!("{} at t₀ + kT, {} samples", draw::X, pts.len()))
        .y_desc(draw::XD)
        .label_style((FAMILY, f.tick))
        .axis_desc_style((FAMILY, f.label))
        .max_light_lines(1)
        .light_line_style(RGBColor(242, 242, 242))
        .draw()?;
    if x0 < 1.0 && x1 > -1.0 {
        c.draw_series([Rectangle::new(
            [(x0.max(-1.0), v0), (x1.min(1.0), v1)],
            draw::BAND.filled(),
        )])?;
    }
    // A periodic orbit's samples repeat: few distinct points get big markers.
    let scale = (x1 - x0).abs().max((v1 - v0).abs()) * 1e-6;
    let mut distinct: Vec<(i64, i64)> = pts
        .iter()
        .map(|p| ((p.0 / scale).round() as i64, (p.1 / scale).round() as i64))
        .collect();
    distinct.sort_unstable();
    distinct.dedup();
    let r = match (distinct.len(), pts.len()) {
        (0..=64, _) => 5,
        (_, 2001..) => 1,
        (_, 201..) => 2,
        _ => 4,
    };
    c.draw_series(pts.iter().map(|&p| Circle::new(p, r, draw::UP.filled())))?;
    Ok(())
}
