//! Basins of attraction: the grid of initial conditions (x₀, x′₀), each cell
//! coloured by the label of the attractor it settled on (−1: not settled),
//! with the attractors' strobe orbits drawn over them.

use plotters::prelude::*;

use super::draw::{self, Area, DrawResult, Entry, FAMILY, Fonts};
use super::{Figs, MAX_LINE_FIGURES, Results, num};
use crate::error::Result;

/// Most ω shown in one small-multiples grid.
const MAX_PANELS: usize = 16;

/// One ω of a basin run.
struct Basin {
    omega: f64,
    /// (x0, v0, label) per initial condition.
    cells: Vec<(f64, f64, i64)>,
    attractors: Vec<Attractor>,
}

struct Attractor {
    label: i64,
    text: String,
    orbit: Vec<(f64, f64)>,
}

fn color(label: i64) -> RGBColor {
    if label < 0 {
        draw::NONE
    } else {
        draw::category(label as usize)
    }
}

fn read(r: &Results) -> Result<Vec<Basin>> {
    let t = r.table("basins")?;
    let (omega, x0, v0, label) = (
        t.f64s("omega")?,
        t.f64s("x0")?,
        t.f64s("v0")?,
        t.f64s("label")?,
    );
    let omegas = draw::distinct(omega.iter().copied());
    let mut basins: Vec<Basin> = omegas
        .iter()
        .map(|&w| Basin {
            omega: w,
            cells: Vec::new(),
            attractors: Vec::new(),
        })
        .collect();
    for i in 0..t.rows {
        let b = draw::index_of(&omegas, omega[i]);
        basins[b]
            .cells
            .push((x0[i], v0[i], label[i].round() as i64));
    }
    if r.has("attractors") {
        let a = r.table("attractors")?;
        let (om, lab, per) = (a.f64s("omega")?, a.f64s("label")?, a.u64s("period")?);
        let (class, x_rms, frac) = (
            a.strs("class")?,
            a.f64s("x_rms")?,
            a.f64s("basin_fraction")?,
        );
        let (ox, ov) = (a.strs("orbit_x")?, a.strs("orbit_v")?);
        for i in 0..a.rows {
            let b = draw::index_of(&omegas, om[i]);
            let xs: Vec<f64> = serde_json::from_str(&ox[i]).unwrap_or_default();
            let vs: Vec<f64> = serde_json::from_str(&ov[i]).unwrap_or_default();
            let period = if per[i] > 0 {
                format!("period {}", per[i])
            } else {
                "no period".into()
            };
            basins[b].attractors.push(Attractor {
                label: lab[i].round() as i64,
                text: format!(
                    "{}: {period}, {}\nx_rms {}, basin {:.1} %",
                    lab[i].round() as i64,
                    class[i],
                    num(x_rms[i]),
                    100.0 * frac[i]
                ),
                orbit: xs.into_iter().zip(vs).collect(),
            });
        }
    }
    Ok(basins)
}

