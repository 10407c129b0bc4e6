//! PNG figures of a result directory (`gearscan plot DIR`).
//!
//! [`plot`] looks at which tables a directory holds and draws what they
//! show, into `DIR/plots/` by default:
//!
//! | tables | figures |
//! | --- | --- |
//! | `cases` (+ `jumps`, `windows`) of a sweep or scan | `response*.png`: x_rms against ω, up- and down-sweeps in two colours, jumps marked, coexistence windows shaded; one figure per line, or one small-multiples grid for more than [`MAX_LINE_FIGURES`] lines |
//! | `cases` with two or more lines (or a grid over ω and one more axis) | `map-regime.png`, `map-class.png`, `map-period.png`, `map-lyap_1.png` over ω × the line parameter (up-sweeps) |
//! | `strobe` of a sweep or grid over ω | `bifurcation*.png`: strobe samples x against ω, one panel per sweep direction |
//! | `basins` (+ `attractors`) | `basin*.png`: initial conditions coloured by attractor label, with the attractors' strobe orbits |
//! | `trace` (+ `strobe`, `cases`) | `time-series.png`, `phase-portrait.png`, `poincare.png` |
//! | `strobe` of a single case (a one-point grid) | `poincare.png` |
//! | `branches` (+ `bifurcations`, a sweep's `cases`) | `branches.png`: x_rms of the continued periodic orbits against the continuation parameter, one curve per branch, stable parts solid, unstable parts dashed, folds, period doublings and grazings marked, the sweeps' cases as dots underneath |
//! | `bifurcations` with the maps above | the folds and period doublings at (ω, line parameter) on every `map-*.png` |
//!
//! Every figure is drawn by `plotters` on its bitmap backend and written as
//! a PNG (the `png` crate), with an embedded font (DejaVu Sans, Bitstream
//! Vera license, `assets/`), so no system fonts are needed. Tables are read
//! through [`crate::io::parquet::read_table`]; this module never names arrow.
//! Axis labels use docs/MODEL.md's dimensionless quantities.
//!
//! A directory that is missing, empty or holds no gearscan table is an
//! [`Error::InvalidValue`] for `DIR` (the binary's exit code 2), with a
//! one-line message.

mod basin;
mod bifurcation;
mod branches;
mod draw;
mod map;
mod response;
mod sweep;
mod trace;

use std::collections::BTreeMap;
use std::fs;
use std::path::{Path, PathBuf};

use crate::error::{Error, Result};
use crate::io::parquet;
use crate::io::table::{Column, Values};

/// Default figure width in pixels.
pub const WIDTH: u32 = 960;
/// Default figure height in pixels.
pub const HEIGHT: u32 = 640;
/// Smallest accepted width or height.
pub const MIN_SIZE: u32 = 240;
/// Largest accepted width or height.
pub const MAX_SIZE: u32 = 8000;
/// Up to this many lines a scan gets one response figure per line; beyond,
/// one small-multiples grid.
pub const MAX_LINE_FIGURES: usize = 4;

/// The tables [`plot`] knows.
pub const TABLES: [&str; 9] = [
    "cases",
    "strobe",
    "jumps",
    "windows",
    "basins",
    "attractors",
    "trace",
    "branches",
    "bifurcations",
];

/// How to plot.
#[derive(Clone, Debug)]
pub struct Options {
    /// Folder for the figures; `None`: `DIR/plots`.
    pub out: Option<PathBuf>,
    /// Figure size in pixels.
    pub width: u32,
    pub height: u32,
}

impl Default for Options {
    fn default() -> Self {
        Options {
            out: None,
            width: WIDTH,
            height: HEIGHT,
        }
    }
}

/// One written figure.
#[derive(Clone, Debug, PartialEq)]
pub struct Figure {
    pub path: PathBuf,
    /// What it shows, one line.
    pub what: String,
}

/// Everything [`plot`] did.
#[derive(Clone, Debug)]
pub struct Plotted {
    /// The folder the figures are in.
    pub out: PathBuf,
    pub figures: Vec<Figure>,
    /// The tables found in the directory.
    pub tables: Vec<&'static str>,
}

