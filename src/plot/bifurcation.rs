//! Bifurcation diagrams: the strobe samples x(t₀ + kT) against ω, one panel
//! per sweep direction (a period-n orbit shows n points at its ω, chaos a
//! vertical smear).

use plotters::prelude::*;

use super::draw::{self, Area, DrawResult, FAMILY, Fonts};
use super::sweep::{Dir, Sweep};
use super::{Figs, MAX_LINE_FIGURES, Results};
use crate::error::Result;

/// The strobe samples (ω, x) of one direction of a line.
type Layer = (Dir, Vec<(f64, f64)>);

/// Strobe samples (ω, x) of every line and direction.
struct Samples {
    /// `[line][direction]` → points, directions as [`Sweep::dirs`].
    points: Vec<Vec<Layer>>,
}

impl Samples {
    fn read(r: &Results, s: &Sweep) -> Result<Samples> {
        let t = r.table("strobe")?;
        let (chain, index) = (t.u64s("chain")?, t.u64s("index")?);
        let (omega, x) = (t.f64s("omega")?, t.f64s("x")?);
        let dirs = s.dirs();
        let mut points: Vec<Vec<Layer>> = (0..s.lines.len())
            .map(|_| dirs.iter().map(|&d| (d, Vec::new())).collect())
            .collect();
        for i in 0..t.rows {
            let Some(&(line, dir)) = s.chain_line.get(&chain[i]) else {
                continue;
            };
            if s.failed.contains(&(chain[i], index[i])) || !x[i].is_finite() {
                continue;
            }
            if let Some(p) = points[line].iter_mut().find(|p| p.0 == dir) {
                p.1.push((omega[i], x[i]));
            }
        }
        Ok(Samples { points })
    }
}

/// Draw the bifurcation diagrams of `s` from the `strobe` table.
pub fn figures(r: &Results, s: &Sweep, figs: &mut Figs) -> Result<()> {
    if draw::distinct(s.cases.iter().map(|c| c.omega)).len() < 2 {
        return Ok(());
    }
    let samples = Samples::read(r, s)?;
    let n = s.lines.len();
    if n <= MAX_LINE_FIGURES {
        for l in 0..n {
            let file = if n == 1 {
                "bifurcation.png".to_string()
            } else {
                format!("bifurcation-line-{:02}.png", s.lines[l].id)
            };
            let title = format!("Bifurcation diagram{}: {}", s.for_line(l), r.describe());
            let how = if s.grid {
                "independent cases"
            } else {
                "per sweep direction"
            };
            let what = format!("strobe x against ω{}, {how}", s.for_line(l));
            figs.draw(&file, what, |root| {
                let area = draw::title(root, &title)?;
                let dirs = &samples.points[l];
                let ys = draw::span(dirs.iter().flat_map(|d| d.1.iter().map(|p| p.1)), 0.04);
                for (panel, (d, pts)) in area.split_evenly((dirs.len(), 1)).iter().zip(dirs) {
                    let cap = format!("{} ({} samples)", caption(*d), pts.len());
                    panel_chart(panel, s, &[(*d, pts.as_slice())], ys, &cap)?;
                }
                Ok(())
            })?;
        }
    } else {
        let cols = (n as f64).sqrt().ceil() as usize;
        let rows = n.div_ceil(cols);
        let title = format!(
            "Bifurcation diagrams of {n} lines: {}\nstrobe samples x(t₀ + kT); red: down-sweeps, blue: up-sweeps drawn over them",
            r.describe()
        );
        let (w, h) = figs.size;
        figs.size = (w.max(300 * cols as u32), h.max(220 * rows as u32 + 60));
        let result = figs.draw(
            "bifurcation-grid.png",
            format!("strobe x against ω, {n} lines in a grid"),
            |root| {
                let area = draw::title(root, &title)?;
                for (l, panel) in area.split_evenly((rows, cols)).iter().enumerate().take(n) {
                    let dirs = &samples.points[l];
                    let ys = draw::span(dirs.iter().flat_map(|d| d.1.iter().map(|p| p.1)), 0.04);
                    // Down first, so the up-sweep is drawn on top.
                    let mut layers: Vec<(Dir, &[(f64, f64)])> =
                        dirs.iter().map(|(d, p)| (*d, p.as_slice())).collect();
                    layers.reverse();
                    panel_chart(panel, s, &layers, ys, &s.lines[l].label)?;
                }
                Ok(())
            },
        );
        figs.size = (w, h);
        result?;
    }
    Ok(())
}

fn caption(d: Dir) -> &'static str {
    match d {
        Dir::Up => "up-sweep (ω increasing)",
        Dir::Down => "down-sweep (ω decreasing)",
        Dir::Grid => "independent cases (each from the same initial state)",
    }
}

/// One panel: the samples of `layers` (drawn in order) in y-range `ys`.
fn panel_chart(
    area: &Area<'_>,
    s: &Sweep,
    layers: &[(Dir, &[(f64, f64)])],
    ys: (f64, f64),
    cap: &str,
) -> DrawResult {
    let (_, h) = area.dim_in_pixel();
    let f = Fonts::for_height((h * 2).min(640));
    let (x0, x1) = draw::span(s.cases.iter().map(|c| c.omega), 0.02);
    let mut c = ChartBuilder::on(area)
        .margin(8)
        .caption(cap, (FAMILY, f.label))
        .x_label_area_size((f.label * 2.8) as u32)
        .y_label_area_size((f.label * 3.6) as u32)
        .build_cartesian_2d(draw::axis(x0, x1), draw::axis(ys.0, ys.1))?;
    c.configure_mesh()
        .x_desc(draw::OMEGA)
        .y_desc(draw::X_STROBE)
        .label_style((FAMILY, f.tick))
        .axis_desc_style((FAMILY, f.label))
        .max_light_lines(1)
        .light_line_style(RGBColor(242, 242, 242))
        .draw()?;
    for (d, pts) in layers {
        let col = d.color();
        c.draw_series(pts.iter().map(|&p| Circle::new(p, 1, col.filled())))?;
    }
    // The backlash edges x = ±1 where they fall inside.
    for edge in [-1.0, 1.0] {
        if edge > ys.0 && edge < ys.1 {
            c.draw_series([PathElement::new(
                vec![(x0, edge), (x1, edge)],
                RGBColor(150, 150, 150).stroke_width(1),
            )])?;
        }
    }
    Ok(())
}