/// Draw the basin figures.
pub fn figures(r: &Results, figs: &mut Figs) -> Result<()> {
    let basins = read(r)?;
    let n = basins.len();
    if n == 0 {
        return Ok(());
    }
    if n <= MAX_LINE_FIGURES {
        for (k, b) in basins.iter().enumerate() {
            let file = if n == 1 {
                "basin.png".to_string()
            } else {
                format!("basin-{k:02}.png")
            };
            let title = format!(
                "Basins of attraction at ω = {}: {}",
                num(b.omega),
                r.describe()
            );
            let what = format!(
                "basins at ω = {} ({} initial conditions, {} attractors)",
                num(b.omega),
                b.cells.len(),
                b.attractors.len()
            );
            figs.draw(&file, what, |root| {
                let area = draw::title(root, &title)?;
                let (w, h) = area.dim_in_pixel();
                let f = Fonts::for_height(h);
                let (plot, side) = area.split_horizontally(w - (w * 3 / 10).clamp(180, 340));
                panel(&plot, b, true, "")?;
                let mut entries: Vec<Entry> = b
                    .attractors
                    .iter()
                    .map(|a| Entry {
                        color: color(a.label),
                        text: a.text.clone(),
                        filled: true,
                    })
                    .collect();
                let unsettled = b.cells.iter().filter(|c| c.2 < 0).count();
                if unsettled > 0 {
                    entries.push(Entry {
                        color: draw::NONE,
                        text: format!(
                            "−1: not settled, {:.1} %",
                            100.0 * unsettled as f64 / b.cells.len() as f64
                        ),
                        filled: true,
                    });
                }
                draw::legend(&side, "attractor label", &entries, f.tick)
            })?;
        }
    } else {
        let shown: Vec<&Basin> = if n <= MAX_PANELS {
            basins.iter().collect()
        } else {
            (0..MAX_PANELS)
                .map(|k| &basins[k * (n - 1) / (MAX_PANELS - 1)])
                .collect()
        };
        let m = shown.len();
        let cols = (m as f64).sqrt().ceil() as usize;
        let rows = m.div_ceil(cols);
        let title = format!("Basins of attraction at {m} of {n} ω: {}", r.describe());
        let (w, h) = figs.size;
        figs.size = (
            w.max(260 * cols as u32 + 240),
            h.max(220 * rows as u32 + 60),
        );
        let result = figs.draw(
            "basin-grid.png",
            format!("basins at {m} of {n} ω in a grid"),
            |root| {
                let area = draw::title(root, &title)?;
                let (aw, ah) = area.dim_in_pixel();
                let f = Fonts::for_height(ah.min(900));
                let (grid, side) = area.split_horizontally(aw - 240);
                for (b, p) in shown.iter().zip(grid.split_evenly((rows, cols))) {
                    panel(&p, b, false, &format!("ω = {}", num(b.omega)))?;
                }
                let mut labels: Vec<i64> = shown
                    .iter()
                    .flat_map(|b| b.cells.iter().map(|c| c.2))
                    .collect();
                labels.sort();
                labels.dedup();
                let entries: Vec<Entry> = labels
                    .iter()
                    .map(|&l| {
                        let text = if l < 0 {
                            "−1: not settled".to_string()
                        } else {
                            shown
                                .iter()
                                .flat_map(|b| &b.attractors)
                                .find(|a| a.label == l)
                                .map_or(format!("{l}"), |a| {
                                    a.text.lines().next().unwrap_or("").to_string()
                                })
                        };
                        Entry {
                            color: color(l),
                            text,
                            filled: true,
                        }
                    })
                    .collect();
                draw::legend(&side, "label (first ω seen)", &entries, f.tick)
            },
        );
        figs.size = (w, h);
        result?;
    }
    Ok(())
}

/// One basin picture in `area`; `detail`: axis titles and orbit markers.
fn panel(area: &Area<'_>, b: &Basin, detail: bool, cap: &str) -> DrawResult {
    let (_, h) = area.dim_in_pixel();
    let f = Fonts::for_height(if detail { h } else { (h * 2).min(640) });
    let xs = draw::distinct(b.cells.iter().map(|c| c.0));
    let vs = draw::distinct(b.cells.iter().map(|c| c.1));
    let (ex, ev) = (draw::edges(&xs), draw::edges(&vs));
    let mut builder = ChartBuilder::on(area);
    builder
        .margin(8)
        .x_label_area_size((f.label * 2.8) as u32)
        .y_label_area_size((f.label * 3.6) as u32);
    if !cap.is_empty() {
        builder.caption(cap, (FAMILY, f.label));
    }
    let mut c = builder.build_cartesian_2d(
        draw::axis(ex[0], ex[ex.len() - 1]),
        draw::axis(ev[0], ev[ev.len() - 1]),
    )?;
    c.configure_mesh()
        .disable_mesh()
        .x_desc(draw::X0)
        .y_desc(draw::V0)
        .label_style((FAMILY, f.tick))
        .axis_desc_style((FAMILY, f.label))
        .draw()?;
    c.draw_series(b.cells.iter().map(|&(x, v, l)| {
        let (i, j) = (draw::index_of(&xs, x), draw::index_of(&vs, v));
        Rectangle::new([(ex[i], ev[j]), (ex[i + 1], ev[j + 1])], color(l).filled())
    }))?;
    for a in &b.attractors {
        let big = a.orbit.len() <= 64;
        let r = if big && detail { 5 } else { 2 };
        c.draw_series(a.orbit.iter().map(|&p| {
            EmptyElement::at(p)
                + Circle::new((0, 0), r, WHITE.filled())
                + Circle::new((0, 0), r, BLACK.stroke_width(1))
        }))?;
    }
    Ok(())
}