/// Draw the figures of result directory `dir` (see the module docs for which).
///
/// Returns the figures written, in drawing order. Errors: a `dir` that does
/// not exist, is not a directory, is empty, holds no gearscan table, or
/// whose tables lack the columns gearscan writes ([`Error::InvalidValue`]
/// naming `DIR`); a size outside [`MIN_SIZE`]..=[`MAX_SIZE`]
/// ([`Error::InvalidValue`]); an unreadable table ([`Error::Parse`]); an
/// output folder that cannot be created ([`Error::OutputDir`]); a figure
/// that cannot be drawn or written ([`Error::Write`]).
pub fn plot(dir: &Path, o: &Options) -> Result<Plotted> {
    for (name, v) in [("--width", o.width), ("--height", o.height)] {
        if !(MIN_SIZE..=MAX_SIZE).contains(&v) {
            return Err(Error::InvalidValue {
                name: name.into(),
                value: v.to_string(),
                why: format!("a figure is {MIN_SIZE} to {MAX_SIZE} pixels wide and high"),
            });
        }
    }
    let r = Results::open(dir)?;
    let out = o
        .out
        .clone()
        .unwrap_or_else(|| dir.join(crate::io::manifest::PLOTS_DIR));
    let mut figs = Figs {
        out: out.clone(),
        size: (o.width, o.height),
        written: Vec::new(),
        created: None,
        prepared: false,
    };
    let drawn = draw_all(&r, &mut figs);
    if drawn.is_err() || figs.written.is_empty() {
        // A folder this run created stays only if it holds figures.
        if let Some(created) = &figs.created {
            let _ = fs::remove_dir(created);
        }
    }
    drawn?;
    if figs.written.is_empty() {
        return Err(r.bad(format!(
            "nothing to plot from its tables ({})",
            r.tables.join(", ")
        )));
    }
    Ok(Plotted {
        out,
        figures: figs.written,
        tables: r.tables.clone(),
    })
}

/// Draw every figure the tables of `r` give.
fn draw_all(r: &Results, figs: &mut Figs) -> Result<()> {
    let mut sweep = None;
    if r.has("trace") {
        trace::figures(r, figs)?;
    } else if r.has("basins") {
        basin::figures(r, figs)?;
    } else if r.has("cases") {
        let cases = r.table("cases")?;
        if cases.rows == 1 && r.has("strobe") {
            trace::poincare_of_case(r, figs)?;
        } else {
            let s = sweep::Sweep::read(r)?;
            response::figures(r, &s, figs)?;
            map::figures(r, &s, figs)?;
            if r.has("strobe") {
                bifurcation::figures(r, &s, figs)?;
            }
            sweep = Some(s);
        }
    }
    if r.has("branches") {
        branches::figures(r, sweep.as_ref(), figs)?;
    }
    Ok(())
}

/// A result directory: which tables it has, read on demand.
pub(crate) struct Results {
    pub dir: PathBuf,
    pub tables: Vec<&'static str>,
    /// The run's scenario, from the first file's `gearscan.scenario`.
    pub scenario: serde_json::Value,
    cache: std::cell::RefCell<BTreeMap<&'static str, std::rc::Rc<Table>>>,
}

impl Results {
    /// Check `dir` and list its tables.
    fn open(dir: &Path) -> Result<Self> {
        let bad = |why: &str| bad_dir(dir, why.to_string());
        let meta = fs::metadata(dir).map_err(|e| match e.kind() {
            std::io::ErrorKind::NotFound => bad("does not exist"),
            _ => bad_dir(dir, format!("cannot be read: {e}")),
        })?;
        if !meta.is_dir() {
            return Err(bad("is not a directory"));
        }
        let mut entries =
            fs::read_dir(dir).map_err(|e| bad_dir(dir, format!("cannot be read: {e}")))?;
        if entries.next().is_none() {
            return Err(bad("is empty, not a gearscan result directory"));
        }
        let mut tables = Vec::new();
        for t in TABLES {
            if !parquet::table_files(dir, t)?.is_empty() {
                tables.push(t);
            }
        }
        if tables.is_empty() {
            return Err(bad(
                "is not a gearscan result directory: it has no cases, strobe, basins, trace or branches table",
            ));
        }
        let kv = parquet::read_metadata(dir, tables[0])?;
        let scenario = kv
            .iter()
            .find(|(k, _)| k == "gearscan.scenario")
            .and_then(|(_, v)| serde_json::from_str(v).ok())
            .ok_or_else(|| {
                bad("is not a gearscan result directory: its tables carry no `gearscan.scenario`")
            })?;
        Ok(Results {
            dir: dir.to_path_buf(),
            tables,
            scenario,
            cache: Default::default(),
        })
    }

    /// True when the directory has table `t`.
    pub fn has(&self, t: &str) -> bool {
        self.tables.contains(&t)
    }

    /// Table `t` (read once).
    pub fn table(&self, t: &'static str) -> Result<std::rc::Rc<Table>> {
        if let Some(tab) = self.cache.borrow().get(t) {
            return Ok(tab.clone());
        }
        let cols = parquet::read_table(&self.dir, t)?;
        let rows = cols.first().map_or(0, |c| c.values.len());
        let tab = std::rc::Rc::new(Table {
            name: t,
            dir: self.dir.clone(),
            cols,
            rows,
        });
        self.cache.borrow_mut().insert(t, tab.clone());
        Ok(tab)
    }

    /// The error for this directory.
    pub fn bad(&self, why: String) -> Error {
        bad_dir(&self.dir, why)
    }

    /// The scenario's name.
    pub fn name(&self) -> String {
        self.scenario["name"]
            .as_str()
            .unwrap_or("unnamed")
            .to_string()
    }

    /// "`name`: relative form, sine STE, f_p = 2" from the scenario.
    pub fn describe(&self) -> String {
        let s = &self.scenario;
        let mut parts = vec![format!("`{}`", self.name())];
        if let Some(f) = s["form"].as_str() {
            parts.push(format!("{f} form"));
        }
        if let Some(t) = s["ste"].as_str() {
            if t == "parabolic" {
                let a = s["params"]["a"]
                    .as_f64()
                    .map_or(String::new(), |a| format!(" a = {}", num(a)));
                parts.push(format!("parabolic STE{a}"));
            } else {
                parts.push(format!("{t} STE"));
            }
        }
        // The load, unless it differs between lines or grid cases.
        let varied = s["sweep"]["line"]["name"].as_str() == Some("f_p")
            || s["axes"]
                .as_array()
                .is_some_and(|a| a.iter().any(|x| x["name"].as_str() == Some("f_p")));
        if let (Some(fp), false) = (s["params"]["f_p"].as_f64(), varied) {
            parts.push(format!("f_p = {}", num(fp)));
        }
        parts.join(", ")
    }
}

/// The error for result directory `dir`.
fn bad_dir(dir: &Path, why: String) -> Error {
    Error::InvalidValue {
        name: "DIR".into(),
        value: dir.display().to_string(),
        why,
    }
}

/// A table read into memory.
pub(crate) struct Table {
    pub name: &'static str,
    dir: PathBuf,
    pub cols: Vec<Column>,
    pub rows: usize,
}

impl Table {
    /// True when the table has column `c`.
    pub fn has(&self, c: &str) -> bool {
        self.cols.iter().any(|k| k.name == c)
    }

    fn col(&self, c: &str) -> Result<&Values> {
        self.cols
            .iter()
            .find(|k| k.name == c)
            .map(|k| &k.values)
            .ok_or_else(|| {
                bad_dir(
                    &self.dir,
                    format!(
                        "its `{}` table has no column `{c}`: not a gearscan table, or from another version",
                        self.name
                    ),
                )
            })
    }

    /// Column `c` as numbers.
    pub fn f64s(&self, c: &str) -> Result<Vec<f64>> {
        Ok(match self.col(c)? {
            Values::F64(v) => v.clone(),
            Values::U32(v) => v.iter().map(|&x| f64::from(x)).collect(),
            Values::U64(v) => v.iter().map(|&x| x as f64).collect(),
            Values::I64(v) => v.iter().map(|&x| x as f64).collect(),
            Values::Bool(v) => v.iter().map(|&x| f64::from(u8::from(x))).collect(),
            Values::Str(_) => {
                return Err(bad_dir(
                    &self.dir,
                    format!(
                        "column `{c}` of its `{}` table is text, not numbers",
                        self.name
                    ),
                ));
            }
        })
    }

    /// Column `c` as whole numbers (numbers are truncated).
    pub fn u64s(&self, c: &str) -> Result<Vec<u64>> {
        Ok(match self.col(c)? {
            Values::U64(v) => v.clone(),
            Values::U32(v) => v.iter().map(|&x| u64::from(x)).collect(),
            _ => self.f64s(c)?.iter().map(|&x| x.max(0.0) as u64).collect(),
        })
    }

    /// Column `c` as text (numbers are formatted, flags are `true`/`false`).
    pub fn strs(&self, c: &str) -> Result<Vec<String>> {
        Ok(match self.col(c)? {
            Values::Str(v) => v.clone(),
            Values::Bool(v) => v.iter().map(|x| x.to_string()).collect(),
            _ => self.f64s(c)?.iter().map(|x| x.to_string()).collect(),
        })
    }

    /// Column `c` as flags: a boolean column, or numbers (non-zero is true).
    pub fn bools(&self, c: &str) -> Result<Vec<bool>> {
        Ok(match self.col(c)? {
            Values::Bool(v) => v.clone(),
            _ => self
                .f64s(c)?
                .iter()
                .map(|&x| x != 0.0 && !x.is_nan())
                .collect(),
        })
    }
}

/// Where figures go, and the list of those written.
pub(crate) struct Figs {
    pub out: PathBuf,
    pub size: (u32, u32),
    pub written: Vec<Figure>,
    /// The output folder, once the first figure made it (`Some` only if
    /// this run created it).
    created: Option<PathBuf>,
    prepared: bool,
}

impl Figs {
    /// Draw figure `file` (a file name in the output folder) with `f` and
    /// record it as showing `what`. The folder is made with the first
    /// figure; a file of that name that gearscan did not draw is refused
    /// ([`Error::OutputDir`]) and left as it is.
    pub fn draw(
        &mut self,
        file: &str,
        what: String,
        f: impl FnOnce(&draw::Area<'_>) -> draw::DrawResult,
    ) -> Result<()> {
        if !self.prepared {
            self.prepare()?;
        }
        let path = self.out.join(file);
        if fs::symlink_metadata(&path).is_ok() && !draw::is_ours(&path) {
            return Err(Error::OutputDir {
                path,
                why: "exists and is not a figure gearscan drew; it is left as it is (move it \
                      away or plot into another --out)"
                    .into(),
            });
        }
        draw::render(&path, self.size, f)?;
        self.written.push(Figure { path, what });
        Ok(())
    }
}

impl Figs {
    /// Make the output folder (remembering whether this run created it)
    /// and clear the temporaries dead runs left there.
    fn prepare(&mut self) -> Result<()> {
        let existed = self.out.is_dir();
        fs::create_dir_all(&self.out).map_err(|e| Error::OutputDir {
            path: self.out.clone(),
            why: format!("cannot be created: {e}"),
        })?;
        if !existed {
            self.created = Some(self.out.clone());
        }
        crate::io::temp::clean_stale(&self.out);
        self.prepared = true;
        Ok(())
    }
}

/// A number printed short: up to 4 significant digits, no trailing zeros.
pub(crate) fn num(x: f64) -> String {
    if !x.is_finite() {
        return x.to_string();
    }
    if x == 0.0 {
        return "0".into();
    }
    let mag = x.abs().log10().floor() as i32;
    if !(-3..6).contains(&mag) {
        return format!("{x:.3e}");
    }
    let decimals = (3 - mag).max(0) as usize;
    let s = format!("{x:.decimals$}");
    if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        s
    }
}

#[cfg(test)]
mod tests {
    use super::num;

    #[test]
    fn numbers_print_short() {
        assert_eq!(num(2.0), "2");
        assert_eq!(num(0.171), "0.171");
        assert_eq!(num(0.71374), "0.7137");
        assert_eq!(num(24.7473), "24.75");
        assert_eq!(num(-0.0525), "-0.0525");
        assert_eq!(num(1e-9), "1.000e-9");
    }
}
